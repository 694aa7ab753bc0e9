#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "unstack/core/error.hpp"
#include "pcd_format.hpp"
#include "unstack/io/recordings.hpp"

namespace unstack {

namespace fs = std::filesystem;

namespace {

/// Natural order: "learn2" < "learn10".
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      const std::string na = a.substr(i, i2 - i), nb = b.substr(j, j2 - j);
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

struct Fit {
  double f = 0, c = 0;
  std::size_t n = 0;
  double rms = 0;
};

/// Least-squares fit of pixel = f * ratio + c over valid points (ratio = x/z or y/z).
Fit fit_axis(const std::vector<std::pair<double, double>>& samples) {
  Fit fit;
  fit.n = samples.size();
  if (fit.n < 100) return fit;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& [x, y] : samples) {
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double n = static_cast<double>(fit.n);
  const double den = n * sxx - sx * sx;
  if (std::abs(den) < 1e-12) return fit;
  fit.f = (n * sxy - sx * sy) / den;
  fit.c = (sy - fit.f * sx) / n;
  double e = 0;
  for (const auto& [x, y] : samples) e += std::pow(y - (fit.f * x + fit.c), 2);
  fit.rms = std::sqrt(e / n);
  return fit;
}

class PcdRecording final : public IndexedRecording {
 public:
  PcdRecording(const fs::path& path, const std::optional<Calibration>& calibration) {
    info_.kind = "pcd";
    info_.has_timing = false;
    info_.location = path.string();
    if (fs::is_directory(path)) {
      for (const auto& e : fs::directory_iterator(path)) {
        if (e.is_regular_file() && e.path().extension() == ".pcd") files_.push_back(e.path());
      }
      std::sort(files_.begin(), files_.end(), [](const fs::path& a, const fs::path& b) {
        return natural_less(a.filename().string(), b.filename().string());
      });
      if (files_.empty()) throw InputError(path.string(), "folder holds no *.pcd file");
    } else if (fs::is_regular_file(path)) {
      files_.push_back(path);
    } else {
      throw InputError(path.string(), "missing");
    }
    for (std::size_t i = 0; i < files_.size(); ++i) times_.push_back(static_cast<double>(i) / 30.0);

    // Read the first file's header for the fields; fit intrinsics on the first file's points.
    const pcd::Cloud header = checked_header(files_[0].string(), 0);
    info_.has_labels = header.field("label") != nullptr;
    if (calibration) {
      info_.calibration = *calibration;
    } else {
      info_.calibration = Calibration::registered(fit_intrinsics(files_[0]), "pcd-fitted");
    }
  }

  [[nodiscard]] Frame read(std::size_t index) const override {
    const std::string path = files_.at(index).string();
    const auto frame_no = static_cast<std::int64_t>(index);
    const pcd::Cloud c = load(path, frame_no);
    const int w = static_cast<int>(c.width), h = static_cast<int>(c.height);
    const auto& k = info_.calibration.rgb;
    if (w != k.width || h != k.height) {
      throw FrameError(path, "cloud is " + std::to_string(w) + "x" + std::to_string(h) +
                                 ", the calibration expects " + std::to_string(k.width) + "x" +
                                 std::to_string(k.height), frame_no);
    }
    const auto* fz = c.field("z");
    const auto* frgb = c.field("rgba") ? c.field("rgba") : c.field("rgb");
    // Packed colour is read as 4 bytes: a 1- or 2-byte `rgb` field would read past the point.
    if (frgb != nullptr && (frgb->size != 4 || frgb->offset + 4 > c.point_step)) {
      throw FrameError(path, "field '" + frgb->name + "' is not a packed 4-byte colour", frame_no);
    }
    const auto* flabel = c.field("label");
    const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    std::vector<float> depth(n, 0.0f);
    std::vector<Rgb8> rgb(frgb ? n : 0);
    std::vector<std::uint16_t> labels(flabel ? n : 0);
    std::size_t bad_labels = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t* p = c.data.data() + i * c.point_step;
      float z;
      std::memcpy(&z, p + fz->offset, 4);
      depth[i] = std::isfinite(z) && z > 0.0f ? z : 0.0f;
      if (frgb) {
        std::uint32_t v;
        std::memcpy(&v, p + frgb->offset, 4);
        rgb[i] = {static_cast<std::uint8_t>((v >> 16) & 0xff), static_cast<std::uint8_t>((v >> 8) & 0xff),
                  static_cast<std::uint8_t>(v & 0xff)};
      }
      if (flabel) {
        std::uint32_t v = 0;
        if (flabel->is('U', 4) || flabel->is('I', 4)) {
          std::memcpy(&v, p + flabel->offset, 4);
        }
        if (v > 0xffffu) {
          ++bad_labels;
          v = 0;
        }
        labels[i] = static_cast<std::uint16_t>(v);
      }
    }
    if (bad_labels > 0) {
      throw FrameError(path, std::to_string(bad_labels) + " labels exceed 65535", frame_no);
    }
    FrameData f;
    f.sequence = index;
    f.host_time = times_[index];
    f.origin = {"pcd", path, {}, frame_no};
    f.metric_depth = DepthImage(w, h, std::move(depth));
    f.metric_depth_grid = Grid::kRgbCamera;
    if (frgb) f.rgb = RgbImage(w, h, std::move(rgb));
    if (flabel) f.labels = LabelImage(w, h, std::move(labels));
    return Frame(std::move(f));
  }

