// `unstack order --relations FILE --target ID [--all-pairs]`: plans the support order from given
// relations, without any sensor data. Input and output formats: docs/SUPPORT.md.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cli/command.hpp"
#include "cli/view_options.hpp"
#include "unstack/core/error.hpp"
#include "unstack/support/inference.hpp"
#include "unstack/support/order.hpp"
#include "unstack/support/relations.hpp"
#include "unstack/support/relations_json.hpp"

namespace unstack::cli {
namespace {

using nlohmann::ordered_json;
using support::RegionId;
using support::SupportRelation;

struct OrderOptions {
  std::string relations;
  std::string target;
  bool all_pairs = false;
  std::string dot;  // --dot FILE: the tree of support and the order as Graphviz DOT
};

/// A relations file, checked: ids are indices into `objects`.
using Scene = support::RelationsFile;

/// The text of the relations file; InputError when it is not a readable regular file.
std::string read_text(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(
        path, std::filesystem::exists(path, ec) ? "not a regular file" : "no such relations file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open the relations file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(path, "cannot read the relations file");
  return std::move(text).str();
}

std::string cycle_text(const Scene& scene, const std::vector<RegionId>& cycle) {
  std::string s;
  for (std::size_t i = 0; i < cycle.size(); ++i) {
    if (i > 0) s += " -> ";
    s += scene.objects[cycle[i]];
  }
  return s;
}

ordered_json names(const Scene& scene, const std::vector<RegionId>& ids) {
  ordered_json list = ordered_json::array();
  for (const RegionId id : ids) list.push_back(scene.objects[id]);
  return list;
}

ordered_json relation_json(const Scene& scene, const SupportRelation& r) {
  return ordered_json{{"supporter", scene.objects[r.supporter]},
                      {"supported", scene.objects[r.supported]},
                      {"type", std::string(support::to_string(r.type))},
                      {"probability", r.probability}};
}

ordered_json relations_json(const Scene& scene, const std::vector<SupportRelation>& relations) {
  ordered_json list = ordered_json::array();
  for (const SupportRelation& r : relations) list.push_back(relation_json(scene, r));
  return list;
}

// The plan as a picture (cli/view_options.hpp): objects are regions 1..n in file order.
void write_order_dot(const std::string& path, const Scene& scene, RegionId target,
                     const support::SupportPlan& plan) {
  if (scene.objects.size() >= 65535) throw InputError(path, "--dot: too many objects to draw");
  const auto id = [](RegionId r) { return static_cast<std::uint16_t>(r + 1); };
  viz::SceneView view;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    viz::RegionView r;
    r.id = id(i);
    r.name = scene.objects[i];
    view.regions.push_back(std::move(r));
  }
  view.target = id(target);
  for (const SupportRelation& e : plan.tree.edges) {
    view.relations.push_back({id(e.supporter), id(e.supported), e.type, e.probability});
  }
  for (const RegionId r : plan.order) view.order.push_back(id(r));
  view.title = "support order for " + scene.objects[target];
  const std::string png = write_plan_dot(path, view);
  std::cerr << "wrote " << path << (png.empty() ? "" : " and " + png) << "\n";
}

int run_order(const OrderOptions& opts) {
  const Scene scene = support::parse_relations_json(read_text(opts.relations), opts.relations);
  const auto target_it = std::find(scene.objects.begin(), scene.objects.end(), opts.target);
  if (target_it == scene.objects.end()) {
    throw InputError(opts.relations, "target '" + opts.target + "' is not one of the objects");
  }
  const auto target = static_cast<RegionId>(target_it - scene.objects.begin());
  // Policy (docs/SUPPORT.md): a cycle anywhere in the file is an error, whichever the target.
  if (const auto cycle = support::find_support_cycle(scene.objects.size(), scene.relations)) {
    throw InputError(opts.relations, "the relations contain a support cycle " +
                                         cycle_text(scene, *cycle) +
                                         ": no object of a cycle can be removed first");
  }

  support::TableClassifier classifier(scene.objects.size(), scene.relations);
  const support::InferenceResult inference =
      opts.all_pairs ? support::infer_all_pairs(classifier, scene.objects.size(), target)
                     : support::infer_hierarchical(classifier, scene.objects.size(), target);
  support::SupportPlan plan;
  try {
    plan = support::plan_support_order(scene.objects.size(), target, inference.relations);
  } catch (const support::SupportCycleError& e) {
    throw InputError(opts.relations,
                     "the relations contain a support cycle " + cycle_text(scene, e.cycle()));
  }

  const std::size_t n = scene.objects.size();
  ordered_json out;
  out["target"] = scene.objects[target];
  out["inference"] = opts.all_pairs ? "all-pairs" : "hierarchical";
  out["classifier_calls"] = inference.classifier_calls;
  out["all_pairs_calls"] = n * (n - 1);
  out["relations"] = relations_json(scene, inference.relations);

  ordered_json nodes = ordered_json::array();
  for (const support::TreeNode& node : plan.tree.nodes) {
    nodes.push_back(ordered_json{{"id", scene.objects[node.id]},
                                 {"level", node.level},
                                 {"parents", names(scene, node.parents)},
                                 {"children", names(scene, node.children)},
                                 {"carried_by", names(scene, node.containers)}});
  }
  out["tree"] = ordered_json{{"root", scene.objects[plan.tree.root]},
                             {"nodes", std::move(nodes)},
                             {"edges", relations_json(scene, plan.tree.edges)},
                             {"pruned", relations_json(scene, plan.tree.pruned)}};
  out["order"] = names(scene, plan.order);
  out["initially_free"] = names(scene, plan.initially_free);
  ordered_json steps = ordered_json::array();
  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    const support::PlanStep& step = plan.steps[i];
    steps.push_back(ordered_json{{"step", i + 1},
                                 {"remove", scene.objects[step.removed]},
                                 {"carries", names(scene, step.carries)},
                                 {"frees", names(scene, step.frees)},
                                 {"unsupported", names(scene, step.unsupported)}});
  }
  out["steps"] = std::move(steps);
  out["stable"] = plan.stable();
  std::cout << out.dump(2) << "\n";
  if (!opts.dot.empty()) write_order_dot(opts.dot, scene, target, plan);
  return static_cast<int>(ExitCode::kOk);
}

}  // namespace

UNSTACK_COMMAND(order, "Plan the removal order above a target from given support relations",
                [](CLI::App& app) {
                  auto opts = std::make_shared<OrderOptions>();
                  app.add_option("--relations", opts->relations,
                                 "JSON file: {\"objects\": [...], \"relations\": [...]}")
                      ->required();
                  app.add_option("--target", opts->target, "id of the object to pick")->required();
                  app.add_flag("--all-pairs", opts->all_pairs,
                               "classify every ordered pair instead of the hierarchical scheme");
                  app.add_option("--dot", opts->dot,
                                 "also write the tree of support and the order as Graphviz DOT to "
                                 "FILE (and FILE.png when Graphviz is installed)");
                  return [opts] { return run_order(*opts); };
                });

}  // namespace unstack::cli
