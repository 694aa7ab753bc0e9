// The scene geometry the support module reasons over: the regions of one frame in a
// gravity-aligned frame, with the per-region and per-pair image quantities the pair features need.
//
// Frames. C is the RGB camera frame (x right, y down, z forward, metres). G is gravity-aligned:
// z up (against gravity), z = 0 on the ground plane (the lowest horizontal plane region of the
// scene, see GroundPlane), x the camera's x axis made horizontal, y = z x x (away from the camera
// for a level camera). p_G = R_GC p_C + t_GC. Heights are G's z, metres. Footprints are polygons in
// G's (x, y) plane.
//
// Region index. A Scene holds n regions at indices 0..n-1 (support::RegionId, the index every
// PairClassifier and inference see), in increasing label id order; `SceneRegion::label` keeps the
// label id of the segmentation's label image (or of the ground-truth labels).
//
// PCL and OpenCV stay out of this header.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "unstack/core/image.hpp"
#include "unstack/depth/depth_stage.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/support/relations.hpp"

namespace unstack::support {

/// The structure class of a region (DESIGN.md "The method"), when known. The values mirror
/// synth::StructureClass plus kUnknown (what a segmentation gives before classification).
enum class StructureClass : std::uint8_t {
  kUnknown,
  kFloor,
  kWall,
  kFurniture,
  kGraspable,
  kOther
};

/// "unknown", "floor", "wall", "furniture", "graspable", "other".
[[nodiscard]] std::string_view to_string(StructureClass c) noexcept;

/// A convex polygon in G's horizontal (x, y) plane, counter-clockwise, no repeated vertex. May be
/// degenerate (fewer than 3 vertices: a point or a segment, area 0).
using Polygon2 = std::vector<Eigen::Vector2d>;

/// Number of k-DOP axes used to approximate a region's 3D convex hull (see SceneRegion::dop_min).
inline constexpr std::size_t kDopAxes = 13;
/// The k-DOP axes in G (unit): x, y, z, the 6 face diagonals and the 4 space diagonals.
[[nodiscard]] const std::array<Eigen::Vector3d, kDopAxes>& dop_axes() noexcept;

/// One region as the support module sees it. All 3D quantities are in G, metres.
struct SceneRegion {
  std::uint16_t label = 0;  ///< label id in the label image (>= 1)
  RegionKind kind = RegionKind::kObject;
  StructureClass structure = StructureClass::kUnknown;

  std::size_t pixels = 0;              ///< labelled pixels (with or without depth)
  std::size_t valid_pixels = 0;        ///< ... with a 3D point
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  ///< 2D pixel bounding box, inclusive

  /// A deterministic subsample of the region's 3D points (every k-th valid pixel in raster order),
  /// at most SceneConfig::max_points, with the unit normals at the same pixels (NaN when unknown).
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;

  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< mean of all valid points
  Eigen::Vector3d box_min = Eigen::Vector3d::Zero();   ///< axis-aligned box of all valid points
  Eigen::Vector3d box_max = Eigen::Vector3d::Zero();
  /// Robust heights: the SceneConfig::height_percentile and 1 - that percentile of the heights of
  /// all valid points (a few flying pixels do not move them). top >= bottom.
  double bottom = 0.0;
  double top = 0.0;
  double radius = 0.0;      ///< circumscribing sphere about `centroid` (max distance, subsample)
  double mean_depth = 0.0;  ///< mean camera depth (C's z) of the valid points, metres

  Polygon2 footprint;      ///< convex hull of all valid points projected on the ground plane
  Polygon2 top_footprint;  ///< ... of the points within SceneConfig band of `top`
  Polygon2 base;           ///< ... of the points within SceneConfig band of `bottom`
  /// What can hold something up: top_footprint, or the whole footprint when the visible top band
  /// covers less than half of it (the top hidden under what rests on it).
  Polygon2 support_polygon;
  double footprint_area = 0.0;  ///< m^2

