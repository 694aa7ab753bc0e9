// unstack eval: the paper's Table 1 protocol (support-class accuracy on ground-truth and on
// segmented regions) on synthetic splits and the OSD learn scenes, plus the support order (exact
// match, edit distance), classifier calls of hierarchical vs all-pairs inference, and the scaling
// study. docs/EVAL.md describes the protocol and the figures.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <nlohmann/json.hpp>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "unstack/classify/structure.hpp"
#include "unstack/classify/support_classifier.hpp"
#include "unstack/classify/support_model.hpp"
#include "unstack/classify/training.hpp"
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
#include "unstack/synth/recording.hpp"

namespace unstack::cli {
namespace {

namespace fs = std::filesystem;

using support::RegionId;
using support::SupportType;

struct EvalCliOptions {
  std::string split = "test";  ///< train, val, test
  std::size_t seeds = 10;      ///< scenes per kind
  std::vector<std::string> kinds = {"stack", "side", "contain", "mixed"};
  std::string osd;
  std::string support_truth;
  std::string classifier = "fused";
  std::string models;  ///< folder of support.yml and structure.yml; empty = config/models
  double overlap = plan::kDefaultMatchOverlap;
  bool segmented = true;
  bool scaling = false;
  std::string json;
  std::string errors;  ///< JSON lines: every wrong object and order, with what the models said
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
  /// Per object (Silberman et al.'s protocol): graspable ground-truth objects with a supporter;
  /// of those, the ones whose most probable supporter is a true one (any type), and of the type.
  std::size_t support_objects = 0, supporter_right = 0, supporter_type_right = 0;
  /// Structure classes of this cell's regions (classify::structure_samples).
  classify::StructureSamples structure;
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
  std::set<int> truth_objects;     ///< every ground-truth object of the frame (regions or not)
  plan::TruthFunction truth;       ///< how supporter supports supported (object ids)
  std::vector<std::pair<int, std::vector<int>>> targets;  ///< target object, expected order
  std::string name;                ///< frame name (synth:SEED:KIND, OSD scene) for --errors
  std::string regions;             ///< "ground-truth" or "segmented", for --errors
  /// Segmented samples: per region, the share of its pixels on its object (1 for ground truth).
  std::vector<double> purity;
  /// Per ground-truth object, its pixels (for the share a region covers), when known.
  std::map<int, std::size_t> object_pixels;
  /// Segmented samples with --errors: per ground-truth object, the regions holding its pixels.
  std::map<int, nlohmann::ordered_json> overlaps;
};

/// What the classifiers of a run share: the classifier's name and the learned networks.
struct EvalModels {
  std::string name;  ///< geometric, learned, fused or truth
  std::optional<classify::LearnedSupportModel> support;
  std::optional<classify::StructureClassifier> structure;
  std::ofstream* errors = nullptr;  ///< --errors, or null
};

/// One classifier over one sample's scene: the support model of that name (the pipeline's,
/// classify/support_model.hpp) or the ground truth.
class SampleClassifier {
 public:
  SampleClassifier(const EvalModels& models, const Sample& s) {
    if (models.name == "truth") {
      truth_.emplace(s.objects, s.truth);
    } else {
      model_.emplace(s.scene, classify::parse_support_model(models.name),
                     models.support ? &*models.support : nullptr);
    }
  }
  /// The model's distribution for (a, b) (not for the truth classifier).
  [[nodiscard]] support::SupportDistribution model_distribution(RegionId a, RegionId b) {
    return model_->classifier().distribution(a, b);
  }
  /// A geometric model over `scene` (the sample's), kept for --errors.
  [[nodiscard]] support::GeometricSupportModel& geometric(const support::Scene& scene) {
    if (!geometric_) geometric_.emplace(scene);
    return *geometric_;
  }
  [[nodiscard]] support::PairClassifier& get() {
    return truth_ ? static_cast<support::PairClassifier&>(*truth_) : model_->classifier();
  }
  /// How strongly b is a supporter of a, and as what: the most probable support class (not none)
  /// and its probability.
  [[nodiscard]] support::PairResult support_score(RegionId a, RegionId b) {
    if (truth_) {
      const support::PairResult r = truth_->classify(a, b);
      return r.type == SupportType::kNone ? support::PairResult{SupportType::kNone, 0.0} : r;
    }
    const support::SupportDistribution p = model_->classifier().distribution(a, b);
    support::PairResult best{SupportType::kBelow, p[0]};
    for (const SupportType t : {SupportType::kSide, SupportType::kContain}) {
      if (p[support::class_index(t)] > best.probability) best = {t, p[support::class_index(t)]};
    }
    return best;
  }

