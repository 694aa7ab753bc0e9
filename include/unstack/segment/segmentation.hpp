// Segmentation of one RGB-D frame into large planes (table, floor, wall) and object regions.
//
// Labels are on the RGB grid, 0 = no region. Region ids are >= 1 and unique within a
// segmentation; the incremental call keeps the ids of unchanged regions from the previous one.
// 3D quantities are metres in the RGB camera frame C (x right, y down, z forward).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "unstack/core/calibration.hpp"
#include "unstack/core/frame.hpp"
#include "unstack/core/image.hpp"
#include "unstack/depth/depth_stage.hpp"
#include "unstack/segment/edge_model.hpp"
#include "unstack/segment/region_model.hpp"

namespace unstack {

enum class RegionKind : std::uint8_t {
  kPlane,   ///< a large plane: table top, floor, wall
  kObject,  ///< anything else
};

struct Region {
  std::uint16_t id = 0;
  RegionKind kind = RegionKind::kObject;
  std::size_t pixels = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< metres, camera frame
  Eigen::Vector3d box_min = Eigen::Vector3d::Zero();   ///< axis-aligned box in the camera frame
  Eigen::Vector3d box_max = Eigen::Vector3d::Zero();
  /// Unit normal facing the camera for planes (least squares); zero for objects.
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  ///< 2D bounding box, inclusive, pixels
};

struct Segmentation {
  LabelImage labels;                       ///< RGB grid, 0 = none
  std::vector<Region> regions;             ///< sorted by id
  std::optional<Eigen::Vector3d> gravity;  ///< unit, camera frame, from the depth stage
  std::string gravity_source;
  /// The dominant plane the labels were computed against (camera frame; none when the frame had
  /// none). The incremental call segments its window against this plane, as the whole frame was.
  std::optional<PlaneFit> plane;
  /// The filled depth the labels were computed on (metres, RGB grid; empty when unknown). The
  /// incremental call reuses it outside the changed area.
  DepthImage depth;
  /// The region with this id, or nullptr.
  [[nodiscard]] const Region* find(std::uint16_t id) const;
};

struct SegmenterConfig {
  DepthStageConfig depth;
  /// Neighbouring pixels join one surface patch when their depths differ by less than
  /// depth_abs + depth_rel * z^2 metres and their normals by less than smooth_angle_deg.
  /// (6 mm + 0.4 % z^2: 10 mm at 1 m, 15 mm at 1.5 m; docs/SEGMENTATION.md "Depth continuity and
  /// partial contact".)
  double depth_abs = 0.006;
  double depth_rel = 0.004;
  double smooth_angle_deg = 12.0;
  /// ... and when the normals crease_baseline pixels further out on either side differ by less
  /// than crease_angle_deg (a fold seen on a wider baseline).
  double crease_angle_deg = 25.0;
  int crease_baseline = 3;
  /// Patches merge into one object when the boundary between them is convex (LCCP criterion on
  /// the patches' mean normals against their centroids and against the mean offset between the
  /// pixels on either side of the boundary; concave by either is concave), or nearly flat (angle
  /// below this) and not a step (step_height).
  double flat_angle_deg = 10.0;
  /// Tolerance of the convexity test: concavities shallower than this count as convex, degrees.
  double concave_tolerance_deg = 8.0;
  /// Two planar patches within flat_angle_deg of each other whose boundary steps along their
  /// normal by more than step_height + sigma_z (metres, mean over the boundary's pixel pairs)
  /// are parallel surfaces at different heights: separated like a concave fold.
  double step_height = 0.006;
  /// A patch is planar when its plane-fit RMS is below planar_rms + 1.5 sigma_z (metres). Only
  /// a concave boundary with a planar side separates two objects.
  double planar_rms = 0.003;
  /// ... and, for the concave-fold test, at least this wide in pixels (its in-plane width
  /// estimated as sqrt(pixels x sqrt(lambda_mid / lambda_max)) of its 3D scatter): the one-pixel
  /// strips a fold breaks into (each row of the fold its own patch) are collinear, so fit any
  /// plane, and their mean normals turn either way; 0 disables.
  double planar_min_width = 3.0;
  /// ... and two planar patches that both fit the plane of their union (the larger of their
  /// RMS distances to it below fold_fit x (planar_rms + 1.5 sigma_z)) are pieces of one face,
  /// not the sides of a fold: a face cut by noise patches reads as slightly concave there
  /// (docs/SEGMENTATION.md, "Noise patches and false folds", session 13). 0 disables.
  double fold_fit = 0.3;
  /// ... and two parallel faces (within flat_angle_deg, both planar_min_width wide and at least
  /// parallel_face_pixels pixels) that do not fit one plane by that test are two surfaces,
  /// separated like a step also where the step is below step_height (flush stacked fronts a
  /// few millimetres apart or turned by a few degrees; session 15). 0 disables.
  std::size_t parallel_face_pixels = 100;
  /// Faces in pieces (step 4c, session 15): two adjacent groups, as wholes or as their patches
  /// along the shared boundary planar, parallel and fitting one plane at group_fold_fit instead
  /// of fold_fit, depth-continuous along coplanar_contact of the boundary, are joined: one face
  /// that false folds between its noise patches cut apart. 0 disables.
  double group_fold_fit = 0.9;
  /// A group of strips only (no patch planar_min_width wide) that borders, depth-continuously,
  /// the dominant plane and exactly one object group (one with a patch that wide) joins it: the
  /// band along an object's foot, cut off from the object by a concave strip, is not an object
  /// of its own.
  bool join_strip_groups = true;
  /// Minimum share of a patch boundary that must be depth-continuous for a merge.
  double min_contact = 0.5;
  /// ... and at least occlusion_contact of it unless the boundary is clearly convex (the LCCP
  /// convexity by the centroids and along the boundary both above convex_clear): a boundary
  /// that jumps in depth for part of its length, without a convex fold, is where one object is
  /// seen beside or in front of another (docs/SEGMENTATION.md, same section).
  double occlusion_contact = 0.95;
  double convex_clear = 0.16;  ///< 0.2 until session 12 (docs/SEGMENTATION.md, "Speckle holes")
  /// On a boundary depth-continuous along at least continuous_fold_contact of it (and below
  /// occlusion_contact), the convexity along the boundary of the rule above is measured over
  /// the depth-continuous pairs only: across the others the offset is the depth jump of an
  /// occlusion, not the fold (part of a fold in speckle holes or behind an occluder). Less
  /// continuous boundaries keep the measure over all pairs: two boxes side by side touching
  /// along 64 % of their boundary (synth:90) meet at what looks like a fold where they touch.
  /// 0 disables (session 16; docs/SEGMENTATION.md, "Folds seen in part and tray floors").
  double continuous_fold_contact = 0.7;
  /// Two parallel planar patches that fit one plane (fold_fit), and in step 4c two coplanar
  /// groups, are pieces of one face also where their boundary is depth-continuous along only
  /// coplanar_contact of it (instead of occlusion_contact; synth:53's and synth:45's box fronts:
  /// 94 % and 92 %). An object seen in front of another is not in the other's plane. 0:
  /// occlusion_contact (session 17; docs/SEGMENTATION.md, "Noise pixels by colour first,
  /// coplanar pieces").
  double coplanar_contact = 0.9;
  /// A colour edge (two objects, like a concave fold) is not looked for across a clear convex
  /// fold that is depth-continuous along at least occlusion_contact of it (both convexity
  /// measures above convex_clear): that is an edge of one object whose faces differ in colour.
  bool colour_spares_convex_folds = true;
  /// ... nor between two parallel planar patches that fit one plane (fold_fit) and are
  /// depth-continuous along occlusion_contact of the boundary: one printed face (session 15).
  bool colour_spares_one_plane = true;
  /// A patch is a large plane when it is planar (RMS < plane_rms + 2 sigma_z) and its extent
  /// exceeds plane_extent metres or it holds plane_share of the valid pixels.
  double plane_rms = 0.006;
  double plane_extent = 0.45;
  double plane_share = 0.12;
  /// Pixels within this distance (metres, + 2 sigma_z) of the dominant plane and with a normal
  /// within plane_angle_deg of it belong to it before any patch is grown.
  double plane_distance = 0.008;
  double plane_angle_deg = 20.0;
  /// Pixels of the dominant plane higher above it than raised_height + sigma_z (metres) form
  /// candidate pieces; a piece whose border steps up from the plane pixels next to it by more
  /// than step_height + sigma_z is an object lying flat on the plane (a plate, a book), not
  /// plane. 0 disables the test.
  double raised_height = 0.004;
  /// An object region whose boundary touches one larger object region for at least this share
  /// (depth jumps and holes included), and lies behind it along at least half of that shared
  /// boundary, is merged into it (the inside of a bowl seen over its near rim).
  double enclosed_share = 0.45;
  /// The inside of an open container: an object region behind another along at least half of a
  /// shared boundary that is at least interior_share of its own boundary, concave as seen from
  /// the camera (mean of (p - centroid) . n / |p - centroid| below -interior_concavity), whose
  /// 90th-percentile height above the dominant plane is below the other's rim (99th percentile)
  /// + interior_margin and with at least interior_inside of its points within the other's
  /// footprint (lateral extent, and along the view over at least its width; margin
  /// interior_margin metres) is merged into it, whatever their sizes. interior_share 0.15 until
  /// session 21: the floor of a bowl or tray cut in two by an object standing in it shares a
  /// few per cent of its boundary with the wall it is seen over.
  double interior_share = 0.05;
  double interior_concavity = 0.1;
  double interior_margin = 0.01;
  double interior_inside = 0.8;
  /// The footprint's near end is this quantile of the other's distances along the view (a handle
  /// or spout standing out in front holds the nearest few per cent; 0.01 until session 14).
  double interior_near_quantile = 0.05;
  /// The footprint extends along the view over at least the larger of the other's width and the
  /// inside's own width capped at interior_width_slack x the other's (a wall whose side pieces,
  /// handles or rim, are regions of their own is narrower than the container). 1 = the other's
  /// width alone (until session 14).
  double interior_width_slack = 1.25;
  /// An interior in pieces (session 14): a region that fails the test alone, is not convex
  /// (concavity at most interior_concavity) and is behind the other as above, is tested again
  /// together with the non-convex object regions it touches (depth-continuous pairs at least
  /// interior_piece_touch of the smaller one's boundary, transitively), then with each alone;
  /// the first union that passes is merged (the floor of a pot with its curved wall, the floor
  /// and walls of a tray: the floor alone is flat, a wall alone is not behind the rim).
  bool interior_pieces = true;
  /// ... where a piece touches the region or another piece along at least interior_piece_touch
  /// of the smaller one's boundary (interior_share, 0.15, until session 16: a tray's flat floor
  /// meets its inner walls at a corner where few pixel pairs have depth and normals).
  double interior_piece_touch = 0.05;
  /// A footprint that fails in the camera's frame (u along the view on the plane, v across) is
  /// tried in the other region's own: its principal axis on the plane across, the perpendicular
  /// away from the camera (a tray turned to the view; session 14); only within 45 degrees of u,
  /// or beyond for a wall (larger variance on the plane >= 10 x the smaller).
  bool interior_oriented_footprint = true;
  /// Noise pixels (in patches below min_patch_pixels) are given to a neighbouring patch by
  /// growth over depth-continuous pixels that do not cross a colour edge: chromaticity
  /// (r, g over r + g + b) differing by more than growth_chroma (L1), between pixels whose mean
  /// level is at least growth_chroma_min_level (darker ones have no stable colour). 0 disables.
  double growth_chroma = 0.3;
  int growth_chroma_min_level = 40;
  /// The growth runs twice: first it claims only pixels whose chromaticity is within
  /// growth_chroma_first of the claiming pixel's, both with a colour (dark pixels wait), then
  /// it goes on from every claimed pixel as above. Where two patches compete for noise pixels
  /// (the thin side band of a plate lying on a box, between the plate's top and the box's),
  /// the one of the same colour takes them, not the nearer. 0: one pass (session 17).
  double growth_chroma_first = 0.1;
  /// Step 12 (docs/SEGMENTATION.md "A level split of stacked objects", session 24; before step 11
  /// in the order the steps run): an object region whose vertical faces change colour at one
  /// height (Bhattacharyya distance of the 64-bin RGB histograms of its vertical-face pixels
  /// below and above, at least level_split_colour; 0 = off) where its outline also changes its
  /// horizontal extent (by more than level_split_extent metres along its main horizontal axis,
  /// 5th or 95th percentile, between the 1.5 cm bands below and above) is two objects, one
  /// standing on the other with flush fronts: its pixels above that height become a new region.
  /// Not when more than level_split_occluded of its boundary pixels border an object region
  /// nearer by 2 cm (an occluder changes the visible outline too).
  double level_split_colour = 0.3;
  double level_split_extent = 0.015;
  double level_split_occluded = 0.05;
  /// Step 11 (docs/SEGMENTATION.md "Surfaces without depth by colour", session 23; on by
  /// default since session 24, colour_fill_distance 10, 0 = off): pixels without depth and
  /// without a label are grown into from every region's border at once, up to
  /// colour_fill_distance pixels (geodesic); a pixel is claimed when its chromaticity is within
  /// colour_fill_chroma (L1) and its level within colour_fill_level (|s_a - s_b| / (s_a + s_b),
  /// s = r + g + b) of the region's pixel two steps inside from where the growth started (below
  /// growth_chroma_min_level: within 20 levels). A region keeps its claims only when they are at
  /// least colour_fill_share of its own pixels (a surface that returned depth on part of it,
  /// not the holes along an outline). A region then holds pixels without a point: its pixel
  /// count and 2D box include them, its 3D centroid and box do not. The structure model
  /// (config/models/structure.yml) is trained on regions segmented with the fill on.
  int colour_fill_distance = 10;
  double colour_fill_chroma = 0.08;
  double colour_fill_level = 0.2;
  double colour_fill_share = 0.2;
  /// One object seen on both sides of an occluder (an object standing in front of it): two
  /// object regions joined by at least occluded_min_lines rows or columns on which a gap of
  /// pixels in front of both (the occluder, its shadow) separates them, the surface of each
  /// (its plane at the gap, normals within occluded_angle_deg) continued across the gap meets
  /// the other, the gap is at most occluded_max_gap metres and occluded_max_pixels pixels wide,
  /// and they share no boundary of their own. occluded_max_gap 0 disables.
  double occluded_max_gap = 0.25;
  int occluded_max_pixels = 200;
  int occluded_min_lines = 10;
  double occluded_angle_deg = 20.0;
  /// A row or column across the occluder also counts when the two faces are not one plane but
  /// meet at a convex corner the occluder hides (the two sides of a box behind a can): their
  /// normals at least occluded_corner_deg apart (and as far from opposite), each face's plane
  /// continued across the gap in front of the other's end. 0 disables (session 22).
  double occluded_corner_deg = 60.0;
  /// ... and the two regions' tops (99th percentile of their heights against gravity) within
  /// occluded_corner_top metres: the sides of one box end at one top.
  double occluded_corner_top = 0.01;
  std::size_t min_region_pixels = 200;  ///< smaller regions are merged into a neighbour or dropped
  /// Valid pixels that neither a patch nor the noise-pixel growth took and that form a
  /// depth-continuous piece of at least orphan_patch_pixels are a patch of their own (session
  /// 20; 0 = never: the former rule, such pixels wait for step 6's fill), when the piece's
  /// centroid stands at least orphan_patch_height metres above the dominant plane (the band
  /// along an object's foot is no patch).
  std::size_t orphan_patch_pixels = 60;
  double orphan_patch_height = 0.01;
  /// A group below min_region_pixels as labelled but with at least region_fill_floor pixels is
  /// a region when step 6's fill completes it to min_region_pixels (session 20;
  /// region_fill_floor >= min_region_pixels: the former rule, size before the fill).
  std::size_t region_fill_floor = 100;
  /// Step 6: passes of growth that give valid unlabelled pixels a depth-continuous neighbour's
  /// label (each pass reaches one pixel further).
  int fill_passes = 6;
  /// Smaller patches are attached to a neighbour patch (30 until session 13; 20 chosen with
  /// fold_fit: docs/SEGMENTATION.md, "Noise patches and false folds").
  std::size_t min_patch_pixels = 20;
  /// Incremental segmentation: the re-segmented window is the change's bounding box, grown to
  /// the box of every previous object region with at least incremental_region_share of its
  /// pixels changed (re-segmented whole, not cut by the window), then by incremental_margin
  /// pixels (pasted) plus incremental_context pixels (seen, not pasted); beyond
  /// incremental_max_share of the frame the whole frame is segmented again.
  int incremental_margin = 8;
  int incremental_context = 16;
  double incremental_region_share = 0.1;
  double incremental_max_share = 0.5;
  /// The learned veto on step 4's edge rules (session 18; docs/SEGMENTATION.md, "A learned veto
  /// on the edge rules"): for every edge between two patches of min_patch_pixels or more the
  /// forest gives P(one object); above edge_same the edge is not concave whatever the rules
  /// said, below edge_different it is. Null: the rules alone (the library's default; the
  /// commands load config/models/edges.yml.gz, load_edge_model()).
  std::shared_ptr<const EdgeModel> edge_model;
  double edge_same = 0.95;
  double edge_different = 0.3;
  /// Step 10, the learned region merge (session 22; region_model.hpp): a random forest reads
  /// measures of every two adjacent object regions of the finished segmentation and gives
  /// P(one object); pairs above region_same are one region (the larger one's id). Null: no
  /// merge (the library's default; the commands load config/models/regions.yml.gz,
  /// load_region_model()).
  std::shared_ptr<const RegionModel> region_model;
  double region_same = 0.7;
};

/// The training samples of one of the segmenter's forests: the part (patch or region) of every
/// pixel (UINT32_MAX: none; RGB grid) and, for each pair the forest would judge, the two part
/// ids and the features.
template <class Features>
struct PairSamples {
  struct Edge {
    std::uint32_t a = 0, b = 0;
    Features features{};
  };
  int width = 0, height = 0;
  std::vector<std::uint32_t> patch;
  std::vector<Edge> edges;
};

/// Step 4's measures of the edges between patches, for training the edge model: the patch of
/// every pixel after the noise-pixel growth and, for each edge between two patches of
/// min_patch_pixels or more, the two patch ids and the features.
using EdgeSamples = PairSamples<EdgeFeatures>;

/// Step 10's measures, for training the region model: the region of every pixel after step 9
/// (before any learned merge) and each pair of adjacent object regions with its features.
using RegionSamples = PairSamples<RegionFeatures>;

/// The segmentation stage. segment() is const and keeps no state: share one instance freely.
class Segmenter {
 public:
  Segmenter(const Calibration& calibration, SegmenterConfig config = {});

