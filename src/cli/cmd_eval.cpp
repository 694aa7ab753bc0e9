// unstack eval: the paper's Table 1 protocol (support-class accuracy on ground-truth and on
// segmented regions) on synthetic splits and the OSD learn scenes, plus the support order (exact
// match, edit distance), classifier calls of hierarchical vs all-pairs inference, and the scaling
// study. docs/EVAL.md describes the protocol and the figures.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <nlohmann/json.hpp>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "unstack/core/error.hpp"
#include "unstack/io/source.hpp"
#include "unstack/plan/scene_plan.hpp"
#include "unstack/plan/truth.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/support/geometric.hpp"
#include "unstack/support/inference.hpp"
#include "unstack/support/scene.hpp"
#include "unstack/support/synth_scene.hpp"
#include "unstack/synth/ground_truth.hpp"
#include "unstack/synth/generator.hpp"

namespace unstack::cli {
namespace {

namespace fs = std::filesystem;

/// A bad option value found after parsing: exit code 2, like CLI11's own errors.
class UsageError : public Error {
 public:
  using Error::Error;
  [[nodiscard]] ExitCode exit_code() const noexcept override { return ExitCode::kUsage; }
};
using support::RegionId;
using support::SupportType;

struct EvalCliOptions {
  std::string split = "test";  ///< train, val, test
  std::size_t seeds = 10;      ///< scenes per kind
  std::vector<std::string> kinds = {"stack", "side", "contain", "mixed"};
  std::string osd;
  std::string support_truth;
  std::string classifier = "geometric";
  double overlap = plan::kDefaultMatchOverlap;
  bool segmented = true;
  bool scaling = false;
  std::string json;
};

/// Levenshtein distance between two orders.
std::size_t edit_distance(const std::vector<int>& a, const std::vector<int>& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

/// Accumulated figures of one (dataset, regions) cell.
struct Cell {
  std::array<std::array<std::size_t, 4>, 4> confusion{};  ///< [truth][predicted], SupportType order
  std::size_t targets = 0, exact = 0, exact_all_pairs = 0;
  double edit = 0;
  std::size_t calls = 0, calls_all_pairs = 0, plans = 0;
  void add_pair(SupportType truth, SupportType predicted) {
    ++confusion[static_cast<std::size_t>(truth)][static_cast<std::size_t>(predicted)];
  }
  [[nodiscard]] std::size_t pairs() const {
    std::size_t n = 0;
    for (const auto& r : confusion) {
      for (const std::size_t v : r) n += v;
    }
    return n;
  }
  [[nodiscard]] double accuracy() const {
    std::size_t ok = 0;
    for (std::size_t i = 0; i < 4; ++i) ok += confusion[i][i];
    return pairs() ? static_cast<double>(ok) / static_cast<double>(pairs()) : 0.0;
  }
  /// Mean of the per-class recalls over the classes present in the truth.
  [[nodiscard]] double balanced() const {
    double sum = 0;
    int k = 0;
    for (std::size_t i = 0; i < 4; ++i) {
      std::size_t row = 0;
      for (const std::size_t v : confusion[i]) row += v;
      if (row == 0) continue;
      sum += static_cast<double>(confusion[i][i]) / static_cast<double>(row);
      ++k;
    }
    return k ? sum / k : 0.0;
  }
};

/// One evaluated frame: the regions of a scene with their ground-truth object ids.
struct Sample {
  support::Scene scene;
  std::vector<int> objects;        ///< ground-truth object per region (0 unmatched)
  plan::TruthFunction truth;       ///< how supporter supports supported (object ids)
  std::vector<std::pair<int, std::vector<int>>> targets;  ///< target object, expected order
};

std::unique_ptr<support::PairClassifier> make_classifier(const std::string& name,
                                                          const Sample& s) {
  if (name == "truth") return std::make_unique<plan::TruthClassifier>(s.objects, s.truth);
  return std::make_unique<support::GeometricSupportModel>(s.scene);
}

/// Scores one sample into `cell`: every ordered pair (a, b) with a taking part and b any other
/// region matched to a different object; then every target's plan.
void score(const Sample& s, const std::string& classifier_name, Cell& cell) {
  auto cls = make_classifier(classifier_name, s);
  const std::size_t n = s.scene.size();
  for (RegionId a = 0; a < n; ++a) {
    if (!plan::takes_part(s.scene.region(a)) || s.objects[a] == 0) continue;
    for (RegionId b = 0; b < n; ++b) {
      if (a == b || s.objects[b] == 0 || s.objects[a] == s.objects[b]) continue;
      cell.add_pair(s.truth(s.objects[a], s.objects[b]), cls->classify(a, b).type);
    }
  }
  for (const auto& [target_object, expected] : s.targets) {
    // The target region: the largest region of that object.
    std::optional<RegionId> t;
    for (RegionId i = 0; i < n; ++i) {
      if (s.objects[i] == target_object && plan::takes_part(s.scene.region(i)) &&
          (!t || s.scene.region(i).pixels > s.scene.region(*t).pixels)) {
        t = i;
      }
    }
    ++cell.targets;
    if (!t) {
      cell.edit += static_cast<double>(expected.size());
      continue;
    }
    const auto to_objects = [&](const plan::FramePlan& p) {
      std::vector<int> out;
      for (const std::uint16_t l : p.order) {
        const auto idx = s.scene.index_of_label(l);
        const int o = idx ? s.objects[*idx] : 0;
        if (out.empty() || out.back() != o) out.push_back(o);  // segments of one object
      }
      return out;
    };
    plan::PlanOptions opt;
    auto c1 = make_classifier(classifier_name, s);
    const plan::FramePlan hp = plan::plan_scene(s.scene, s.scene.region(*t).label, *c1, opt);
    opt.inference = plan::Inference::kAllPairs;
    auto c2 = make_classifier(classifier_name, s);
    const plan::FramePlan ap = plan::plan_scene(s.scene, s.scene.region(*t).label, *c2, opt);
    const std::vector<int> got = to_objects(hp);
    cell.exact += got == expected;
    cell.exact_all_pairs += to_objects(ap) == expected;
    cell.edit += static_cast<double>(edit_distance(got, expected));
    cell.calls += hp.classifier_calls;
    cell.calls_all_pairs += ap.classifier_calls;
    ++cell.plans;
  }
}

std::vector<int> objects_of(const support::Scene& scene, const std::vector<std::uint16_t>& match) {
  std::vector<int> out;
  for (const auto& r : scene.regions) out.push_back(r.label < match.size() ? match[r.label] : 0);
  return out;
}

/// The synthetic test frames of one kind.
std::vector<std::uint64_t> split_seeds(const std::string& split, std::size_t count) {
  const std::uint64_t digit = split == "train" ? 0 : (split == "val" ? 8 : 9);
  std::vector<std::uint64_t> seeds;
  for (std::uint64_t k = 0; seeds.size() < count; ++k) seeds.push_back(k * 10 + digit);
  return seeds;
}

void print_cell(const std::string& dataset, const std::string& regions, const Cell& c) {
  std::printf("%-12s %-13s %7zu %8.1f %9.1f %8zu %8.1f %8.1f %8.2f %8.1f %9.1f\n",
              dataset.c_str(), regions.c_str(), c.pairs(), 100 * c.accuracy(),
              100 * c.balanced(), c.targets,
              c.targets ? 100.0 * static_cast<double>(c.exact) / static_cast<double>(c.targets) : 0,
              c.targets ? 100.0 * static_cast<double>(c.exact_all_pairs) /
                              static_cast<double>(c.targets)
                        : 0,
              c.targets ? c.edit / static_cast<double>(c.targets) : 0,
              c.plans ? static_cast<double>(c.calls) / static_cast<double>(c.plans) : 0,
              c.plans ? static_cast<double>(c.calls_all_pairs) / static_cast<double>(c.plans) : 0);
}

nlohmann::ordered_json cell_json(const Cell& c) {
  nlohmann::ordered_json j;
  j["pairs"] = c.pairs();
  j["support_accuracy"] = c.accuracy();
  j["support_balanced_accuracy"] = c.balanced();
  j["confusion_truth_by_predicted"] = c.confusion;
  j["targets"] = c.targets;
  j["order_exact"] = c.exact;
  j["order_exact_all_pairs"] = c.exact_all_pairs;
  j["order_mean_edit_distance"] = c.targets ? c.edit / static_cast<double>(c.targets) : 0;
  j["calls_per_plan"] = c.plans ? static_cast<double>(c.calls) / static_cast<double>(c.plans) : 0;
  j["calls_per_plan_all_pairs"] =
      c.plans ? static_cast<double>(c.calls_all_pairs) / static_cast<double>(c.plans) : 0;
  return j;
}

/// Several scenes side by side on one wide table: scene k shifted by k * spacing along G's x,
/// labels k * 100 + label, no image contact across scenes.
support::Scene compose(const std::vector<const support::Scene*>& parts, double spacing) {
  support::Scene out = *parts.front();
  out.regions.clear();
  std::size_t n = 0;
  for (const auto* p : parts) n += p->size();
  out.contact.assign(n * n, 0);
  out.depth_gap_sum.assign(n * n, 0);
  out.depth_gap_abs_sum.assign(n * n, 0);
  out.depth_gap_count.assign(n * n, 0);
  std::size_t base = 0;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const support::Scene& s = *parts[k];
    const Eigen::Vector3d d(static_cast<double>(k) * spacing, 0, 0);
    for (support::SceneRegion r : s.regions) {
      r.label = static_cast<std::uint16_t>(k * 100 + r.label);
      r.centroid += d;
      r.box_min += d;
      r.box_max += d;
      for (auto& p : r.points) p += d.cast<float>();
      for (auto* poly : {&r.footprint, &r.top_footprint, &r.base, &r.support_polygon}) {
        for (auto& v : *poly) v += d.head<2>();
      }
      for (std::size_t a = 0; a < support::kDopAxes; ++a) {
        const float off = static_cast<float>(support::dop_axes()[a].dot(d));
        r.dop_min[a] += off;
        r.dop_max[a] += off;
      }
      r.boundary.clear();
      out.regions.push_back(std::move(r));
    }
    const std::size_t m = s.size();
    for (std::size_t a = 0; a < m; ++a) {
      for (std::size_t b = 0; b < m; ++b) {
        out.contact[(base + a) * n + base + b] = s.contact[a * m + b];
        out.depth_gap_sum[(base + a) * n + base + b] = s.depth_gap_sum[a * m + b];
        out.depth_gap_abs_sum[(base + a) * n + base + b] = s.depth_gap_abs_sum[a * m + b];
        out.depth_gap_count[(base + a) * n + base + b] = s.depth_gap_count[a * m + b];
      }
    }
    base += m;
  }
  return out;
}

int run_scaling(const EvalCliOptions& o) {
  // Ground-truth regions of synthetic test scenes, composed until a scene holds N graspable objects.
  std::vector<support::SynthSupportSample> pool;
  const std::vector<std::uint64_t> seeds = split_seeds("test", 12);
  Progress progress("scaling: render", seeds.size());
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    if (interrupted()) return static_cast<int>(ExitCode::kInterrupted);
    progress.update(i);
    pool.push_back(support::synth_support_sample(seeds[i], synth::SceneKind::kMixed));
  }
  progress.finish();
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  std::printf("%8s %8s %8s %10s %10s %8s %8s %8s\n", "objects", "regions", "targets",
              "hier.calls", "all-pairs", "saving", "exactH", "exactA");
  for (const int want : {5, 10, 15, 20, 25, 30, 35, 40}) {
    // Take whole scenes, then drop graspables of the last one beyond `want`.
    std::vector<const support::Scene*> parts;
    std::vector<const support::SynthSupportSample*> samples;
    int have = 0;
    for (std::size_t i = 0; have < want; ++i) {
      const auto& s = pool[i % pool.size()];
      parts.push_back(&s.regions);
      samples.push_back(&s);
      for (const auto& r : s.regions.regions) have += plan::takes_part(r);
    }
    support::Scene scene = compose(parts, 3.0);
    // Truth over composed labels.
    std::vector<std::vector<synth::SupportLink>> links;
    for (const auto* s : samples) links.push_back(s->scene.active_links());
    Sample sample;
    sample.scene = std::move(scene);
    int graspable = 0;
    std::vector<bool> keep;
    for (const auto& r : sample.scene.regions) {
      const bool g = plan::takes_part(r);
      keep.push_back(!g || graspable < want);
      graspable += g;
    }
    // Drop the surplus graspables of the last scene (from the end).
    {
      support::Scene trimmed = sample.scene;
      trimmed.regions.clear();
      std::vector<std::size_t> idx;
      for (std::size_t i = 0; i < keep.size(); ++i) {
        if (keep[i]) idx.push_back(i);
      }
      const std::size_t n0 = sample.scene.size(), n1 = idx.size();
      trimmed.contact.assign(n1 * n1, 0);
      trimmed.depth_gap_sum.assign(n1 * n1, 0);
      trimmed.depth_gap_abs_sum.assign(n1 * n1, 0);
      trimmed.depth_gap_count.assign(n1 * n1, 0);
      for (std::size_t a = 0; a < n1; ++a) {
        trimmed.regions.push_back(sample.scene.regions[idx[a]]);
        for (std::size_t b = 0; b < n1; ++b) {
          trimmed.contact[a * n1 + b] = sample.scene.contact[idx[a] * n0 + idx[b]];
          trimmed.depth_gap_sum[a * n1 + b] = sample.scene.depth_gap_sum[idx[a] * n0 + idx[b]];
          trimmed.depth_gap_abs_sum[a * n1 + b] =
              sample.scene.depth_gap_abs_sum[idx[a] * n0 + idx[b]];
          trimmed.depth_gap_count[a * n1 + b] = sample.scene.depth_gap_count[idx[a] * n0 + idx[b]];
        }
      }
      sample.scene = std::move(trimmed);
    }
    for (const auto& r : sample.scene.regions) sample.objects.push_back(r.label);
    sample.truth = [links](int a, int b) {
      if (a / 100 != b / 100) return SupportType::kNone;
      return synth::support_class(links.at(static_cast<std::size_t>(a / 100)), a % 100, b % 100);
    };
    std::set<int> present;
    for (const int ob : sample.objects) present.insert(ob);
    for (std::size_t k = 0; k < samples.size(); ++k) {
      for (const auto& obj : samples[k]->scene.objects) {
        if (obj.structure != synth::StructureClass::kGraspable) continue;
        const int id = static_cast<int>(k * 100) + obj.id;
        if (!present.count(id)) continue;
        const auto p = synth::support_plan(links[k], obj.id);
        std::vector<int> order;
        bool complete = true;
        for (const int x : p.removal_order) {
          order.push_back(static_cast<int>(k * 100) + x);
          complete = complete && present.count(static_cast<int>(k * 100) + x);
        }
        if (complete) sample.targets.emplace_back(id, order);
      }
    }
    Cell cell;
    score(sample, o.classifier, cell);
    const double h = static_cast<double>(cell.calls) / static_cast<double>(std::max<std::size_t>(1, cell.plans));
    const double a = static_cast<double>(cell.calls_all_pairs) /
                     static_cast<double>(std::max<std::size_t>(1, cell.plans));
    std::printf("%8d %8zu %8zu %10.1f %10.1f %7.1fx %7.1f%% %7.1f%%\n", want, sample.scene.size(),
                cell.targets, h, a, h > 0 ? a / h : 0.0,
                100.0 * static_cast<double>(cell.exact) / static_cast<double>(std::max<std::size_t>(1, cell.targets)),
                100.0 * static_cast<double>(cell.exact_all_pairs) /
                    static_cast<double>(std::max<std::size_t>(1, cell.targets)));
    nlohmann::ordered_json row = cell_json(cell);
    row["objects"] = want;
    row["regions_in_inference"] = 0;
    std::size_t parts_n = 0;
    for (const auto& r : sample.scene.regions) parts_n += plan::takes_part(r);
    row["regions_in_inference"] = parts_n;
    rows.push_back(row);
  }
  if (!o.json.empty()) {
    nlohmann::ordered_json j{{"classifier", o.classifier}, {"scaling", rows}};
    write_json_file(o.json, j);
  }
  return 0;
}

int run_eval(const EvalCliOptions& o) {
  if (o.classifier != "geometric" && o.classifier != "truth") {
    throw UsageError(std::string("--classifier") + ": " + "'" + o.classifier +
                                                   "' is not available: geometric or truth");
  }
  install_interrupt_handlers();
  if (o.scaling) return run_scaling(o);
  std::map<std::string, Cell> cells;  // "dataset|regions"
  const Calibration calib = Calibration::nyu_default();
  const Segmenter segmenter(calib);
  // Synthetic split.
  const std::vector<std::uint64_t> seeds = split_seeds(o.split, o.seeds);
  std::size_t total = seeds.size() * o.kinds.size(), done = 0;
  Progress progress("eval synth " + o.split, total);
  for (const std::string& kind_name : o.kinds) {
    const auto kind = synth::parse_scene_kind(kind_name);
    if (!kind) throw UsageError(std::string("--kinds") + ": " + "unknown scene kind '" + kind_name + "'");
    for (const std::uint64_t seed : seeds) {
      if (interrupted()) return static_cast<int>(ExitCode::kInterrupted);
      progress.update(done++);
      support::SynthSupportSample ss = support::synth_support_sample(seed, *kind, calib);
      const auto links = ss.scene.active_links();
      Sample gt;
      gt.scene = ss.regions;
      for (const auto& r : gt.scene.regions) gt.objects.push_back(r.label);
      gt.truth = [links](int a, int b) { return synth::support_class(links, a, b); };
      for (const auto& obj : ss.scene.objects) {
        if (obj.structure != synth::StructureClass::kGraspable || !obj.present) continue;
        if (!gt.scene.index_of_label(static_cast<std::uint16_t>(obj.id))) continue;
        gt.targets.emplace_back(obj.id, synth::support_plan(links, obj.id).removal_order);
      }
      score(gt, o.classifier, cells["synth-" + o.split + "|ground-truth"]);
      if (o.segmented) {
        const Segmentation seg =
            segmenter.segment(ss.depth, ss.frame.rgb() ? *ss.frame.rgb() : RgbImage{});
        Sample sg;
        sg.scene = support::build_scene(seg, ss.depth);
        sg.objects = objects_of(sg.scene, plan::match_regions(*ss.frame.labels(), seg.labels, o.overlap));
        sg.truth = gt.truth;
        sg.targets = gt.targets;
        score(sg, o.classifier, cells["synth-" + o.split + "|segmented"]);
      }
    }
  }
  progress.finish();
  // OSD learn scenes.
  if (!o.osd.empty()) {
    if (o.support_truth.empty()) {
      throw UsageError(std::string("--support-truth") + ": " + "--osd needs --support-truth DIR");
    }
    const auto truths = plan::load_osd_support_dir(o.support_truth);
    auto rec = open_recording(o.osd);
    const DepthStage raw(rec->info().calibration);
    const Segmenter osd_segmenter(rec->info().calibration);
    Progress p2("eval osd", rec->size());
    for (std::size_t i = 0; i < rec->size(); ++i) {
      if (interrupted()) return static_cast<int>(ExitCode::kInterrupted);
      p2.update(i);
      rec->seek(i);
      const auto f = rec->next();
      if (!f || !f->labels()) continue;
      const std::string stem = fs::path(f->origin().file).stem().string();
      const auto it = std::find_if(truths.begin(), truths.end(),
                                   [&](const plan::OsdSupportTruth& t) { return t.scene == stem; });
      if (it == truths.end()) continue;
      const plan::OsdSupportTruth truth = *it;
      const DepthStageResult depth = osd_segmenter.depth_stage().process(*f);
      const LabelImage objects = plan::osd_object_labels(*f->labels());
      std::vector<support::RegionSpec> specs;
      for (const auto& ob : truth.objects) {
        const bool table = ob.structure == "furniture";
        specs.push_back({static_cast<std::uint16_t>(ob.id),
                         table ? RegionKind::kPlane : RegionKind::kObject,
                         table ? support::StructureClass::kFurniture
                               : support::StructureClass::kGraspable});
      }
      Sample gt;
      gt.scene = support::build_scene_from_labels(objects, depth, specs);
      for (const auto& r : gt.scene.regions) gt.objects.push_back(r.label);
      gt.truth = [truth](int a, int b) { return truth.support(a, b); };
      for (const auto& t : truth.targets) gt.targets.emplace_back(t.target, t.order);
      score(gt, o.classifier, cells["osd-learn|ground-truth"]);
      if (o.segmented) {
        const Segmentation seg = osd_segmenter.segment(depth, f->rgb() ? *f->rgb() : RgbImage{});
        Sample sg;
        sg.scene = support::build_scene(seg, depth);
        sg.objects = objects_of(sg.scene, plan::match_regions(objects, seg.labels, o.overlap));
        sg.truth = gt.truth;
        sg.targets = gt.targets;
        score(sg, o.classifier, cells["osd-learn|segmented"]);
      }
    }
    p2.finish();
  }
  std::printf("classifier: %s; segmented regions take the ground-truth object holding >= %.0f %% "
              "of their pixels\n",
              o.classifier.c_str(), 100 * o.overlap);
  std::printf("%-12s %-13s %7s %8s %9s %8s %8s %8s %8s %8s %9s\n", "dataset", "regions", "pairs",
              "acc%", "bal.acc%", "targets", "exactH%", "exactA%", "edit", "callsH", "callsA");
  nlohmann::ordered_json j;
  j["classifier"] = o.classifier;
  j["overlap"] = o.overlap;
  for (const auto& [key, c] : cells) {
    const auto bar = key.find('|');
    print_cell(key.substr(0, bar), key.substr(bar + 1), c);
    j["results"][key] = cell_json(c);
  }
  if (!o.json.empty()) write_json_file(o.json, j);
  return 0;
}

}  // namespace

UNSTACK_COMMAND(eval, "Evaluate support inference and support orders (Table 1 protocol)",
                [](CLI::App& app) {
                  auto o = std::make_shared<EvalCliOptions>();
                  app.add_option("--split", o->split, "Synthetic split: train, val or test");
                  app.add_option("--seeds", o->seeds, "Synthetic scenes per kind");
                  app.add_option("--kinds", o->kinds, "Synthetic scene kinds");
                  app.add_option("--osd", o->osd, "OSD learn folder (labelled PCD scenes)");
                  app.add_option("--support-truth", o->support_truth,
                                 "OSD support ground truth folder (tests/data/osd-support)");
                  app.add_option("--classifier", o->classifier,
                                 "geometric (default) or truth (checks the harness only)");
                  app.add_option("--overlap", o->overlap,
                                 "Share of a segmented region's pixels on one object to take its "
                                 "label");
                  app.add_flag("!--no-segmented", o->segmented, "Ground-truth regions only");
                  app.add_flag("--scaling", o->scaling,
                               "Calls of hierarchical vs all-pairs inference, 5 to 40 objects");
                  app.add_option("--json", o->json, "Write the figures as JSON");
                  return [o] { return run_eval(*o); };
                });

}  // namespace unstack::cli