 private:
  std::optional<plan::TruthClassifier> truth_;
  std::optional<classify::SceneSupportModel> model_;
  std::optional<support::GeometricSupportModel> geometric_;
};

/// A region's purity (the share of its pixels on its object; 1 without segmented purities).
double purity_of(const Sample& s, RegionId i) { return i < s.purity.size() ? s.purity[i] : 1.0; }

/// `v` rounded to 3 decimals, for --errors.
double round3(double v) { return std::round(v * 1000) / 1000; }

/// One pair (a, b) as the models see it, for --errors.
nlohmann::ordered_json pair_json(const Sample& s, const EvalModels& models, RegionId a, RegionId b,
                                 SampleClassifier& cls) {
  const auto dist = [](const support::SupportDistribution& p) {
    return std::vector<double>{round3(p[0]), round3(p[1]), round3(p[2]), round3(p[3])};
  };
  const support::SceneRegion& B = s.scene.region(b);
  const support::PairResult score = cls.support_score(a, b);
  const support::PairFeatures f = support::pair_features(s.scene, a, b);
  nlohmann::ordered_json j{{"label", B.label},
                           {"object", s.objects[b]},
                           {"purity", purity_of(s, b)},
                           {"pixels", B.pixels},
                           {"plane", B.is_plane()},
                           {"structure", support::to_string(B.structure)},
                           {"score", score.probability},
                           {"type", support::to_string(score.type)}};
  if (models.name != "truth") {
    j["model"] = dist(cls.model_distribution(a, b));
    support::GeometricSupportModel& g = cls.geometric(s.scene);
    j["geometric"] = dist(g.distribution(a, b));
    j["rests_on"] = g.rests_on(a, b);
    if (models.support) {
      j["learned"] = dist(support::normalised(models.support->outputs(f)));
    }
  }
  nlohmann::ordered_json fj;
  for (const support::PairFeature k :
       {support::PairFeature::kVerticalGap, support::PairFeature::kHorizontalSupportShare,
        support::PairFeature::kMinDistance, support::PairFeature::kContainment,
        support::PairFeature::kContactHeight, support::PairFeature::kComOverBTop,
        support::PairFeature::kBoundaryRatio, support::PairFeature::kDepthBoundarySigned}) {
    fj[std::string(support::pair_feature_names()[static_cast<std::size_t>(k)])] =
        std::round(support::feature(f, k) * 1000) / 1000;  // in float, the features' type
  }
  j["features"] = fj;
  return j;
}

/// A wrong object of the per-object protocol, for --errors: its region, the truth, the predicted
/// supporter and the best region of a true supporter, each with what the models said.
void write_object_error(const Sample& s, const EvalModels& models, int x, RegionId a,
                        std::optional<RegionId> best, SampleClassifier& cls) {
  const support::SceneRegion& A = s.scene.region(a);
  nlohmann::ordered_json e{{"kind", "object"}, {"frame", s.name}, {"regions", s.regions},
                           {"object", x}, {"label", A.label},
                           {"purity", purity_of(s, a)},
                           {"pixels", A.pixels},
                           {"bottom", round3(A.bottom)},
                           {"top", round3(A.top)}};
  if (const auto it = s.object_pixels.find(x); it != s.object_pixels.end() && it->second) {
    e["covers"] = static_cast<double>(A.pixels) * purity_of(s, a) /
                  static_cast<double>(it->second);
  }
  nlohmann::ordered_json truth = nlohmann::ordered_json::array();
  std::set<int> supporters;
  for (const int y : s.truth_objects) {
    if (y == x) continue;
    const SupportType t = s.truth(x, y);
    if (t == SupportType::kNone) continue;
    supporters.insert(y);
    bool has_region = false;
    for (RegionId i = 0; i < s.scene.size(); ++i) has_region = has_region || s.objects[i] == y;
    truth.push_back({{"object", y}, {"type", support::to_string(t)}, {"has_region", has_region}});
  }
  e["truth"] = truth;
  if (best) {
    e["predicted"] = pair_json(s, models, a, *best, cls);
  } else {
    e["predicted"] = nullptr;
  }
  std::optional<RegionId> right;
  double right_score = -1;
  for (RegionId b = 0; b < s.scene.size(); ++b) {
    if (b == a || !supporters.count(s.objects[b])) continue;
    const double p = cls.support_score(a, b).probability;
    if (p > right_score) {
      right_score = p;
      right = b;
    }
  }
  if (right) e["best_true"] = pair_json(s, models, a, *right, cls);
  *models.errors << e.dump() << "\n";
}

/// Scores one sample into `cell`: every ordered pair (a, b) with a taking part and b any other
/// region matched to a different object; then every target's plan.
void score(const Sample& s, const EvalModels& models, Cell& cell) {
  SampleClassifier cls(models, s);
  const std::size_t n = s.scene.size();
  for (RegionId a = 0; a < n; ++a) {
    if (!plan::takes_part(s.scene.region(a)) || s.objects[a] == 0) continue;
    for (RegionId b = 0; b < n; ++b) {
      if (a == b || s.objects[b] == 0 || s.objects[a] == s.objects[b]) continue;
      const SupportType truth = s.truth(s.objects[a], s.objects[b]);
      const SupportType got = cls.get().classify(a, b).type;
      cell.add_pair(truth, got);
      if (models.errors && (truth != SupportType::kNone || got != SupportType::kNone)) {
        nlohmann::ordered_json e{{"kind", "pair"}, {"frame", s.name}, {"regions", s.regions},
                                 {"a_object", s.objects[a]}, {"a_label", s.scene.region(a).label},
                                 {"a_purity", purity_of(s, a)},
                                 {"truth", support::to_string(truth)},
                                 {"got", support::to_string(got)}};
        e["b"] = pair_json(s, models, a, b, cls);
        *models.errors << e.dump() << "\n";
      }
    }
  }
  // The largest region of an object that takes part in planning.
  const auto largest_region = [&](int object) {
    std::optional<RegionId> t;
    for (RegionId i = 0; i < n; ++i) {
      if (s.objects[i] == object && plan::takes_part(s.scene.region(i)) &&
          (!t || s.scene.region(i).pixels > s.scene.region(*t).pixels)) {
        t = i;
      }
    }
    return t;
  };
  // Per object: every graspable object (the targets) with a supporter among the scene's objects.
  // Its largest region's predicted supporter is the other region (not of the same object) with the
  // most probable support class; right when that region's object is a true supporter, and of the
  // true type. An object with no region counts as wrong (the segmentation lost it).
  for (const auto& target : s.targets) {
    const int x = target.first;
    const bool supported = std::any_of(s.truth_objects.begin(), s.truth_objects.end(), [&](int y) {
      return y != x && s.truth(x, y) != SupportType::kNone;
    });
    if (!supported) continue;
    ++cell.support_objects;
    const auto a = largest_region(x);
    if (!a) {
      if (models.errors) {
        *models.errors << nlohmann::ordered_json{{"kind", "object"}, {"frame", s.name},
                                                 {"regions", s.regions}, {"object", x},
                                                 {"label", nullptr},
                                                 {"overlaps", s.overlaps.count(x)
                                                                  ? s.overlaps.at(x)
                                                                  : nlohmann::ordered_json()}}
                              .dump()
                       << "\n";
      }
      continue;
    }
    std::optional<RegionId> best;
    support::PairResult best_score{SupportType::kNone, -1.0};
    for (RegionId b = 0; b < n; ++b) {
      if (b == *a || s.objects[b] == x) continue;
      const support::PairResult r = cls.support_score(*a, b);
      if (r.probability > best_score.probability) {
        best = b;
        best_score = r;
      }
    }
    const SupportType truth =
        best && s.objects[*best] != 0 ? s.truth(x, s.objects[*best]) : SupportType::kNone;
    const bool right = truth != SupportType::kNone && truth == best_score.type;
    if (models.errors && !right) write_object_error(s, models, x, *a, best, cls);
    if (!best || s.objects[*best] == 0) continue;
    cell.supporter_right += truth != SupportType::kNone;
    cell.supporter_type_right += right;
  }
  for (const auto& [target_object, expected] : s.targets) {
    // The target region: the largest region of that object.
    const std::optional<RegionId> t = largest_region(target_object);
    ++cell.targets;
    if (!t) {  // the segmentation lost the target: a wrong order with no plan
      cell.edit += static_cast<double>(expected.size());
      if (models.errors) {
        *models.errors << nlohmann::ordered_json{{"kind", "order"}, {"frame", s.name},
                                                 {"regions", s.regions}, {"target", target_object},
                                                 {"expected", expected}, {"got", nullptr}}
                              .dump()
                       << "\n";
      }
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
    SampleClassifier c1(models, s);
    const plan::FramePlan hp = plan::plan_scene(s.scene, s.scene.region(*t).label, c1.get(), opt);
    opt.inference = plan::Inference::kAllPairs;
    SampleClassifier c2(models, s);
    const plan::FramePlan ap = plan::plan_scene(s.scene, s.scene.region(*t).label, c2.get(), opt);
    const std::vector<int> got = to_objects(hp);
    if (models.errors && got != expected) {
      nlohmann::ordered_json e{{"kind", "order"}, {"frame", s.name}, {"regions", s.regions},
                               {"target", target_object}, {"expected", expected}, {"got", got}};
      nlohmann::ordered_json rel = nlohmann::ordered_json::array();
      for (const plan::PairQuery& q : hp.queries) {
        if (q.type == SupportType::kNone) continue;
        const auto ia = s.scene.index_of_label(q.supported);
        const auto ib = s.scene.index_of_label(q.supporter);
        rel.push_back({{"supported", q.supported},
                       {"supported_object", ia ? s.objects[*ia] : 0},
                       {"supporter", q.supporter},
                       {"supporter_object", ib ? s.objects[*ib] : 0},
                       {"type", support::to_string(q.type)},
                       {"p", q.probability},
                       {"truth", ia && ib ? support::to_string(s.truth(s.objects[*ia], s.objects[*ib]))
                                          : "?"}});
      }
      e["relations"] = rel;
      *models.errors << e.dump() << "\n";
    }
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

double share(std::size_t part, std::size_t whole) {
  return whole ? static_cast<double>(part) / static_cast<double>(whole) : 0.0;
}

/// The structure classifier's confusion matrix on a cell's regions; none without a structure
/// model or regions.
std::optional<classify::ConfusionMatrix> structure_confusion(const Cell& c, const EvalModels& models) {
  if (!models.structure || c.structure.size() == 0) return std::nullopt;
  return classify::evaluate(*models.structure, c.structure);
}

/// One row of the table; the structure column is NaN without a structure matrix.
void print_cell(const std::string& dataset, const std::string& regions, const Cell& c,
                const std::optional<classify::ConfusionMatrix>& structure) {
  std::printf("%-12s %-13s %7.1f %7zu %7.1f %7.1f %7zu %8.1f %9.1f %8zu %8.1f %8.1f %8.2f %8.1f "
              "%9.1f\n",
              dataset.c_str(), regions.c_str(),
              structure ? 100 * structure->accuracy() : std::nan(""),
              c.support_objects, 100 * share(c.supporter_right, c.support_objects),
              100 * share(c.supporter_type_right, c.support_objects), c.pairs(),
              100 * c.accuracy(), 100 * c.balanced(), c.targets, 100 * share(c.exact, c.targets),
              100 * share(c.exact_all_pairs, c.targets),
              c.targets ? c.edit / static_cast<double>(c.targets) : 0,
              c.plans ? static_cast<double>(c.calls) / static_cast<double>(c.plans) : 0,
              c.plans ? static_cast<double>(c.calls_all_pairs) / static_cast<double>(c.plans) : 0);
}

nlohmann::ordered_json cell_json(const Cell& c,
                                 const std::optional<classify::ConfusionMatrix>& structure = {}) {
  nlohmann::ordered_json j;
  if (structure) {
    const classify::ConfusionMatrix& m = *structure;
    j["structure_regions"] = m.total();
    j["structure_accuracy"] = m.accuracy();
    std::vector<std::vector<std::size_t>> rows;
    for (std::size_t t = 0; t < m.names().size(); ++t) {
      rows.emplace_back();
      for (std::size_t q = 0; q < m.names().size(); ++q) rows.back().push_back(m.count(t, q));
    }
    j["structure_classes"] = m.names();
    j["structure_confusion_truth_by_predicted"] = rows;
  }
  j["support_objects"] = c.support_objects;
  j["supporter_accuracy"] = share(c.supporter_right, c.support_objects);
  j["supporter_type_accuracy"] = share(c.supporter_type_right, c.support_objects);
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

int run_scaling(const EvalCliOptions& o, const EvalModels& models) {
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
    support::Scene scene = support::compose_side_by_side(parts, 3.0);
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
    std::vector<RegionId> kept;
    for (RegionId i = 0; i < keep.size(); ++i) {
      if (keep[i]) kept.push_back(i);
    }
    sample.scene = support::subset(sample.scene, kept);
    for (const auto& r : sample.scene.regions) sample.objects.push_back(r.label);
    sample.truth_objects.insert(sample.objects.begin(), sample.objects.end());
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
    score(sample, models, cell);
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

/// The segmented half of a labelled frame: the segmenter's regions with the structure classes
/// the classifier gives them, matched to the ground-truth objects.
Sample segmented_sample(const classify::LabelledFrame& lf, const Sample& gt, const EvalModels& models,
                        double overlap) {
  Sample sg;
  sg.scene = support::build_scene(lf.segmentation, lf.depth);
  if (models.structure) {
    (void)classify::apply_structure_classes(*models.structure, lf.segmentation, lf.depth, lf.rgb,
                                            sg.scene);
  }
  sg.objects = objects_of(sg.scene, plan::match_regions(lf.truth, lf.segmentation.labels, overlap));
  sg.name = gt.name;
  sg.regions = "segmented";
  sg.object_pixels = gt.object_pixels;
  if (models.errors) {
    // Share of each region's pixels on its matched object.
    std::map<std::uint16_t, std::size_t> size, on;
    const auto t = lf.truth.pixels();
    const auto l = lf.segmentation.labels.pixels();
    const std::vector<std::uint16_t> ids = sg.scene.labels();
    std::map<std::uint16_t, int> object_of_label;
    for (RegionId i = 0; i < ids.size(); ++i) object_of_label[ids[i]] = sg.objects[i];
    for (std::size_t i = 0; i < l.size(); ++i) {
      if (l[i] == 0) continue;
      ++size[l[i]];
      const auto it = object_of_label.find(l[i]);
      if (it != object_of_label.end() && it->second != 0 && t[i] == it->second) ++on[l[i]];
    }
    for (const std::uint16_t id : ids) {
      sg.purity.push_back(size[id] ? static_cast<double>(on[id]) / static_cast<double>(size[id]) : 0.0);
    }
    std::map<std::pair<int, std::uint16_t>, std::size_t> cross;
    for (std::size_t i = 0; i < l.size(); ++i) {
      if (t[i] != 0) ++cross[{t[i], l[i]}];
    }
    for (const auto& [key, count] : cross) {
      const auto [object, label] = key;
      const auto idx = sg.scene.index_of_label(label);
      nlohmann::ordered_json r{{"label", label}, {"pixels_of_object", count},
                               {"share_of_object", static_cast<double>(count) /
                                                       static_cast<double>(gt.object_pixels.at(object))}};
      if (idx) {
        const support::SceneRegion& R = sg.scene.region(*idx);
        r["region_pixels"] = R.pixels;
        r["region_object"] = sg.objects[*idx];
        r["structure"] = support::to_string(R.structure);
        r["plane"] = R.is_plane();
        r["takes_part"] = plan::takes_part(R);
      } else {
        r["region_pixels"] = label == 0 ? 0 : size[label];
        r["in_scene"] = false;
      }
      sg.overlaps[object].push_back(r);
    }
  }
  sg.truth = gt.truth;
  sg.truth_objects = gt.truth_objects;
  sg.targets = gt.targets;
  return sg;
}

int run_eval(const EvalCliOptions& o) {
  if (o.classifier != "geometric" && o.classifier != "learned" && o.classifier != "fused" &&
      o.classifier != "truth") {
    throw UsageError(std::string("--classifier") + ": " + "'" + o.classifier +
                     "' is not available: geometric, learned, fused or truth");
  }
  install_interrupt_handlers();
  EvalModels models;
  models.name = o.classifier;
  if (o.classifier == "learned" || o.classifier == "fused") {
    models.support = classify::LearnedSupportModel::load(classify::model_in(o.models, classify::default_support_model()));
  }
  if (o.classifier != "truth" && !o.scaling) {
    models.structure =
        classify::StructureClassifier::load(classify::model_in(o.models, classify::default_structure_model()));
  }
  if (o.scaling) return run_scaling(o, models);
  std::ofstream errors;
  if (!o.errors.empty()) {
    errors.open(o.errors);
    if (!errors) throw InputError(o.errors, "cannot write the --errors file");
    models.errors = &errors;
  }
  std::map<std::string, Cell> cells;  // "dataset|regions"
  const Calibration calib = Calibration::nyu_default();
  SegmenterConfig seg_config;
  set_segmenter_models(seg_config, o.models);
  const Segmenter segmenter(calib, seg_config);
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
      const synth::SynthRecording rec(synth::SynthSpec{seed, *kind, 1}, calib);
      const synth::Scene& scene = rec.sequence().at(0);
      const classify::LabelledFrame lf = classify::synth_frame(
          rec.frame(0), scene, "synth:" + std::to_string(seed) + ":" + kind_name, segmenter);
      const auto links = scene.active_links();
      Sample gt;
      gt.name = lf.name;
      gt.regions = "ground-truth";
      for (const std::uint16_t v : lf.truth.pixels()) {
        if (v) ++gt.object_pixels[v];
      }
      gt.scene = support::build_ground_truth_scene(scene, lf.truth, lf.depth);
      for (const auto& r : gt.scene.regions) gt.objects.push_back(r.label);
      gt.truth_objects.insert(gt.objects.begin(), gt.objects.end());
      gt.truth = [links](int a, int b) { return synth::support_class(links, a, b); };
      for (const auto& obj : scene.objects) {
        if (obj.structure != synth::StructureClass::kGraspable || !obj.present) continue;
        if (!gt.scene.index_of_label(static_cast<std::uint16_t>(obj.id))) continue;
        gt.targets.emplace_back(obj.id, synth::support_plan(links, obj.id).removal_order);
      }
      Cell& gt_cell = cells["synth-" + o.split + "|ground-truth"];
      Cell& seg_cell = cells["synth-" + o.split + "|segmented"];
      classify::structure_samples(lf, &gt_cell.structure, o.segmented ? &seg_cell.structure : nullptr);
      score(gt, models, gt_cell);
      if (o.segmented) score(segmented_sample(lf, gt, models, o.overlap), models, seg_cell);
    }
  }
  progress.finish();
  if (!o.segmented) cells.erase("synth-" + o.split + "|segmented");
  // OSD learn scenes.
  if (!o.osd.empty()) {
    if (o.support_truth.empty()) {
      throw UsageError(std::string("--support-truth") + ": " + "--osd needs --support-truth DIR");
    }
    const auto truths = plan::load_osd_support_dir(o.support_truth);
    auto rec = open_recording(o.osd);
    const Segmenter osd_segmenter(rec->info().calibration, seg_config);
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
      const classify::LabelledFrame lf = classify::osd_frame(*f, osd_segmenter);
      std::vector<support::RegionSpec> specs;
      for (const auto& ob : truth.objects) {
        const bool table = ob.structure == "furniture";
        specs.push_back({static_cast<std::uint16_t>(ob.id),
                         table ? RegionKind::kPlane : RegionKind::kObject,
                         table ? support::StructureClass::kFurniture
                               : support::StructureClass::kGraspable});
      }
      Sample gt;
      gt.name = stem;
      gt.regions = "ground-truth";
      for (const std::uint16_t v : lf.truth.pixels()) {
        if (v) ++gt.object_pixels[v];
      }
      gt.scene = support::build_scene_from_labels(lf.truth, lf.depth, specs);
      for (const auto& r : gt.scene.regions) gt.objects.push_back(r.label);
      gt.truth_objects.insert(gt.objects.begin(), gt.objects.end());
      gt.truth = [truth](int a, int b) { return truth.support(a, b); };
      for (const auto& t : truth.targets) gt.targets.emplace_back(t.target, t.order);
      Cell& gt_cell = cells["osd-learn|ground-truth"];
      Cell& seg_cell = cells["osd-learn|segmented"];
      classify::structure_samples(lf, &gt_cell.structure, o.segmented ? &seg_cell.structure : nullptr);
      score(gt, models, gt_cell);
      if (o.segmented) score(segmented_sample(lf, gt, models, o.overlap), models, seg_cell);
    }
    p2.finish();
    if (!o.segmented) cells.erase("osd-learn|segmented");
  }
  std::printf("classifier: %s; segmented regions take the ground-truth object holding >= %.0f %% "
              "of their pixels (structure classes: >= 50 %%)\n",
              o.classifier.c_str(), 100 * o.overlap);
  std::printf("%-12s %-13s %7s %7s %7s %7s %7s %8s %9s %8s %8s %8s %8s %8s %9s\n", "dataset",
              "regions", "struct%", "objects", "supp%", "type%", "pairs", "acc%", "bal.acc%",
              "targets", "exactH%", "exactA%", "edit", "callsH", "callsA");
  nlohmann::ordered_json j;
  j["classifier"] = o.classifier;
  j["overlap"] = o.overlap;
  for (const auto& [key, c] : cells) {
    const auto bar = key.find('|');
    const auto structure = structure_confusion(c, models);
    print_cell(key.substr(0, bar), key.substr(bar + 1), c, structure);
    j["results"][key] = cell_json(c, structure);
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
                  app.add_option("--kinds", o->kinds,
                                 "Synthetic scene kinds, comma-separated (default all four)")
                      ->delimiter(',');
                  app.add_option("--osd", o->osd, "OSD learn folder (labelled PCD scenes)");
                  app.add_option("--support-truth", o->support_truth,
                                 "OSD support ground truth folder (tests/data/osd-support)");
                  app.add_option("--classifier", o->classifier,
                                 "Support model: fused (default, the pipeline's), learned, "
                                 "geometric, or truth (checks the harness only)");
                  app.add_option("--models", o->models,
                                 "Folder of support.yml and structure.yml (default config/models)");
                  app.add_option("--overlap", o->overlap,
                                 "Share of a segmented region's pixels on one object to take its "
                                 "label");
                  app.add_flag("!--no-segmented", o->segmented, "Ground-truth regions only");
                  app.add_flag("--scaling", o->scaling,
                               "Calls of hierarchical vs all-pairs inference, 5 to 40 objects");
                  app.add_option("--json", o->json, "Write the figures as JSON");
                  app.add_option("--errors", o->errors,
                                 "Write every wrong object and order as JSON lines (the "
                                 "regions, the truth, what each model said)");
                  return [o] { return run_eval(*o); };
                });

}  // namespace unstack::cli
