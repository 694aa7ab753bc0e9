#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "unstack/core/error.hpp"
#include "unstack/io/recordings.hpp"

namespace unstack {

namespace fs = std::filesystem;

namespace {

const pcl::PCLPointField* field(const pcl::PCLPointCloud2& c, const std::string& name) {
  for (const auto& f : c.fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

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
    const pcl::PCLPointCloud2 header = checked_header(files_[0].string(), 0);
    info_.has_labels = field(header, "label") != nullptr;
    if (calibration) {
      info_.calibration = *calibration;
    } else {
      info_.calibration = Calibration::registered(fit_intrinsics(files_[0]), "pcd-fitted");
    }
  }

  [[nodiscard]] Frame read(std::size_t index) const override {
    const std::string path = files_.at(index).string();
    const auto frame_no = static_cast<std::int64_t>(index);
    pcl::PCLPointCloud2 c;
    load(path, c, frame_no);
    const int w = static_cast<int>(c.width), h = static_cast<int>(c.height);
    const auto& k = info_.calibration.rgb;
    if (w != k.width || h != k.height) {
      throw FrameError(path, "cloud is " + std::to_string(w) + "x" + std::to_string(h) +
                                 ", the calibration expects " + std::to_string(k.width) + "x" +
                                 std::to_string(k.height), frame_no);
    }
    const auto* fz = field(c, "z");
    const auto* frgb = field(c, "rgba") ? field(c, "rgba") : field(c, "rgb");
    // Packed colour is read as 4 bytes: a 1- or 2-byte `rgb` field would read past the point.
    if (frgb != nullptr && (pcl::getFieldSize(frgb->datatype) != 4 || frgb->offset + 4 > c.point_step)) {
      throw FrameError(path, "field '" + frgb->name + "' is not a packed 4-byte colour", frame_no);
    }
    const auto* flabel = field(c, "label");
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
        if (flabel->datatype == pcl::PCLPointField::UINT32 || flabel->datatype == pcl::PCLPointField::INT32) {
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
  /// PCL 1.13 allocates (and zeroes) what a header declares before it looks at the data: a
  /// 150-byte file saying WIDTH 16384 HEIGHT 16384 makes readHeader() touch 3 GB, and a
  /// binary_compressed block claiming a 4 GB uncompressed size makes read() allocate it. So the
  /// header's own numbers are read first and the declared points must fit the file: one byte per
  /// point at least (ascii), points x point size bytes (binary), the block's sizes (compressed).
  static void check_declared_size(const std::string& path, std::int64_t frame_no) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FrameError(path, "cannot open", frame_no);
    in.seekg(0, std::ios::end);
    const auto file_size = static_cast<std::uint64_t>(std::max<std::streamoff>(in.tellg(), 0));
    in.seekg(0);
    const auto bad = [&](const std::string& what) {
      return FrameError(path, "PCD header: " + what, frame_no);
    };
    constexpr std::uint64_t kMaxPoints = 16384ull * 16384ull;
    std::uint64_t width = 0, height = 1, points = 0;
    bool have_points = false;
    std::vector<std::uint64_t> sizes, counts;
    std::size_t fields = 0, types = 0;
    std::string data, line;
    for (int n = 0; !data.size() && std::getline(in, line); ++n) {
      if (n >= 64) throw bad("no DATA line in the first 64 lines");
      std::istringstream ss(line);
      std::string key;
      ss >> key;
      if (key.empty() || key[0] == '#') continue;
      const auto numbers = [&] {
        std::vector<std::uint64_t> v;
        std::string token;
        while (ss >> token) {
          if (token.empty() || token.size() > 12 ||
              !std::all_of(token.begin(), token.end(), [](char c) { return c >= '0' && c <= '9'; })) {
            throw bad(key + ": '" + token.substr(0, 20) + "' is not a count");
          }
          v.push_back(std::stoull(token));
        }
        if (v.empty()) throw bad(key + " without a value");
        return v;
      };
      if (key == "WIDTH") width = numbers()[0];
      else if (key == "HEIGHT") height = numbers()[0];
      else if (key == "POINTS") points = numbers()[0], have_points = true;
      else if (key == "SIZE") sizes = numbers();
      else if (key == "COUNT") counts = numbers();
      else if (key == "FIELDS" || key == "TYPE") {
        std::size_t n = 0;
        for (std::string token; ss >> token;) ++n;
        (key == "FIELDS" ? fields : types) = n;
      } else if (key == "DATA" && !(ss >> data)) {
        throw bad("DATA without an encoding");
      }
    }
    if (data.empty()) throw bad("no DATA line");
    if (width > kMaxPoints || height > kMaxPoints || width * height > kMaxPoints ||
        points > kMaxPoints) {
      throw bad("absurd number of points");
    }
    if (!have_points) points = width * height;
    // PCL sizes the cloud from these lines; without them its point size is not this one.
    if (fields == 0 || sizes.size() != fields || types != fields ||
        (!counts.empty() && counts.size() != fields)) {
      throw bad("FIELDS, SIZE, TYPE and COUNT must be present and name the same number of fields");
    }
    std::uint64_t point_step = 0;
    for (std::size_t i = 0; i < sizes.size(); ++i) {
      const std::uint64_t count = counts.empty() ? 1 : counts[i];
      if (sizes[i] > 8 || count > 65536) throw bad("absurd field size or count");
      point_step += sizes[i] * count;
    }
    const std::uint64_t declared = std::max(points, width * height) * point_step;
    const std::streamoff offset = in.tellg();
    const std::uint64_t left = offset < 0 ? 0 : file_size - static_cast<std::uint64_t>(offset);
    const auto too_big = [&](std::uint64_t have) {
      return bad("declares " + std::to_string(points) + " points (" + std::to_string(declared) +
                 " bytes), more than the " + std::to_string(have) + " bytes of data can hold");
    };
    if (data == "binary") {
      if (declared > left) throw too_big(left);
    } else if (data == "binary_compressed") {
      std::uint32_t sizes_of_block[2] = {0, 0};  // compressed, uncompressed
      if (left < 8 || !in.read(reinterpret_cast<char*>(sizes_of_block), 8)) {
        throw bad("binary_compressed data without its sizes");
      }
      // LZF turns at most 3 bytes into 264; anything claiming more is not LZF.
      if (sizes_of_block[0] > left - 8 || sizes_of_block[1] > 88ull * sizes_of_block[0] + 264) {
        throw bad("binary_compressed sizes " + std::to_string(sizes_of_block[0]) + " -> " +
                  std::to_string(sizes_of_block[1]) + " do not fit a file of " +
                  std::to_string(file_size) + " bytes");
      }
      if (declared > sizes_of_block[1]) throw too_big(sizes_of_block[1]);
    } else if (std::max(points, width * height) > left) {
      throw too_big(left);  // ascii: every point takes at least one byte
    }
  }

  /// Reads and checks a PCD header before PCL reads the data: PCL 1.13's reader crashes on some
  /// malformed files whose header it half accepts (no points, no fields).
  static pcl::PCLPointCloud2 checked_header(const std::string& path, std::int64_t frame_no) {
    check_declared_size(path, frame_no);
    pcl::PCLPointCloud2 header;
    Eigen::Vector4f origin;
    Eigen::Quaternionf orientation;
    int version = 0, type = 0;
    unsigned int offset = 0;
    pcl::PCDReader reader;
    int rc = 0;
    try {
      rc = reader.readHeader(path, header, origin, orientation, version, type, offset);
    } catch (const std::exception& e) {
      // PCL 1.13 indexes the tokens of a header line unchecked (`DATA` alone throws out_of_range).
      throw FrameError(path, std::string("not a readable PCD header (") + e.what() + ")", frame_no);
    }
    if (rc != 0) throw FrameError(path, "not a readable PCD header", frame_no);
    if (header.fields.empty() || header.width == 0 || header.height == 0 || header.point_step == 0) {
      throw FrameError(path, "PCD header declares no fields or no points", frame_no);
    }
    if (static_cast<std::uint64_t>(header.width) * header.height > 16384ull * 16384ull) {
      throw FrameError(path, "PCD header declares an absurd number of points", frame_no);
    }
    return header;
  }

  static void load(const std::string& path, pcl::PCLPointCloud2& c, std::int64_t frame_no) {
    (void)checked_header(path, frame_no);
    pcl::PCDReader reader;
    Eigen::Vector4f origin;
    Eigen::Quaternionf orientation;
    int version = 0;
    int rc = 0;
    try {
      rc = reader.read(path, c, origin, orientation, version);
    } catch (const std::exception& e) {
      throw FrameError(path, std::string("PCL cannot read this PCD file (") + e.what() + ")", frame_no);
    }
    if (rc != 0) throw FrameError(path, "PCL cannot read this PCD file", frame_no);
    if (c.height <= 1) {
      throw FrameError(path, "not an organised cloud (height " + std::to_string(c.height) +
                                 "): an RGB-D frame needs one point per pixel", frame_no);
    }
    for (const char* name : {"x", "y", "z"}) {
      const auto* f = field(c, name);
      if (f == nullptr || f->datatype != pcl::PCLPointField::FLOAT32 || f->offset + 4 > c.point_step) {
        throw FrameError(path, std::string("no float field '") + name + "'", frame_no);
      }
    }
    if (c.data.size() < static_cast<std::size_t>(c.width) * c.height * c.point_step) {
      throw FrameError(path, "truncated point data", frame_no);
    }
  }

  /// Fits fx, cx and fy, cy to the organised points: pixel (u, v) holds (x, y, z) with
  /// u = fx x / z + cx. Falls back to TUM's defaults (f 525) when the fit is poor.
  static Intrinsics fit_intrinsics(const fs::path& file) {
    pcl::PCLPointCloud2 c;
    load(file.string(), c, 0);
    const auto* fx = field(c, "x");
    const auto* fy = field(c, "y");
    const auto* fz = field(c, "z");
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
