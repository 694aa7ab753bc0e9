#include "unstack/plan/frame_plan.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <unordered_map>

#include "unstack/support/inference.hpp"

namespace unstack::plan {
namespace {

using support::PairClassifier;
using support::PairResult;
using support::PlanStep;
using support::SupportGeometry;
using support::SupportRelation;
using support::SupportType;

double now_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// Forwards to the real classifier, logging every call and the time spent in it.
class RecordingClassifier final : public PairClassifier {
 public:
  explicit RecordingClassifier(PairClassifier& inner) : inner_(inner) {}
  PairResult classify(RegionId a, RegionId b) override {
    const double t0 = now_ms();
    const PairResult r = inner_.classify(a, b);
    ms_ += now_ms() - t0;
    calls_.push_back({a, b, r.type, r.probability});
    return r;
  }
  /// (supported a, supporter b) per call.
  struct Call {
    RegionId a, b;
    SupportType type;
    double probability;
  };
  [[nodiscard]] const std::vector<Call>& calls() const { return calls_; }
  [[nodiscard]] double ms() const { return ms_; }

 private:
  PairClassifier& inner_;
  std::vector<Call> calls_;
  double ms_ = 0;
};

void insert_sorted(std::vector<RegionId>& v, RegionId id) {
  if (!std::binary_search(v.begin(), v.end(), id)) v.insert(std::upper_bound(v.begin(), v.end(), id), id);
}

std::string name_of(std::span<const std::uint16_t> names, RegionId i) {
  return i < names.size() ? std::to_string(names[i]) : std::to_string(i);
}

std::vector<std::uint16_t> to_labels(std::span<const std::uint16_t> names,
                                     const std::vector<RegionId>& ids) {
  std::vector<std::uint16_t> out;
  out.reserve(ids.size());
  for (const RegionId i : ids) out.push_back(names[i]);
  std::sort(out.begin(), out.end());
  return out;
}

/// Simulates removals over the whole scene for physical_order().
class Simulation {
 public:
  Simulation(const SupportGeometry& g, const support::SupportPlan& plan, RegionId target,
             double margin, std::span<const std::uint16_t> names, std::size_t removable)
      : g_(g),
        target_(target),
        margin_(margin),
        names_(names),
        n_(g.bodies.size()),
        removable_(std::min(removable, g.bodies.size())) {
    present_.assign(n_, true);
    carries_.resize(n_);
    holds_.resize(n_);
    for (const PlanStep& s : plan.steps) carries_.at(s.removed) = s.carries;
    for (const auto* list : {&plan.tree.edges, &plan.tree.pruned}) {
      for (const SupportRelation& r : *list) insert_sorted(holds_.at(r.supporter), r.supported);
    }
    for (const support::ContactPatch& c : g.contacts) {
      if (c.supporter < n_ && c.supported < n_ && c.supporter != c.supported) {
        insert_sorted(holds_[c.supporter], c.supported);
      }
    }
    for (RegionId i = 0; i < n_; ++i) {
      was_supported_.push_back(support::check_rest(g_, i, present_, margin_).supported);
    }
  }

  /// Bodies that rest now and would not once `gone` are removed.
  [[nodiscard]] std::vector<RegionId> would_fall(const std::vector<RegionId>& gone) const {
    std::vector<bool> after = present_;
    for (const RegionId r : gone) after[r] = false;
    std::vector<RegionId> fall;
    for (RegionId y = 0; y < n_; ++y) {
      if (!after[y] || g_.bodies[y].fixed || !was_supported_[y]) continue;
      if (!support::check_rest(g_, y, present_, margin_).supported) continue;  // already down
      if (!support::check_rest(g_, y, after, margin_).supported) fall.push_back(y);
    }
    return fall;
  }

  [[nodiscard]] std::vector<RegionId> removal_set(RegionId x) const {
    std::vector<RegionId> s{x};
    for (const RegionId c : carries_[x]) {
      if (present_[c]) s.push_back(c);
    }
    return s;
  }

