#include <map>
#include <nlohmann/json.hpp>

#include "unstack/synth/ground_truth.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack::synth {

namespace {

nlohmann::json matrix(const Eigen::Isometry3d& T) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 4; ++c) row.push_back(T.matrix()(r, c));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// Relations and plans for one state of the scene (the present objects).
nlohmann::json state_json(const Scene& s) {
  const auto links = s.active_links();
  nlohmann::json st;
  nlohmann::json present = nlohmann::json::array();
  for (const auto& o : s.objects) {
    if (o.present) present.push_back(o.id);
  }
  st["present"] = present;
  nlohmann::json rel = nlohmann::json::array();
  for (const auto& l : links) {
    rel.push_back(
        {{"supported", l.supported}, {"supporter", l.supporter}, {"type", to_string(l.type)}});
  }
  st["support"] = rel;
  // Every ordered pair of present objects: support_matrix[a][b] = how b supports a (0 none,
  // 1 below, 2 side, 3 contain), rows and columns in the order of "present".
  nlohmann::json m = nlohmann::json::array();
  for (const auto& a : s.objects) {
    if (!a.present) continue;
    nlohmann::json row = nlohmann::json::array();
    for (const auto& b : s.objects) {
      if (b.present) row.push_back(support_code(support_class(links, a.id, b.id)));
    }
    m.push_back(row);
  }
  st["support_matrix"] = m;
  nlohmann::json plans = nlohmann::json::array();
  for (const auto& o : s.objects) {
    if (!o.present || o.structure != StructureClass::kGraspable) continue;
    const SupportPlan p = support_plan(links, o.id);
    nlohmann::json tree = nlohmann::json::array();
    for (const auto& e : p.tree) {
      tree.push_back({{"child", e.child}, {"parent", e.parent}, {"type", to_string(e.type)}});
    }
    plans.push_back({{"target", o.id},
                     {"dependents", p.dependents},
                     {"levels", p.levels},
                     {"tree", tree},
                     {"level_order", p.level_order},
                     {"removal_order", p.removal_order}});
  }
  st["plans"] = plans;
  return st;
}

}  // namespace

std::string ground_truth_json(const SceneSequence& seq,
                              const std::vector<std::string>& label_files) {
  nlohmann::json j;
  const Scene& s = seq.scene;
  j["format"] = "unstack-synth-gt/1";
  j["seed"] = s.seed;
  j["kind"] = to_string(s.kind);
  j["split"] = to_string(split_of_seed(s.seed));
  j["world"] = "z up, floor z = 0, metres; camera frame D x right, y down, z forward";
  nlohmann::json objects = nlohmann::json::array();
  for (const auto& o : s.objects) {
    nlohmann::json parts = nlohmann::json::array();
    for (const auto& p : o.parts) {
      parts.push_back({{"shape", to_string(p.shape)},
                       {"T_OP", matrix(p.T_OP)},
                       {"size", vec(p.size)},
                       {"wall", p.wall}});
    }
    objects.push_back({{"id", o.id},
                       {"kind", to_string(o.kind)},
                       {"structure", to_string(o.structure)},
                       {"T_WO", matrix(o.T_WO)},
                       {"dims", vec(o.dims)},
                       {"parts", parts},
                       {"ir_reflectivity", o.material.ir_reflectivity},
                       {"shiny", o.material.shiny}});
  }
  j["objects"] = objects;
  nlohmann::json events = nlohmann::json::array();
  for (const auto& e : seq.events) {
    nlohmann::json ev = {{"frame", e.frame}, {"type", to_string(e.type)}, {"object", e.object}};
    if (e.type == SequenceEvent::Type::kMove) ev["T_WO"] = matrix(e.T_WO);
    events.push_back(ev);
  }
  j["events"] = events;
  // Frames share states: a state changes only at an event.
  std::map<std::vector<bool>, int> state_of;
  nlohmann::json states = nlohmann::json::array();
  nlohmann::json frames = nlohmann::json::array();
  for (int i = 0; i < seq.frames; ++i) {
    const Scene si = seq.at(i);
    std::vector<bool> key;
    for (const auto& o : si.objects) key.push_back(o.present);
    // A move changes relations' geometry but not the support graph; keep states by presence.
    auto it = state_of.find(key);
    if (it == state_of.end()) {
      it = state_of.emplace(key, static_cast<int>(states.size())).first;
      states.push_back(state_json(si));
    }
    nlohmann::json f = {{"index", i}, {"state", it->second}, {"T_WD", matrix(si.T_WD)}};
    if (static_cast<std::size_t>(i) < label_files.size() && !label_files[i].empty()) {
      f["labels"] = label_files[static_cast<std::size_t>(i)];
    }
    if (seq.hand_id != 0 && si.object(seq.hand_id).present) {
      f["hand_T_WO"] = matrix(si.object(seq.hand_id).T_WO);
    }
    frames.push_back(f);
  }
  j["states"] = states;
  j["frames"] = frames;
  return j.dump(1);
}

}  // namespace unstack::synth
