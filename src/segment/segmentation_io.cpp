// Writing a segmentation as files: the format `unstack segment` produces and other tools read
// (docs/SEGMENTATION.md).
#include "unstack/segment/segmentation_io.hpp"

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "unstack/core/error.hpp"

namespace unstack {

namespace {

cv::Vec3b colour_of(std::uint16_t id) {
  // A fixed hash: the same id has the same colour in every frame.
  const std::uint32_t h = id * 2654435761u;
  return {static_cast<std::uint8_t>(64 + (h & 0xbf)),
          static_cast<std::uint8_t>(64 + ((h >> 8) & 0xbf)),
          static_cast<std::uint8_t>(64 + ((h >> 16) & 0xbf))};
}

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

void write_segmentation(const std::filesystem::path& dir, std::size_t n, const Frame& frame,
                        const Segmentation& s, std::span<const RegionStructure> structure) {
  char stem[32];
  std::snprintf(stem, sizeof stem, "%06zu", n);
  const int w = s.labels.width(), h = s.labels.height();
  const cv::Mat labels(h, w, CV_16UC1, const_cast<std::uint16_t*>(s.labels.data()));
  const std::string labels_path = (dir / (std::string(stem) + ".labels.png")).string();
  if (!cv::imwrite(labels_path, labels)) throw InputError(labels_path, "cannot write");

  cv::Mat overlay(h, w, CV_8UC3, cv::Scalar(0, 0, 0));
  if (frame.rgb() && frame.rgb()->width() == w && frame.rgb()->height() == h) {
    const cv::Mat rgb(h, w, CV_8UC3, const_cast<Rgb8*>(frame.rgb()->data()));
    cv::cvtColor(rgb, overlay, cv::COLOR_RGB2BGR);
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::uint16_t l = s.labels.at(x, y);
      if (l == 0) continue;
      auto& px = overlay.at<cv::Vec3b>(y, x);
      const bool edge =
          (x + 1 < w && s.labels.at(x + 1, y) != l) || (y + 1 < h && s.labels.at(x, y + 1) != l);
      if (edge) {
        px = {255, 255, 255};
        continue;
      }
      const cv::Vec3b c = colour_of(l);
      for (int k = 0; k < 3; ++k) px[k] = static_cast<std::uint8_t>((px[k] + c[k]) / 2);
    }
  }
  const std::string overlay_path = (dir / (std::string(stem) + ".overlay.png")).string();
  if (!cv::imwrite(overlay_path, overlay)) throw InputError(overlay_path, "cannot write");

  nlohmann::json j;
  j["frame"] = n;
  j["sequence"] = frame.sequence();
  j["source_file"] = frame.origin().file;
  j["width"] = w;
  j["height"] = h;
  if (s.gravity) {
    j["gravity"] = vec(*s.gravity);
    j["gravity_source"] = s.gravity_source;
  }
  j["regions"] = nlohmann::json::array();
  for (const Region& r : s.regions) {
    nlohmann::json jr;
    jr["id"] = r.id;
    jr["kind"] = r.kind == RegionKind::kPlane ? "plane" : "object";
    jr["pixels"] = r.pixels;
    jr["centroid"] = vec(r.centroid);
    jr["box_min"] = vec(r.box_min);
    jr["box_max"] = vec(r.box_max);
    jr["bbox_2d"] = {r.x0, r.y0, r.x1, r.y1};
    if (r.kind == RegionKind::kPlane) jr["normal"] = vec(r.normal);
    for (const RegionStructure& c : structure) {
      if (c.id != r.id) continue;
      jr["structure_class"] = std::string(structure_class_name(c.cls));
      jr["structure_probability"] = c.probability;
      break;
    }
    j["regions"].push_back(jr);
  }
  const std::filesystem::path json_path = dir / (std::string(stem) + ".json");
  std::ofstream out(json_path);
  out << j.dump(2) << "\n";
  if (!out) throw InputError(json_path.string(), "cannot write");
}

}  // namespace unstack