  /// The region's 3D convex hull approximated by a 26-DOP: for each dop_axes()[k] the min and max
  /// of axis . p over the subsampled points. A superset of the hull.
  std::array<float, kDopAxes> dop_min{};
  std::array<float, kDopAxes> dop_max{};

  /// Share of the subsampled points with a known normal that face up (within
  /// SceneConfig::up_angle_deg of G's z) and that face sideways (within it of horizontal).
  double up_share = 0.0;
  double side_share = 0.0;

  /// Pixel indices (y * width + x) of the region's image boundary: its pixels with a 4-neighbour
  /// outside the region or outside the image, in raster order.
  std::vector<std::uint32_t> boundary;

  [[nodiscard]] bool is_plane() const noexcept { return kind == RegionKind::kPlane; }
  [[nodiscard]] double height() const noexcept { return top - bottom; }
};

/// The ground plane the heights are measured from.
struct GroundPlane {
  Eigen::Vector3d up_C = Eigen::Vector3d(0, -1, 0);  ///< unit, C, against gravity
  /// Height of C's origin (the camera) above the ground plane, metres.
  double camera_height = 0.0;
  /// Index of the plane region that defines it, or nullopt when no horizontal plane region
  /// exists (then the ground is the lowest valid point of the scene,
  /// SceneConfig::height_percentile).
  std::optional<RegionId> region;
};

/// How the scene is built.
struct SceneConfig {
  std::size_t max_points = 160;     ///< subsample size per region (bounded cost per pair)
  double height_percentile = 0.01;  ///< robust bottom / top, share of points ignored at each end
  /// Top footprint and base: points within max(band_abs, band_rel * height) of top / bottom.
  double band_abs = 0.015;
  double band_rel = 0.2;
  double up_angle_deg = 30.0;  ///< normal classes for up_share / side_share
  /// A plane region is horizontal (a ground candidate) when its mean normal is within this angle
  /// of up.
  double horizontal_plane_deg = 15.0;
  /// Two regions border in the image when a boundary pixel of one has, along a row or column, a
  /// pixel of the other within this many pixels with only unlabelled (0) pixels between.
  int contact_radius = 3;
};

/// Per-region description given to the label-image builder.
struct RegionSpec {
  std::uint16_t label = 0;
  RegionKind kind = RegionKind::kObject;
  StructureClass structure = StructureClass::kUnknown;
};

/// The regions of one frame, gravity-aligned, and their image adjacency.
struct Scene {
  std::vector<SceneRegion> regions;  ///< index = RegionId, increasing label order
  Eigen::Matrix3d R_GC = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_GC = Eigen::Vector3d::Zero();
  GroundPlane ground;
  /// "accelerometer", "dominant-plane" (as given by the depth stage / segmentation), "plane-region"
  /// (from the largest plane region's normal) or "assumed" (camera taken as level: gravity = +y).
  std::string gravity_source;
  int width = 0, height = 0;  ///< image size
  SceneConfig config;

  /// contact[a * n + b]: number of boundary pixels of a that touch b (SceneConfig::contact_radius).
  std::vector<std::uint32_t> contact;
  /// depth_gap_sum[a * n + b]: sum over those contacts where both pixels have depth of
  /// (z_b - z_a) in C (metres: > 0 when b lies behind a); depth_gap_abs_sum the sum of |z_b - z_a|;
  /// depth_gap_count the number of such contacts.
  std::vector<float> depth_gap_sum;
  std::vector<float> depth_gap_abs_sum;
  std::vector<std::uint32_t> depth_gap_count;

