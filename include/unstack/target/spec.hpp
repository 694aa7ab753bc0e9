// How the user names the object to pick: `--target SPEC`.
//
//   region:N       region id N of the segmentation (ids are >= 1; stable across incremental
//                  segmentation, followed by overlap otherwise)
//   px:X,Y         the region under RGB pixel (X, Y) of the first frame (x right, y down, from 0)
//   label:N        ground-truth instance label N of labelled data: the synthetic object id, or for
//                  OSD-convention sources (source "pcd") the object id label / 10
//   template:NAME  SIFT detection of config/templates/NAME.png, or of the image at NAME when it
//                  contains a '/' or ends in .png / .jpg / .ppm
//
// OpenCV stays out of this header.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "unstack/core/error.hpp"

namespace unstack::target {

enum class SpecKind : std::uint8_t { kRegion, kPixel, kLabel, kTemplate };
const char* to_string(SpecKind k);

struct TargetSpec {
  SpecKind kind = SpecKind::kRegion;
  std::uint16_t id = 0;   ///< region id or label (kRegion, kLabel)
  int x = 0, y = 0;       ///< pixel (kPixel)
  std::string name;       ///< template name or path as given (kTemplate)
  std::string text;       ///< the spec as given
};

/// Bad `--target` syntax: exit code 2 (usage). The message quotes the spec and the accepted forms.
class SpecError : public Error {
 public:
  using Error::Error;
  [[nodiscard]] ExitCode exit_code() const noexcept override { return ExitCode::kUsage; }
};

/// Parses a target spec; throws SpecError naming what is wrong.
[[nodiscard]] TargetSpec parse_target(std::string_view spec);

/// The file a template spec names: `name` itself when it looks like a path (contains '/' or ends
/// in an image extension), else `templates_dir`/NAME.png.
[[nodiscard]] std::string template_path(const std::string& name, const std::string& templates_dir);

/// config/templates of the source tree (compiled in), overridden by $UNSTACK_TEMPLATES.
[[nodiscard]] std::string default_templates_dir();

}  // namespace unstack::target
