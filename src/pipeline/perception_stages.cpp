#include "unstack/pipeline/perception_stages.hpp"

#include <utility>
#include <vector>

#include "unstack/pipeline/depth_stage.hpp"

namespace unstack::pipeline {

namespace {

nlohmann::json blobs_json(const change::ChangeMap& m) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& b : m.blobs) {
    a.push_back({{"x0", b.x0},
                 {"y0", b.y0},
                 {"x1", b.x1},
                 {"y1", b.y1},
                 {"pixels", b.pixels},
                 {"nearer", b.nearer_share}});
  }
  return a;
}

}  // namespace

ChangeStage::ChangeStage(change::ChangeConfig config) : monitor_(config) {}

void ChangeStage::process(FrameContext& ctx) {
  const auto& depth = ctx.at<RegisteredDepth>().depth;
  SceneChange out{monitor_.update(depth), reference_};
  if (out.verdict.replan) reference_ = ctx.admitted();
  ctx.event()["scene"] = std::string(change::to_string(out.verdict.state));
  if (out.verdict.vs_reference.any()) ctx.event()["changed"] = blobs_json(out.verdict.vs_reference);
  if (out.verdict.state == change::SceneState::kStatic) ctx.count("static_frames");
  if (out.verdict.state == change::SceneState::kChanging) ctx.count("changing_frames");
  ctx.put(std::move(out));
}

SmoothStage::SmoothStage(const Calibration& calibration, DepthStageConfig config)
    : stage_(calibration, config) {}

void SmoothStage::process(FrameContext& ctx) const {
  if (!ctx.at<SceneChange>().verdict.replan) return;
  const auto& depth = ctx.at<RegisteredDepth>().depth;
  if (depth.empty()) return;
  const Frame& f = ctx.frame();
  // Frames without colour (a depth-only recording) are guided by a flat grey image.
  const RgbImage rgb = f.rgb() ? *f.rgb() : RgbImage::filled(depth.width(), depth.height(), {128, 128, 128});
  ctx.put(SmoothedDepth{std::make_shared<const DepthStageResult>(stage_.process(depth, rgb, f.accel()))});
}

SegmentStage::SegmentStage(const Calibration& calibration, SegmenterConfig config)
    : segmenter_(calibration, std::move(config)) {}

void SegmentStage::process(FrameContext& ctx) {
  const SceneChange& change = ctx.at<SceneChange>();
  const SmoothedDepth* smoothed = ctx.get<SmoothedDepth>();
  SceneSegmentation out = current_;
  out.fresh = false;
  out.incremental = false;
  out.resegmented = 0;
  if (change.verdict.replan && smoothed != nullptr) {
    const Frame& f = ctx.frame();
    const DepthStageResult& d = *smoothed->result;
    const RgbImage rgb =
        f.rgb() ? *f.rgb() : RgbImage::filled(d.depth.width(), d.depth.height(), {128, 128, 128});
    const bool incremental = current_.segmentation != nullptr &&
                             change.verdict.state == change::SceneState::kSettled &&
                             !change.verdict.vs_reference.mask.empty() &&
                             change.reference == segmented_from_;
    auto seg = std::make_shared<const Segmentation>(
        incremental ? segmenter_.segment_incremental(f, *current_.segmentation,
                                                     change.verdict.vs_reference.mask)
                    : segmenter_.segment(d, rgb));
    // Versions: a region keeps its version only when its id survived, the change did not touch it
    // in the previous segmentation, and it has exactly the pixels it had.
    std::vector<std::uint8_t> touched(65536, incremental ? 0 : 1);
    if (incremental) {
      const std::uint16_t* prev = current_.segmentation->labels.data();
      const std::uint16_t* now = seg->labels.data();
      const std::uint8_t* mask = change.verdict.vs_reference.mask.data();
      const std::size_t n = current_.segmentation->labels.size();
      for (std::size_t i = 0; i < n; ++i) {
        if (mask[i] && prev[i]) touched[prev[i]] = 1;
        if (prev[i] != now[i]) touched[prev[i]] = touched[now[i]] = 1;
      }
    }
    auto versions = std::make_shared<std::map<std::uint16_t, std::uint64_t>>();
    for (const Region& r : seg->regions) {
      const auto old = current_.versions ? current_.versions->find(r.id)
                                         : std::map<std::uint16_t, std::uint64_t>::const_iterator{};
      if (current_.versions && old != current_.versions->end() && !touched[r.id]) {
        (*versions)[r.id] = old->second;
      } else {
        (*versions)[r.id] = next_version_++;
        ++out.resegmented;
      }
    }
    out.segmentation = std::move(seg);
    out.depth = smoothed->result;
    out.versions = std::move(versions);
    out.fresh = true;
    out.incremental = incremental;
    segmented_from_ = ctx.admitted();
    current_ = out;
    current_.fresh = false;
  }
  ctx.event()["segmented"] = out.fresh ? (out.incremental ? "incremental" : "full") : "reused";
  if (out.segmentation) ctx.event()["regions"] = out.segmentation->regions.size();
  if (out.fresh) ctx.event()["resegmented"] = out.resegmented;
  ctx.put(std::move(out));
}

}  // namespace unstack::pipeline