  /// Removes `x` after first removing, recursively, whatever its removal would drop. Returns false
  /// when that is impossible (`why` says why; what was safely removed on the way stays removed).
  bool remove_safely(RegionId x, std::vector<RegionId>& visiting, std::string& why) {
    visiting.push_back(x);
    for (int guard = 0; guard <= static_cast<int>(n_); ++guard) {
      const std::vector<RegionId> fall = would_fall(removal_set(x));
      if (fall.empty()) {
        commit(x, {}, "");
        visiting.pop_back();
        return true;
      }
      const RegionId f = fall.front();
      if (f >= removable_) {
        why = name_of(names_, f) + ", which the plan may not remove, would fall when " +
              name_of(names_, x) + " goes";
        break;
      }
      if (f == target_) {
        why = "removing " + name_of(names_, x) + " would leave the target " +
              name_of(names_, f) + " unsupported";
        break;
      }
      if (std::find(visiting.begin(), visiting.end(), f) != visiting.end()) {
        why = name_of(names_, x) + " and " + name_of(names_, f) + " hold each other up";
        break;
      }
      std::string inner;
      const bool had_reason = reason_for_.count(f) > 0;
      if (!had_reason) {
        reason_for_[f] = "removed before " + name_of(names_, x) +
                         ", whose removal would leave it unsupported";
      }
      if (!remove_safely(f, visiting, inner)) {
        if (!had_reason) reason_for_.erase(f);
        why = name_of(names_, f) + " would fall when " + name_of(names_, x) +
              " goes and cannot be removed first: " + inner;
        break;
      }
    }
    visiting.pop_back();
    return false;
  }

  /// Removes `x` unconditionally, recording a step.
  void commit(RegionId x, std::vector<RegionId> unsupported, std::string note) {
    const std::vector<RegionId> gone = removal_set(x);
    const std::vector<bool> loaded_before = loaded();
    for (const RegionId r : gone) present_[r] = false;
    const std::vector<bool> loaded_after = loaded();
    PlanStep step;
    step.removed = x;
    step.carries.assign(gone.begin() + 1, gone.end());
    std::sort(step.carries.begin(), step.carries.end());
    for (RegionId y = 0; y < n_; ++y) {
      if (present_[y] && loaded_before[y] && !loaded_after[y]) step.frees.push_back(y);
    }
    step.unsupported = std::move(unsupported);
    if (note.empty()) {
      if (auto it = reason_for_.find(x); it != reason_for_.end()) note = it->second;
    }
    out_.order.push_back(x);
    out_.steps.push_back(std::move(step));
    out_.notes.push_back(std::move(note));
  }

  PhysicalOrder run(const std::vector<RegionId>& order) {
    for (const RegionId x : order) {
      if (x >= n_) throw std::invalid_argument("physical_order: region outside the geometry");
      if (!present_[x]) continue;  // moved forward and already removed
      std::vector<RegionId> visiting;
      std::string why;
      if (!remove_safely(x, visiting, why)) {
        std::vector<RegionId> fall = would_fall(removal_set(x));
        std::sort(fall.begin(), fall.end());
        out_.stable = false;
        commit(x, std::move(fall), "leaves something unsupported: " + why);
      }
    }
    // `frees` names only objects the plan removes.
    std::vector<bool> planned(n_, false);
    for (const RegionId r : out_.order) planned[r] = true;
    for (PlanStep& st : out_.steps) {
      std::erase_if(st.frees, [&](RegionId r) { return !planned[r]; });
    }
    // Reordered when the objects differ from the paper's or come in another order.
    out_.reordered = out_.order != order;
    return std::move(out_);
  }

 private:
  [[nodiscard]] std::vector<bool> loaded() const {
    std::vector<bool> l(n_, false);
    for (RegionId y = 0; y < n_; ++y) {
      if (!present_[y]) continue;
      for (const RegionId z : holds_[y]) {
        if (present_[z]) l[y] = true;
      }
    }
    return l;
  }

