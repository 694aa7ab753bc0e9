#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "unstack/core/error.hpp"
#include "unstack/io/recordings.hpp"

namespace unstack {

namespace fs = std::filesystem;

Intrinsics tum_default_intrinsics() { return {525.0, 525.0, 319.5, 239.5, 640, 480}; }

namespace {

struct Listed {
  double time = 0;
  std::string file;
};

std::vector<Listed> read_list(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "missing or unreadable");
  std::vector<Listed> out;
  std::string line;
  std::size_t n = 0;
  double last = -1;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    Listed l;
    if (!(ss >> l.time >> l.file) || !std::isfinite(l.time)) {
      throw InputError(path.string(), "line " + std::to_string(n) + ": expected 'timestamp file'");
    }
    if (std::any_of(l.file.begin(), l.file.end(),
                    [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7f; })) {
      throw InputError(path.string(),
                       "line " + std::to_string(n) + ": the file name has a control character");
    }
    if (l.time < last) {
      throw InputError(path.string(), "line " + std::to_string(n) + ": timestamp goes backwards");
    }
    last = l.time;
    out.push_back(std::move(l));
  }
  return out;
}

DepthImage read_tum_depth(const std::string& path, const Intrinsics& k) {
  const cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty()) throw InputError(path, "missing or not an image");
  if (m.type() != CV_16UC1) throw InputError(path, "TUM depth must be a 16-bit single-channel PNG");
  if (m.cols != k.width || m.rows != k.height) {
    throw InputError(path, "depth is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                               ", expected " + std::to_string(k.width) + "x" +
                               std::to_string(k.height));
  }
  std::vector<float> px(m.total());
  const auto* src = m.ptr<std::uint16_t>();
  for (std::size_t i = 0; i < px.size(); ++i) px[i] = static_cast<float>(src[i]) / 5000.0f;
  return {m.cols, m.rows, std::move(px)};
}

RgbImage read_colour(const std::string& path, const Intrinsics& k) {
  const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  if (bgr.empty()) throw InputError(path, "missing or not an image");
  if (bgr.cols != k.width || bgr.rows != k.height) {
    throw InputError(path, "colour image is " + std::to_string(bgr.cols) + "x" +
                               std::to_string(bgr.rows) + ", expected " + std::to_string(k.width) +
                               "x" + std::to_string(k.height));
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  std::vector<Rgb8> px(rgb.total());
  std::memcpy(px.data(), rgb.data, px.size() * 3);
  return {rgb.cols, rgb.rows, std::move(px)};
}

class TumRecording final : public IndexedRecording {
 public:
  struct Pair {
    fs::path depth;
    std::optional<fs::path> color;
    std::optional<double> color_time;
  };
  TumRecording(std::string location, std::vector<Pair> pairs, std::vector<double> times,
               const std::optional<Calibration>& calibration)
      : pairs_(std::move(pairs)) {
    info_.kind = "tum";
    info_.location = std::move(location);
    info_.calibration = calibration.value_or(Calibration::registered(tum_default_intrinsics(), "tum-default"));
    times_ = std::move(times);
  }
  void add_problem(std::string problem) { info_.problems.push_back(std::move(problem)); }
  void set_untimed() { info_.has_timing = false; }
  [[nodiscard]] Frame read(std::size_t index) const override {
    const Pair& p = pairs_.at(index);
    const auto& k = info_.calibration.rgb;
    FrameData f;
    f.sequence = index;
    f.host_time = times_[index];
    f.origin = {"tum", p.depth.string(), p.color ? p.color->string() : "",
                static_cast<std::int64_t>(index)};
    try {
      f.metric_depth = read_tum_depth(p.depth.string(), k);
      f.metric_depth_grid = Grid::kRgbCamera;
      if (p.color) {
        f.rgb = read_colour(p.color->string(), k);
        f.rgb_host_time = p.color_time;
      }
    } catch (const InputError& e) {
      throw FrameError(e, static_cast<std::int64_t>(index));
    }
    return Frame(std::move(f));
  }

 private:
  std::vector<Pair> pairs_;
};

}  // namespace

std::unique_ptr<Recording> open_tum_sequence(const fs::path& dir,
                                             const std::optional<Calibration>& calibration,
                                             double max_difference) {
  const auto depth = read_list(dir / "depth.txt");
  const auto rgb = read_list(dir / "rgb.txt");
  if (depth.empty()) throw InputError((dir / "depth.txt").string(), "lists no depth image");
  std::vector<TumRecording::Pair> pairs;
  std::vector<double> times;
  std::size_t r = 0, unpaired = 0;
  for (const auto& d : depth) {
    while (r + 1 < rgb.size() && std::abs(rgb[r + 1].time - d.time) <= std::abs(rgb[r].time - d.time)) ++r;
    TumRecording::Pair p{dir / d.file, std::nullopt, std::nullopt};
    if (!rgb.empty() && std::abs(rgb[r].time - d.time) <= max_difference) {
      p.color = dir / rgb[r].file;
      p.color_time = rgb[r].time;
    } else {
      ++unpaired;
    }
    pairs.push_back(std::move(p));
    times.push_back(d.time);
  }
  auto rec = std::make_unique<TumRecording>(dir.string(), std::move(pairs), std::move(times), calibration);
  if (unpaired > 0) {
    rec->add_problem(std::to_string(unpaired) + " depth image(s) have no RGB image within " +
        std::to_string(max_difference) + " s");
  }
  return rec;
}

std::unique_ptr<Recording> open_tum_pair(const fs::path& depth_png, const fs::path& color_png,
                                         const std::optional<Calibration>& calibration) {
  for (const auto& p : {depth_png, color_png}) {
    if (!fs::is_regular_file(p)) throw InputError(p.string(), "missing");
  }
  auto rec = std::make_unique<TumRecording>(
      depth_png.string() + "," + color_png.string(),
      std::vector<TumRecording::Pair>{{depth_png, color_png, 0.0}}, std::vector<double>{0.0},
      calibration);
  rec->set_untimed();
  return rec;
}

}  // namespace unstack
