// The structure stage of the product pipeline, after segmentation (perception_stages.hpp): the
// structure class of every region of a new segmentation (floor / wall / furniture / graspable /
// other, classify/structure.hpp), once per segmentation and reused until the next one.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>

#include "unstack/core/structure.hpp"
#include "unstack/pipeline/stage.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack::classify {
class StructureClassifier;
}  // namespace unstack::classify

namespace unstack::pipeline {

/// A region's structure class as the structure stage found it.
struct RegionStructure {
  StructureClass cls = StructureClass::kOther;
  std::string name;  ///< "floor", "wall", "furniture", "graspable", "other"
  double probability = 0.0;
};

/// Output of StructureStage, on every frame: the classes of the segmentation in force.
struct SceneStructure {
  std::shared_ptr<const std::map<std::uint16_t, RegionStructure>> classes;  ///< by region id
  std::shared_ptr<const Segmentation> of;  ///< the segmentation classified (null before one)
  bool fresh = false;                      ///< classified on this frame
};

/// Stateful. Event field "structure" ({"<id>": {"class", "p"}}) on the frames that classified.
class StructureStage {
 public:
  static constexpr bool kStateful = true;
  /// `models_dir`: folder of structure.yml; empty = the installed config/models.
  /// @throws ConfigError naming the model file when it is missing or unreadable.
  explicit StructureStage(const std::filesystem::path& models_dir = {});
  [[nodiscard]] std::string_view name() const { return "structure"; }
  void process(FrameContext& ctx);

 private:
  std::shared_ptr<const classify::StructureClassifier> classifier_;
  SceneStructure current_;
};

}  // namespace unstack::pipeline