 private:
  /// The header only (every size checked against the file): pcd::read_pcd.
  static pcd::Cloud checked_header(const std::string& path, std::int64_t frame_no) {
    return pcd::read_pcd(path, frame_no, /*header_only=*/true);
  }

  /// The whole cloud, which must be organised with float x, y, z.
  static pcd::Cloud load(const std::string& path, std::int64_t frame_no) {
    pcd::Cloud c = pcd::read_pcd(path, frame_no);
    if (c.height <= 1) {
      throw FrameError(path, "not an organised cloud (height " + std::to_string(c.height) +
                                 "): an RGB-D frame needs one point per pixel", frame_no);
    }
    for (const char* name : {"x", "y", "z"}) {
      const auto* f = c.field(name);
      if (f == nullptr || !f->is('F', 4) || f->offset + 4 > c.point_step) {
        throw FrameError(path, std::string("no float field '") + name + "'", frame_no);
      }
    }
    return c;
  }

  /// Fits fx, cx and fy, cy to the organised points: pixel (u, v) holds (x, y, z) with
  /// u = fx x / z + cx. Falls back to TUM's defaults (f 525) when the fit is poor.
  static Intrinsics fit_intrinsics(const fs::path& file) {
    const pcd::Cloud c = load(file.string(), 0);
    const auto* fx = c.field("x");
    const auto* fy = c.field("y");
    const auto* fz = c.field("z");
    std::vector<std::pair<double, double>> us, vs;
    const int w = static_cast<int>(c.width), h = static_cast<int>(c.height);
    for (int v = 0; v < h; v += 2) {
      for (int u = 0; u < w; u += 2) {
        const std::uint8_t* p = c.data.data() + (static_cast<std::size_t>(v) * c.width + static_cast<std::size_t>(u)) * c.point_step;
        float x, y, z;
        std::memcpy(&x, p + fx->offset, 4);
        std::memcpy(&y, p + fy->offset, 4);
        std::memcpy(&z, p + fz->offset, 4);
        if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || z <= 0) continue;
        us.emplace_back(x / z, u);
        vs.emplace_back(y / z, v);
      }
    }
    const Fit a = fit_axis(us), b = fit_axis(vs);
    Intrinsics k = tum_default_intrinsics();
    k.width = w;
    k.height = h;
    if (a.n >= 100 && b.n >= 100 && a.rms < 1.0 && b.rms < 1.0 && a.f > 100 && b.f > 100) {
      k.fx = a.f;
      k.cx = a.c;
      k.fy = b.f;
      k.cy = b.c;
    }
    return k;
  }

  std::vector<fs::path> files_;
};

}  // namespace

std::unique_ptr<Recording> open_pcd(const fs::path& path, const std::optional<Calibration>& calibration) {
  return std::make_unique<PcdRecording>(path, calibration);
}

}  // namespace unstack
