// Seeded generator of physically plausible clutter scenes and of scene sequences.
//
// Same seed and kind, same scene, bit for bit, on every platform (Rng in scene.hpp). The scenes are
// plausible by construction: every graspable object rests on its supporters' top faces (or leans on
// a side face, or lies on a container's inner floor), no two objects interpenetrate (oriented-box
// separating-axis test with 0.5 mm tolerance at placement), and the centre of mass of every object
// that is not leaning lies over its support polygon. docs/SYNTH.md describes the situations.
#pragma once

#include <cstdint>
#include <vector>

#include "unstack/synth/scene.hpp"

namespace unstack::synth {

/// One scene of the given kind from `seed`. Never throws for any seed.
[[nodiscard]] Scene generate_scene(std::uint64_t seed, SceneKind kind);

/// A change in a sequence: from frame `frame` on.
struct SequenceEvent {
  enum class Type : std::uint8_t { kRemove, kAdd, kMove, kHandEnter, kHandLeave };
  int frame = 0;
  Type type = Type::kRemove;
  int object = 0;  ///< object id (for the hand events, the hand's id)
  Eigen::Isometry3d T_WO = Eigen::Isometry3d::Identity();  ///< kMove: the new pose
};
const char* to_string(SequenceEvent::Type t);

/// A scene over `frames` frames. `scene` holds every object that is ever present, with its pose
/// and presence at frame 0; `at(i)` applies the events up to frame i, the hand's motion and the
/// camera jitter. Static kinds have no events and no jitter.
struct SceneSequence {
  Scene scene;
  int frames = 1;
  std::vector<SequenceEvent> events;                    ///< sorted by frame
  int hand_id = 0;                                      ///< 0 when there is no hand
  Eigen::Vector3d hand_from = Eigen::Vector3d::Zero();  ///< hand position (world) when it enters
  Eigen::Vector3d hand_to = Eigen::Vector3d::Zero();    ///< ... and when it leaves
  double jitter_rotation = 0.0;     ///< radians, std of the per-frame camera rotation jitter
  double jitter_translation = 0.0;  ///< metres, std of the per-frame camera translation jitter

  /// The scene as it is at frame `i` (0 <= i < frames): poses, presence, camera pose.
  [[nodiscard]] Scene at(int i) const;
};

/// A sequence from `seed`: for kind kSequence a mixed scene with a removal, an addition, a move, a
/// hand passing through and camera jitter; for the other kinds the static scene held `frames`
/// times.
[[nodiscard]] SceneSequence generate_sequence(std::uint64_t seed, SceneKind kind, int frames);

/// The fixed dataset split by seed (docs/SYNTH.md): seed % 10 in 0..7 train, 8 validation, 9 test.
enum class Split : std::uint8_t { kTrain, kValidation, kTest };
[[nodiscard]] Split split_of_seed(std::uint64_t seed) noexcept;
const char* to_string(Split s);

}  // namespace unstack::synth