  [[nodiscard]] std::size_t size() const noexcept { return regions.size(); }
  [[nodiscard]] const SceneRegion& region(RegionId i) const { return regions.at(i); }
  /// The index of the region with this label id, if any.
  [[nodiscard]] std::optional<RegionId> index_of_label(std::uint16_t label) const noexcept;
  /// Label ids by index (the mapping RegionId -> label id).
  [[nodiscard]] std::vector<std::uint16_t> labels() const;
  [[nodiscard]] std::uint32_t contact_count(RegionId a, RegionId b) const {
    return contact[a * regions.size() + b];
  }
  /// A camera-frame point in G.
  [[nodiscard]] Eigen::Vector3d to_gravity(const Eigen::Vector3d& p_C) const {
    return R_GC * p_C + t_GC;
  }
};

/// The builder every other one uses: the regions of `labels` listed in `specs` (labels not listed
/// are ignored, i.e. treated as unlabelled), their points from `cloud` (RGB grid, C, NaN = none,
/// same size as `labels`), normals from `normals` (may be empty), and gravity (unit, C; nullopt:
/// from the largest plane region, else the camera is assumed level).
///
/// @throws std::invalid_argument when the images differ in size or a spec repeats a label.
[[nodiscard]] Scene build_scene(const LabelImage& labels, const Cloud& cloud,
                                const NormalImage& normals,
                                const std::optional<Eigen::Vector3d>& gravity_C,
                                std::string gravity_source, std::span<const RegionSpec> specs,
                                const SceneConfig& config = {});

/// The regions of a segmentation over the depth stage's output of the same frame (its cloud,
/// normals; gravity from the segmentation, else from the depth stage). Kinds from the
/// segmentation, structure kUnknown.
[[nodiscard]] Scene build_scene(const Segmentation& segmentation, const DepthStageResult& depth,
                                const SceneConfig& config = {});

/// Ground-truth regions: every non-zero label of `labels` (e.g. Frame::labels() of a synthetic
/// frame) is a region; `specs` gives kinds and structure classes for the labels it lists (others
/// are kObject / kUnknown). Synthetic scenes: support/synth_scene.hpp does this with the classes
/// from the scene model.
[[nodiscard]] Scene build_scene_from_labels(const LabelImage& labels, const DepthStageResult& depth,
                                            std::span<const RegionSpec> specs = {},
                                            const SceneConfig& config = {});

/// Several scenes side by side, as one (for scaling studies and benchmarks): scene k shifted by
/// k * spacing along G's x (regions, points, polygons, DOP extents), labels k * 100 + label, the
/// pair tables block-diagonal (no image contact across scenes). The first scene's frame, ground and
/// size are kept; region boundaries are dropped. Scenes of at most 100 labels each.
[[nodiscard]] Scene compose_side_by_side(std::span<const Scene* const> parts, double spacing);

/// The regions `keep` (indices, increasing) of `scene` with their pair tables.
[[nodiscard]] Scene subset(const Scene& scene, std::span<const RegionId> keep);

/// Convex-polygon helpers in G's horizontal plane, used by the scene builder and the features.
namespace poly {
/// Convex hull (Andrew's monotone chain), counter-clockwise; collinear points dropped.
[[nodiscard]] Polygon2 convex_hull(std::vector<Eigen::Vector2d> points);
/// Area of a convex polygon (0 for fewer than 3 vertices), m^2.
[[nodiscard]] double area(const Polygon2& polygon) noexcept;
/// Intersection of two convex polygons (Sutherland-Hodgman); empty when disjoint or degenerate.
[[nodiscard]] Polygon2 intersect(const Polygon2& a, const Polygon2& b);
/// Signed distance from p to the boundary of a convex polygon: > 0 inside, < 0 outside (metres).
/// For a degenerate polygon, minus the distance to it; for an empty one, -infinity.
[[nodiscard]] double signed_distance(const Polygon2& polygon, const Eigen::Vector2d& p) noexcept;
/// Distance between two convex polygons (0 when they overlap); infinity if one is empty.
[[nodiscard]] double distance(const Polygon2& a, const Polygon2& b) noexcept;
}  // namespace poly

}  // namespace unstack::support
