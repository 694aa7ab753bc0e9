// Change detection: does this frame still show the scene the current plan was made for?
//
// Two plain objects:
//  - compare_depth(): a noise-aware difference of two registered depth images (RGB grid, metres,
//    0 = no reading). A pixel changed when its depth differs from *every* reference depth in a
//    small window (so a camera shaking by a pixel or two changes nothing at object edges) by more
//    than a threshold that grows with distance squared like the Kinect's noise and quantisation.
//    Speckles are removed and only connected blobs of a minimum area count.
//  - SceneMonitor: the stateful decision on top of it. It holds the reference (the depth of the
//    scene of the current plan) and the previous frame; a re-plan is due only when the frame
//    differs from the reference AND the scene has settled (the frame-to-frame difference has
//    stayed below the blob threshold for `settle_frames` frames). A hand passing through the view
//    moves every frame, so it never settles and never triggers a re-plan; when it leaves, the
//    scene equals the reference again, or shows what the hand changed, which is re-planned once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "unstack/core/image.hpp"
#include "unstack/depth/depth_stage.hpp"  // MaskImage, kinect_sigma_z

namespace unstack::change {

struct ChangeConfig {
  /// Threshold = abs + sigmas * sigma_z(z) + quant_steps * (quant_coeff * z^2), metres, with
  /// sigma_z the Kinect axial noise (Nguyen et al.) and quant_coeff * z^2 its disparity step.
  double abs = 0.006;
  double sigmas = 3.0;
  double quant_steps = 2.0;
  double quant_coeff = 2.85e-3;
  /// Half-size of the reference window a pixel is compared against (pixels): the tolerance to
  /// camera shake and to depth edges moving by a pixel.
  int tolerance_px = 2;
  /// Pixels are compared on a grid subsampled by this factor (1 = every pixel).
  int step = 2;
  /// A change is a connected blob of at least this many changed pixels (full-resolution pixels).
  std::size_t min_blob_pixels = 150;
  /// Frames in a row without frame-to-frame change before a change counts as settled.
  int settle_frames = 4;
  /// The change mask handed on (to incremental segmentation) is dilated by this many pixels.
  int mask_margin = 6;
};

/// One connected blob of change.
struct ChangeBlob {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  ///< bounding box on the full grid, inclusive
  std::size_t pixels = 0;              ///< changed pixels (full-resolution estimate)
  /// Share of the blob's pixels that came nearer to the camera (something appeared or moved in)
  /// rather than farther (something went away); 0..1.
  double nearer_share = 0.0;
};

/// What compare_depth() found.
struct ChangeMap {
  MaskImage mask;                ///< full grid, 1 = inside a kept blob (dilated by mask_margin)
  std::vector<ChangeBlob> blobs;  ///< kept blobs, largest first
  std::size_t changed_pixels = 0;  ///< sum over kept blobs
  [[nodiscard]] bool any() const noexcept { return !blobs.empty(); }
};

/// The noise threshold at depth z (metres).
[[nodiscard]] double change_threshold(double z, const ChangeConfig& config);

/// Compares `current` with `reference` (same size; throws std::invalid_argument otherwise).
/// Pixels without a reading in either image never count as changed.
[[nodiscard]] ChangeMap compare_depth(const DepthImage& current, const DepthImage& reference,
                                      const ChangeConfig& config = {});

/// The monitor's verdict for one frame.
enum class SceneState : std::uint8_t {
  kFirst,     ///< the first frame: plan it
  kStatic,    ///< same scene as the plan's: reuse everything
  kChanging,  ///< differs from the plan's scene or moving, not settled: keep the old plan
  kSettled,   ///< differs from the plan's scene and has settled: re-plan (the frame is the new reference)
};

/// "first", "static", "changing", "settled".
[[nodiscard]] std::string_view to_string(SceneState state) noexcept;

struct MonitorVerdict {
  SceneState state = SceneState::kStatic;
  bool replan = false;         ///< kFirst or kSettled
  bool moving = false;         ///< changed from the previous frame
  ChangeMap vs_reference;      ///< against the plan's scene (empty for kFirst)
  int still_frames = 0;        ///< frames in a row without frame-to-frame change
};

struct PreparedDepth;  // a frame on the comparison grid (change_detector.cpp)

/// Stateful; one frame at a time, in order (a serial pipeline stage). Each frame is subsampled and
/// min/max-filtered once, then compared with the previous frame and with the reference.
class SceneMonitor {
 public:
  explicit SceneMonitor(ChangeConfig config = {}) : config_(config) {}

  /// Frames without depth (empty image) are answered kChanging without touching the state.
  [[nodiscard]] MonitorVerdict update(const DepthImage& depth);

  /// Forget the reference (the next frame is planned as a first frame).
  void reset() noexcept;
  [[nodiscard]] const ChangeConfig& config() const noexcept { return config_; }
  /// The depth of the scene the current plan was made for (empty before the first frame).
  [[nodiscard]] const DepthImage& reference() const noexcept { return reference_depth_; }

 private:
  ChangeConfig config_;
  std::shared_ptr<const PreparedDepth> reference_;
  std::shared_ptr<const PreparedDepth> previous_;
  DepthImage reference_depth_;
  int still_ = 0;
};

}  // namespace unstack::change