  /// Segments a frame (its registered depth and RGB). Throws InputError when it has no depth.
  [[nodiscard]] Segmentation segment(const Frame& frame) const;
  /// Segments the output of the depth stage.
  [[nodiscard]] Segmentation segment(const DepthStageResult& depth, const RgbImage& rgb) const;
  /// The edge measures of segment(frame) (the edge model's training samples).
  [[nodiscard]] EdgeSamples edge_samples(const Frame& frame) const;
  /// The region-pair measures of segment(frame) before step 10 merges anything (the region
  /// model's training samples; the config's region model is not applied).
  [[nodiscard]] RegionSamples region_samples(const Frame& frame) const;

  /// Re-segments after a change. `changed` is nonzero where the scene changed (RGB grid). An
  /// empty mask returns `previous`. Otherwise only a window around the change's bounding box
  /// (SegmenterConfig::incremental_margin plus context) goes through the depth stage and the
  /// segmentation again; outside it `previous` is kept pixel for pixel. A new region in the
  /// window takes the id of the previous region that covers most of its unchanged pixels (an
  /// unchanged object, the table continuing past the window), else a fresh id above every id
  /// used so far. When the window exceeds incremental_max_share of the frame, the whole frame is
  /// segmented again and regions of `previous` that no changed pixel touches keep pixels and ids.
  [[nodiscard]] Segmentation segment_incremental(const Frame& frame, const Segmentation& previous,
                                                 const MaskImage& changed) const;

  [[nodiscard]] const DepthStage& depth_stage() const noexcept { return depth_; }
  [[nodiscard]] const SegmenterConfig& config() const noexcept { return config_; }

 private:
  Calibration calib_;
  SegmenterConfig config_;
  DepthStage depth_;
};

/// Region statistics (pixels, centroid, boxes) for a label image over an organised cloud; kinds
/// default to kObject. Ids are the label values.
[[nodiscard]] std::vector<Region> describe_regions(const LabelImage& labels, const Cloud& cloud);

}  // namespace unstack
