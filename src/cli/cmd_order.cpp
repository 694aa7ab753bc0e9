// `unstack order --relations FILE --target ID [--all-pairs]`: plans the support order from given
// relations, without any sensor data. Input and output formats: docs/SUPPORT.md.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "unstack/core/error.hpp"
#include "unstack/support/inference.hpp"
#include "unstack/support/order.hpp"
#include "unstack/support/relations.hpp"

namespace unstack::cli {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;
using support::RegionId;
using support::SupportRelation;

struct OrderOptions {
  std::string relations;
  std::string target;
  bool all_pairs = false;
};

/// A relations file, checked: ids are indices into `objects`.
struct Scene {
  std::vector<std::string> objects;
  std::vector<SupportRelation> relations;
};

json read_json(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(
        path, std::filesystem::exists(path, ec) ? "not a regular file" : "no such relations file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open the relations file");
  try {
    return json::parse(in);
  } catch (const json::parse_error& e) {
    std::string what = e.what();
    // Drop nlohmann's "[json.exception.parse_error.101] " tag; keep line and column.
    if (const auto end = what.find("] "); what.starts_with("[json.") && end != std::string::npos) {
      what.erase(0, end + 2);
    }
    throw InputError(path, "not valid JSON: " + what);
  }
}

const json& member(const std::string& path, const json& object, const std::string& at,
                   const std::string& key, json::value_t expected, const char* expected_name) {
  const auto it = object.find(key);
  const std::string where = at.empty() ? key : at + "." + key;
  if (it == object.end()) throw InputError(path, where + ": missing");
  if (it->type() != expected && !(expected == json::value_t::number_float && it->is_number())) {
    throw InputError(path, where + ": expected " + expected_name + ", got " + it->type_name());
  }
  return *it;
}

Scene parse_scene(const std::string& path, const json& root) {
  if (!root.is_object()) {
    throw InputError(path, std::string("(root): expected an object, got ") + root.type_name());
  }
  Scene scene;
  const json& objects = member(path, root, "", "objects", json::value_t::array, "an array");
  std::map<std::string, RegionId> index;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const std::string at = "objects[" + std::to_string(i) + "]";
    if (!objects[i].is_string()) {
      throw InputError(path, at + ": expected a string, got " + objects[i].type_name());
    }
    const std::string id = objects[i].get<std::string>();
    if (id.empty()) throw InputError(path, at + ": empty object id");
    const auto [it, inserted] = index.emplace(id, i);
    if (!inserted) {
      throw InputError(path, at + ": duplicate object '" + id + "' (also objects[" +
                                 std::to_string(it->second) + "])");
    }
    scene.objects.push_back(id);
  }
  if (scene.objects.empty()) {
    throw InputError(path, "objects: the scene is empty (no objects, so no target)");
  }

  const json& relations = member(path, root, "", "relations", json::value_t::array, "an array");
  std::map<std::pair<RegionId, RegionId>, std::size_t> seen;
  for (std::size_t i = 0; i < relations.size(); ++i) {
    const std::string at = "relations[" + std::to_string(i) + "]";
    const json& r = relations[i];
    if (!r.is_object()) throw InputError(path, at + ": expected an object, got " + r.type_name());
    const auto object_of = [&](const std::string& key) {
      const std::string id =
          member(path, r, at, key, json::value_t::string, "a string").get<std::string>();
      const auto it = index.find(id);
      if (it == index.end()) {
        throw InputError(path, at + "." + key + ": unknown object '" + id + "' (not in objects)");
      }
      return it->second;
    };
    SupportRelation relation;
    relation.supporter = object_of("supporter");
    relation.supported = object_of("supported");
    const std::string type =
        member(path, r, at, "type", json::value_t::string, "a string").get<std::string>();
    const auto parsed = support::support_type_from_string(type);
    if (!parsed) {
      throw InputError(path, at + ".type: unknown support type '" + type +
                                 "' (expected below, side, contain or none)");
    }
    relation.type = *parsed;
    if (r.contains("probability")) {
      relation.probability =
          member(path, r, at, "probability", json::value_t::number_float, "a number").get<double>();
      if (!(relation.probability >= 0.0 && relation.probability <= 1.0)) {
        throw InputError(path, at + ".probability: " + std::to_string(relation.probability) +
                                   " is not in [0, 1]");
      }
    }
    if (relation.supporter == relation.supported) {
      throw InputError(path,
                       at + ": '" + scene.objects[relation.supporter] + "' cannot support itself");
    }
    const auto [it, inserted] = seen.emplace(std::pair(relation.supporter, relation.supported), i);
    if (!inserted) {
      throw InputError(path, at + ": second relation with supporter '" +
                                 scene.objects[relation.supporter] + "' and supported '" +
                                 scene.objects[relation.supported] + "' (first at relations[" +
                                 std::to_string(it->second) + "])");
    }
    scene.relations.push_back(relation);
  }
  return scene;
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

int run_order(const OrderOptions& opts) {
  const Scene scene = parse_scene(opts.relations, read_json(opts.relations));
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
                  return [opts] { return run_order(*opts); };
                });

}  // namespace unstack::cli