  const SupportGeometry& g_;
  RegionId target_;
  double margin_;
  std::span<const std::uint16_t> names_;
  std::size_t n_;
  std::size_t removable_;  ///< bodies 0..removable_-1 may be removed
  std::vector<bool> present_;
  std::vector<bool> was_supported_;
  std::vector<std::vector<RegionId>> carries_;
  std::vector<std::vector<RegionId>> holds_;
  std::unordered_map<RegionId, std::string> reason_for_;
  PhysicalOrder out_;
};

PairQuery query_of(const FramePlan& p, RegionId supported, RegionId supporter, SupportType type,
                   double probability) {
  return PairQuery{p.label(supported), p.label(supporter), type, probability};
}

}  // namespace

const char* to_string(Inference inference) noexcept {
  return inference == Inference::kAllPairs ? "all-pairs" : "hierarchical";
}

PhysicalOrder physical_order(const SupportGeometry& geometry, const support::SupportPlan& plan,
                             RegionId target, double margin, std::span<const std::uint16_t> names,
                             std::size_t removable) {
  if (target >= geometry.bodies.size()) {
    throw std::invalid_argument("physical_order: target outside the geometry");
  }
  Simulation sim(geometry, plan, target, margin,
                 names.empty() ? std::span<const std::uint16_t>(geometry.labels) : names,
                 removable == 0 ? geometry.bodies.size() : removable);
  return sim.run(plan.order);
}

FramePlan plan_frame(std::span<const std::uint16_t> region_labels, std::uint16_t target_label,
                     PairClassifier& classifier, const PlanOptions& options,
                     const SupportGeometry* geometry) {
  const double t_start = now_ms();
  if (region_labels.empty()) {
    throw PlanError(PlanError::Kind::kEmptyScene, "the scene is empty: no regions to plan over");
  }
  FramePlan p;
  p.target = target_label;
  p.regions.assign(region_labels.begin(), region_labels.end());
  p.inference = options.inference;
  std::unordered_map<std::uint16_t, RegionId> index;
  for (RegionId i = 0; i < p.regions.size(); ++i) {
    if (p.regions[i] == 0) throw std::invalid_argument("plan_frame: region label 0");
    if (!index.emplace(p.regions[i], i).second) {
      throw std::invalid_argument("plan_frame: region label " + std::to_string(p.regions[i]) +
                                  " repeats");
    }
  }
  const auto t_it = index.find(target_label);
  if (t_it == index.end()) {
    throw PlanError(PlanError::Kind::kUnknownTarget,
                    "target " + std::to_string(target_label) + " is not one of the " +
                        std::to_string(p.regions.size()) + " regions of the scene");
  }
  const RegionId target = t_it->second;
  const std::size_t n = p.regions.size();
  if (geometry != nullptr && geometry->bodies.size() < n) {
    throw std::invalid_argument("plan_frame: geometry has " +
                                std::to_string(geometry->bodies.size()) + " bodies for " +
                                std::to_string(n) + " regions");
  }

  // Inference.
  RecordingClassifier recorder(classifier);
  const double t_infer = now_ms();
  const support::InferenceResult inferred =
      options.inference == Inference::kAllPairs
          ? support::infer_all_pairs(recorder, n, target)
          : support::infer_hierarchical(recorder, n, target);
  p.timings.infer_ms = now_ms() - t_infer;
  p.timings.classify_ms = recorder.ms();
  p.classifier_calls = inferred.classifier_calls;
  p.all_pairs_calls = n * (n - 1);
  p.queries.reserve(recorder.calls().size());
  for (const auto& c : recorder.calls()) p.queries.push_back(query_of(p, c.a, c.b, c.type, c.probability));

  // Tree and order; cycles broken at their least probable edge.
  const double t_order = now_ms();
  std::vector<SupportRelation> relations = inferred.relations;
  for (;;) {
    try {
      p.support = support::plan_support_order(n, target, relations);
      break;
    } catch (const support::SupportCycleError& e) {
      if (!options.break_cycles) throw;
      const std::vector<RegionId>& cyc = e.cycle();
      std::size_t worst = relations.size();
      for (std::size_t k = 0; k + 1 < cyc.size(); ++k) {
        for (std::size_t r = 0; r < relations.size(); ++r) {
          if (relations[r].supporter == cyc[k] && relations[r].supported == cyc[k + 1] &&
              relations[r].type != SupportType::kNone &&
              (worst == relations.size() || relations[r].probability < relations[worst].probability)) {
            worst = r;
          }
        }
      }
      if (worst == relations.size()) throw;  // cannot happen: the cycle is made of relations
      const SupportRelation& w = relations[worst];
      p.dropped.push_back(query_of(p, w.supported, w.supporter, w.type, w.probability));
      std::string cycle_text;
      for (std::size_t k = 0; k < cyc.size(); ++k) {
        cycle_text += (k > 0 ? " -> " : "") + std::to_string(p.label(cyc[k]));
      }
      p.notes.push_back("support cycle " + cycle_text + ": dropped " +
                        std::to_string(p.label(w.supporter)) + " -> " +
                        std::to_string(p.label(w.supported)) + " (p = " +
                        std::to_string(w.probability) + ")");
      relations.erase(relations.begin() + static_cast<std::ptrdiff_t>(worst));
    }
  }
  p.timings.order_ms = now_ms() - t_order;

  // The physical check.
  const double t_check = now_ms();
  if (options.physical_check) {
    p.physically_checked = true;
    SupportGeometry fallback;
    if (geometry == nullptr) fallback = SupportGeometry::from_relations(n, relations);
    const SupportGeometry& g = geometry != nullptr ? *geometry : fallback;
    p.geometric_check = std::any_of(g.bodies.begin(), g.bodies.end(),
                                    [](const support::BodyGeometry& b) { return b.known; });
    std::vector<std::uint16_t> names = p.regions;
    if (g.labels.size() == g.bodies.size()) names = g.labels;
    const PhysicalOrder phys =
        physical_order(g, p.support, target, options.stability_margin, names, n);
    p.reordered = phys.reordered;
    p.stable = phys.stable;
    for (std::size_t k = 0; k < phys.order.size(); ++k) {
      const PlanStep& s = phys.steps[k];
      FrameStep fs{p.label(s.removed), to_labels(names, s.carries), to_labels(names, s.frees),
                   to_labels(names, s.unsupported), phys.notes[k]};
      if (!fs.note.empty() && !fs.unsupported.empty()) p.notes.push_back(fs.note);
      p.order.push_back(fs.remove);
      p.steps.push_back(std::move(fs));
    }
  } else {
    p.stable = p.support.stable();
    for (const PlanStep& s : p.support.steps) {
      p.order.push_back(p.label(s.removed));
      p.steps.push_back(FrameStep{p.label(s.removed), to_labels(p.regions, s.carries),
                                  to_labels(p.regions, s.frees),
                                  to_labels(p.regions, s.unsupported), ""});
    }
  }
  p.timings.check_ms = now_ms() - t_check;
  p.timings.total_ms = now_ms() - t_start;
  return p;
}

nlohmann::ordered_json to_json(const FramePlan& p) {
  using nlohmann::ordered_json;
  const auto rel_json = [](std::uint16_t supporter, std::uint16_t supported, SupportType type,
                           double probability) {
    return ordered_json{{"supporter", supporter},
                        {"supported", supported},
                        {"type", support::to_string(type)},
                        {"probability", probability}};
  };
  const auto labels = [&](const std::vector<RegionId>& ids) {
    std::vector<std::uint16_t> out;
    for (const RegionId i : ids) out.push_back(p.label(i));
    return out;
  };
  ordered_json j;
  j["format"] = "unstack-plan/1";
  j["target"] = p.target;
  j["regions"] = p.regions;
  j["inference"] = to_string(p.inference);
  j["classifier_calls"] = p.classifier_calls;
  j["all_pairs_calls"] = p.all_pairs_calls;
  ordered_json matrix = ordered_json::array();
  for (const PairQuery& q : p.queries) {
    matrix.push_back(rel_json(q.supporter, q.supported, q.type, q.probability));
  }
  j["support_matrix"] = std::move(matrix);
  ordered_json dropped = ordered_json::array();
  for (const PairQuery& q : p.dropped) {
    dropped.push_back(rel_json(q.supporter, q.supported, q.type, q.probability));
  }
  j["dropped"] = std::move(dropped);
  // The tree.
  const support::SupportTree& t = p.support.tree;
  ordered_json tree;
  tree["root"] = p.label(t.root);
  ordered_json nodes = ordered_json::array();
  for (const support::TreeNode& node : t.nodes) {
    nodes.push_back(ordered_json{{"id", p.label(node.id)},
                                 {"level", node.level},
                                 {"parents", labels(node.parents)},
                                 {"children", labels(node.children)},
                                 {"carried_by", labels(node.containers)}});
  }
  tree["nodes"] = std::move(nodes);
  for (const auto& [key, list] : {std::pair{"edges", &t.edges}, std::pair{"pruned", &t.pruned}}) {
    ordered_json arr = ordered_json::array();
    for (const SupportRelation& r : *list) {
      arr.push_back(rel_json(p.label(r.supporter), p.label(r.supported), r.type, r.probability));
    }
    tree[key] = std::move(arr);
  }
  j["tree"] = std::move(tree);
  std::vector<std::uint16_t> paper;
  for (const RegionId i : p.support.order) paper.push_back(p.label(i));
  j["paper_order"] = paper;
  j["order"] = p.order;
  j["initially_free"] = labels(p.support.initially_free);
  ordered_json steps = ordered_json::array();
  for (std::size_t k = 0; k < p.steps.size(); ++k) {
    const FrameStep& s = p.steps[k];
    ordered_json js{{"step", k + 1},         {"remove", s.remove},
                    {"carries", s.carries},  {"frees", s.frees},
                    {"unsupported", s.unsupported}};
    if (!s.note.empty()) js["note"] = s.note;
    steps.push_back(std::move(js));
  }
  j["steps"] = std::move(steps);
  j["physical_check"] = p.physically_checked
                            ? (p.geometric_check ? "centre-of-mass" : "topological")
                            : "off";
  j["reordered"] = p.reordered;
  j["stable"] = p.stable;
  j["notes"] = p.notes;
  j["timings_ms"] = ordered_json{{"classify", p.timings.classify_ms},
                                 {"infer", p.timings.infer_ms},
                                 {"order", p.timings.order_ms},
                                 {"check", p.timings.check_ms},
                                 {"total", p.timings.total_ms}};
  return j;
}

}  // namespace unstack::plan
