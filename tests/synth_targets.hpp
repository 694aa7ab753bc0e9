// The target the pipeline tests and benchmarks plan for on a synthetic sequence: the graspable
// object with most objects resting on it (directly or through others) that no event of the
// sequence touches, so it is present, in place, for the whole run. 0 when there is none.
#pragma once

#include <algorithm>
#include <vector>

#include "unstack/synth/ground_truth.hpp"
#include "unstack/synth/generator.hpp"
#include "unstack/synth/scene.hpp"

namespace unstack::testing {

inline int most_loaded_untouched_object(const synth::SceneSequence& seq) {
  std::vector<int> touched;
  for (const auto& e : seq.events) touched.push_back(e.object);
  int best = 0;
  std::size_t most = 0;
  const synth::Scene s0 = seq.at(0);
  for (const auto& o : s0.objects) {
    if (!o.present || o.structure != synth::StructureClass::kGraspable) continue;
    if (std::find(touched.begin(), touched.end(), o.id) != touched.end()) continue;
    const auto p = synth::support_plan(s0.active_links(), o.id);
    if (best == 0 || p.dependents.size() > most) best = o.id, most = p.dependents.size();
  }
  return best;
}

}  // namespace unstack::testing
