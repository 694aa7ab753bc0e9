// osd_support_candidates OSD_DIR OUT_DIR [PNG_DIR]: candidate support ground truth for the OSD
// learn scenes, derived from the instance labels and the geometry (docs/EVAL.md, "How the OSD
// support ground truth was made"). Writes OUT_DIR/learnN.candidates.json per scene and, when
// PNG_DIR is given, PNG_DIR/learnN.png: the RGB image with every object outlined and named, and
// the candidate relations listed, for checking by eye. The checked files in tests/data/osd-support
// start from these candidates and record every hand correction.
//
// Geometry: the table plane is fitted (least squares) to the table pixels (labels 1-9); heights
// are along its normal, oriented towards the camera. An object A rests on the table when its lowest
// points (5th percentile of height) are within 1.5 cm of it; on object B when A's low points
// (within 1 cm of A's bottom) lie within 2 cm (3D) of B's points and B's top is within 3 cm of A's
// bottom. Occluded bottoms fool this; the hand check fixes those.
#include <Eigen/Dense>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "unstack/io/source.hpp"
#include "unstack/segment/evaluation.hpp"

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

struct Obj {
  int id = 0;
  std::set<int> labels;
  std::vector<Eigen::Vector3d> pts;
  std::vector<double> h;
  double bottom = 0, top = 0;
  double u = 0, v = 0;
  std::size_t pixels = 0;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

int scene_number(const std::string& file) {
  const std::string stem = fs::path(file).stem().string();
  std::size_t i = stem.size();
  while (i > 0 && std::isdigit(static_cast<unsigned char>(stem[i - 1]))) --i;
  return std::stoi(stem.substr(i));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: osd_support_candidates OSD_DIR OUT_DIR [PNG_DIR]\n");
    return 2;
  }
  const std::string out_dir = argv[2];
  const std::string png_dir = argc > 3 ? argv[3] : "";
  fs::create_directories(out_dir);
  if (!png_dir.empty()) fs::create_directories(png_dir);
  auto rec = unstack::open_recording(argv[1]);
  const auto& K = rec->info().calibration.rgb;
  for (std::size_t fi = 0; fi < rec->size(); ++fi) {
    rec->seek(fi);
    auto f = rec->next();
    if (!f || !f->labels() || !f->metric_depth()) continue;
    const int scene = scene_number(f->origin().file);
    const auto& L = *f->labels();
    const auto& Z = *f->metric_depth();
    const int w = L.width(), hgt = L.height();
    std::vector<Eigen::Vector3d> table;
    std::map<int, Obj> objs;
    for (int y = 0; y < hgt; ++y) {
      for (int x = 0; x < w; ++x) {
        const int l = L.at(x, y);
        const double z = Z.at(x, y);
        if (l == 0 || z <= 0) continue;
        const Eigen::Vector3d p((x - K.cx) * z / K.fx, (y - K.cy) * z / K.fy, z);
        if (l < 10) {
          table.push_back(p);
          continue;
        }
        Obj& o = objs[l / 10];
        o.id = l / 10;
        o.labels.insert(l);
        o.pts.push_back(p);
        o.u += x;
        o.v += y;
        ++o.pixels;
      }
    }
    // Table plane.
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : table) c += p;
    c /= static_cast<double>(std::max<std::size_t>(1, table.size()));
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : table) cov += (p - c) * (p - c).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    Eigen::Vector3d n = es.eigenvectors().col(0);
    if (n.dot(-c) < 0) n = -n;  // towards the camera
    for (auto& [id, o] : objs) {
      for (const auto& p : o.pts) o.h.push_back(n.dot(p - c));
      o.bottom = percentile(o.h, 0.05);
      o.top = percentile(o.h, 0.97);
      o.u /= static_cast<double>(o.pixels);
      o.v /= static_cast<double>(o.pixels);
    }
    ordered_json j;
    j["format"] = "unstack-osd-support/1";
    j["scene"] = "learn" + std::to_string(scene);
    j["category"] = unstack::osd_learn_category(scene);
    ordered_json objects = ordered_json::array();
    objects.push_back({{"id", 1}, {"labels", "1-9"}, {"structure", "furniture"}, {"name", "table"}});
    ordered_json rel = ordered_json::array();
    std::vector<std::string> lines;
    for (auto& [id, o] : objs) {
      objects.push_back({{"id", id},
                         {"labels", std::vector<int>(o.labels.begin(), o.labels.end())},
                         {"structure", "graspable"},
                         {"pixels", o.pixels},
                         {"bottom_m", std::round(o.bottom * 1000) / 1000},
                         {"top_m", std::round(o.top * 1000) / 1000}});
      std::vector<int> sup;
      if (o.bottom < 0.015) sup.push_back(1);
      // Low points of o near some other object's points.
      std::vector<Eigen::Vector3d> low;
      for (std::size_t i = 0; i < o.pts.size(); ++i) {
        if (o.h[i] < o.bottom + 0.01) low.push_back(o.pts[i]);
      }
      for (auto& [bid, b] : objs) {
        if (bid == id || b.top > o.bottom + 0.03 || b.top < o.bottom - 0.03) continue;
        if (b.bottom >= o.bottom) continue;
        std::size_t near = 0;
        for (std::size_t i = 0; i < low.size(); i += 3) {
          for (std::size_t k = 0; k < b.pts.size(); k += 2) {
            if ((low[i] - b.pts[k]).squaredNorm() < 0.02 * 0.02) {
              ++near;
              break;
            }
          }
        }
        if (near * 3 >= 5 && o.bottom > 0.01) sup.push_back(bid);
      }
      for (const int s : sup) {
        rel.push_back({{"supporter", s}, {"supported", id}, {"type", "below"},
                       {"source", "geometry"}});
      }
      char buf[160];
      std::snprintf(buf, sizeof buf, "%d: b %.3f t %.3f on:", id, o.bottom, o.top);
      std::string line = buf;
      for (const int s : sup) {
        line += ' ';
        line += std::to_string(s);
      }
      if (sup.empty()) line += " ???";
      lines.push_back(line);
    }
    j["objects"] = objects;
    j["relations"] = rel;
    std::ofstream(out_dir + "/learn" + std::to_string(scene) + ".candidates.json") << j.dump(2)
                                                                                   << "\n";
    std::printf("learn%d (%s)\n", scene, unstack::osd_learn_category(scene).c_str());
    for (const auto& l : lines) std::printf("  %s\n", l.c_str());
    if (!png_dir.empty() && f->rgb()) {
      const auto& rgb = *f->rgb();
      cv::Mat img(hgt, w + 300, CV_8UC3, cv::Scalar(255, 255, 255));
      for (int y = 0; y < hgt; ++y) {
        for (int x = 0; x < w; ++x) {
          const auto px = rgb.at(x, y);
          img.at<cv::Vec3b>(y, x) = cv::Vec3b(px.b, px.g, px.r);
        }
      }
      for (auto& [id, o] : objs) {
        cv::Mat mask(hgt, w, CV_8U, cv::Scalar(0));
        for (int y = 0; y < hgt; ++y) {
          for (int x = 0; x < w; ++x) {
            if (L.at(x, y) / 10 == id && L.at(x, y) >= 10) mask.at<std::uint8_t>(y, x) = 255;
          }
        }
        std::vector<std::vector<cv::Point>> contours;
        cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
        const cv::Scalar col((id * 70) % 255, (id * 130 + 80) % 255, (id * 200 + 40) % 255);
        cv::drawContours(img, contours, -1, col, 2);
        const cv::Point at(static_cast<int>(o.u) - 10, static_cast<int>(o.v) + 10);
        cv::putText(img, std::to_string(id), at, cv::FONT_HERSHEY_SIMPLEX, 1.0,
                    cv::Scalar(0, 0, 0), 5);
        cv::putText(img, std::to_string(id), at, cv::FONT_HERSHEY_SIMPLEX, 1.0,
                    cv::Scalar(255, 255, 255), 2);
      }
      int yy = 25;
      cv::putText(img, "learn" + std::to_string(scene), cv::Point(w + 10, yy),
                  cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 0, 0), 2);
      for (const auto& l : lines) {
        yy += 22;
        cv::putText(img, l,
                    cv::Point(w + 10, yy), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1);
      }
      cv::imwrite(png_dir + "/learn" + std::to_string(scene) + ".png", img);
    }
  }
  return 0;
}
