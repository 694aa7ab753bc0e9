// The structure class of a region (DESIGN.md, "The method"): what a region is, for the support
// stage. Only graspable regions go on to support inference. One enum for the whole project: the
// synthetic scenes (synth/scene.hpp) record it per object, the classifier (classify/) predicts it.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace unstack {

enum class StructureClass : std::uint8_t { kFloor, kWall, kFurniture, kGraspable, kOther };

/// The four classes the structure classifier predicts (kOther is never predicted).
inline constexpr int kStructureClassCount = 4;

/// "floor", "wall", "furniture", "graspable", "other".
[[nodiscard]] constexpr std::string_view structure_class_name(StructureClass c) noexcept {
  switch (c) {
    case StructureClass::kFloor:
      return "floor";
    case StructureClass::kWall:
      return "wall";
    case StructureClass::kFurniture:
      return "furniture";
    case StructureClass::kGraspable:
      return "graspable";
    case StructureClass::kOther:
      break;
  }
  return "other";
}

/// The inverse of structure_class_name(); nullopt for any other text.
[[nodiscard]] constexpr std::optional<StructureClass> structure_class_from_name(
    std::string_view name) noexcept {
  for (int i = 0; i <= static_cast<int>(StructureClass::kOther); ++i) {
    const auto c = static_cast<StructureClass>(i);
    if (structure_class_name(c) == name) return c;
  }
  return std::nullopt;
}

}  // namespace unstack
