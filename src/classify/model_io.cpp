#include "classify/model_io.hpp"

#include <cstdlib>
#include <random>

#include "unstack/core/error.hpp"

namespace unstack::classify {

cv::FileStorage open_model_file(const std::filesystem::path& path, const char* format,
                                int version) {
  const std::string p = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw ConfigError(p, "", "model file not found (train one with `unstack train`)");
  }
  cv::FileStorage fs;
  try {
    fs.open(p, cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    throw ConfigError(p, "", std::string("not a readable model file: ") + e.what());
  }
  if (!fs.isOpened()) throw ConfigError(p, "", "not a readable model file");
  const cv::FileNode f = fs["format"];
  if (!f.isString() || f.string() != format) {
    throw ConfigError(p, "format", std::string("expected '") + format + "'");
  }
  const cv::FileNode v = fs["version"];
  if (!v.isInt() || static_cast<int>(v) != version) {
    throw ConfigError(p, "version", "expected " + std::to_string(version));
  }
  return fs;
}

void write_feature_block(cv::FileStorage& fs, std::span<const std::string_view> names,
                         const FeatureScaler& scaler) {
  fs << "feature_count" << static_cast<int>(names.size());
  fs << "feature_names"
     << "[";
  for (const std::string_view n : names) fs << std::string(n);
  fs << "]";
  fs << "feature_mean"
     << "[";
  for (const double m : scaler.mean) fs << m;
  fs << "]";
  fs << "feature_scale"
     << "[";
  for (const double s : scaler.scale) fs << s;
  fs << "]";
}

FeatureScaler read_feature_block(const cv::FileStorage& fs, const std::string& path,
                                 std::span<const std::string_view> names) {
  const cv::FileNode count = fs["feature_count"];
  if (!count.isInt() || static_cast<int>(count) != static_cast<int>(names.size())) {
    throw ConfigError(path, "feature_count",
                      "expected " + std::to_string(names.size()) +
                          " (the model was trained on other features; retrain it)");
  }
  const cv::FileNode nn = fs["feature_names"];
  if (!nn.isSeq() || nn.size() != names.size()) {
    throw ConfigError(path, "feature_names", "expected " + std::to_string(names.size()) + " names");
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    const cv::FileNode n = nn[static_cast<int>(i)];
    if (!n.isString() || n.string() != names[i]) {
      throw ConfigError(path, "feature_names",
                        "feature " + std::to_string(i) + " should be '" + std::string(names[i]) +
                            "' (retrain the model)");
    }
  }
  FeatureScaler s;
  const auto read_vec = [&](const char* key, std::vector<double>& out) {
    const cv::FileNode node = fs[key];
    if (!node.isSeq() || node.size() != names.size()) {
      throw ConfigError(path, key, "expected " + std::to_string(names.size()) + " numbers");
    }
    for (const auto& x : node) {
      if (!x.isReal() && !x.isInt()) throw ConfigError(path, key, "not a number");
      out.push_back(static_cast<double>(x));
    }
  };
  read_vec("feature_mean", s.mean);
  read_vec("feature_scale", s.scale);
  for (const double v : s.scale) {
    if (!(v > 0)) throw ConfigError(path, "feature_scale", "scales must be positive");
  }
  return s;
}

void shuffle_indices(std::vector<std::size_t>& v, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (std::size_t i = v.size(); i > 1; --i) {
    const std::size_t j = static_cast<std::size_t>(rng() % i);
    std::swap(v[i - 1], v[j]);
  }
}

std::filesystem::path default_models_dir() {
  if (const char* env = std::getenv("UNSTACK_MODELS"); env != nullptr && *env != '\0') return env;
  return UNSTACK_MODELS_DIR;
}

}  // namespace unstack::classify
