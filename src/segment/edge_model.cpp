#include "unstack/segment/edge_model.hpp"

#include <cstdlib>
#include <map>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>
#include <stdexcept>

#include "unstack/core/error.hpp"

namespace unstack {

struct EdgeModel::Impl {
  cv::Ptr<cv::ml::RTrees> forest;
};

const std::array<const char*, kEdgeFeatures>& edge_feature_names() {
  static const std::array<const char*, kEdgeFeatures> names = {"normal_angle_deg",
                                                               "pairs",
                                                               "contact",
                                                               "convexity_centroids",
                                                               "convexity_local",
                                                               "convexity_continuous",
                                                               "flat",
                                                               "fits_one_plane",
                                                               "one_plane_rms_ratio",
                                                               "planar_rms_ratio_a",
                                                               "planar_rms_ratio_b",
                                                               "step_ratio",
                                                               "colour_difference",
                                                               "depth",
                                                               "planar_count",
                                                               "face_count",
                                                               "coloured_share",
                                                               "log_pixels_min",
                                                               "log_pixels_max"};
  return names;
}

namespace {
cv::Mat to_mat(const std::vector<EdgeFeatures>& rows) {
  cv::Mat m(static_cast<int>(rows.size()), static_cast<int>(kEdgeFeatures), CV_32F);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    std::copy(rows[r].begin(), rows[r].end(), m.ptr<float>(static_cast<int>(r)));
  }
  return m;
}
}  // namespace

std::shared_ptr<const EdgeModel> EdgeModel::load(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) {
    throw ConfigError(file.string(), "", "edge model not found (train one: unstack train-edges)");
  }
  cv::Ptr<cv::ml::RTrees> forest;
  try {
    forest = cv::ml::RTrees::load(file.string());
  } catch (const cv::Exception& e) {
    throw ConfigError(file.string(), "", std::string("edge model unreadable: ") + e.what());
  }
  if (forest.empty() || !forest->isTrained()) {
    throw ConfigError(file.string(), "",
                      "edge model unreadable: not a trained OpenCV RTrees model");
  }
  if (forest->getVarCount() != static_cast<int>(kEdgeFeatures)) {
    throw ConfigError(file.string(), "",
                      "edge model reads " + std::to_string(forest->getVarCount()) +
                          " features, this build computes " + std::to_string(kEdgeFeatures));
  }
  auto impl = std::make_shared<Impl>();
  impl->forest = forest;
  return std::make_shared<const EdgeModel>(std::move(impl));
}

std::shared_ptr<const EdgeModel> EdgeModel::train(const std::vector<EdgeFeatures>& features,
                                                  const std::vector<std::uint8_t>& same,
                                                  const EdgeModelTraining& settings) {
  if (features.empty() || features.size() != same.size()) {
    throw std::invalid_argument("EdgeModel::train: no samples, or labels do not match them");
  }
  std::size_t ones = 0;
  for (const std::uint8_t s : same) ones += s ? 1 : 0;
  if (ones == 0 || ones == same.size()) {
    throw std::invalid_argument("EdgeModel::train: samples of one class only");
  }
  cv::Mat labels(static_cast<int>(same.size()), 1, CV_32F);
  for (std::size_t i = 0; i < same.size(); ++i) labels.at<float>(static_cast<int>(i)) = same[i];
  auto forest = cv::ml::RTrees::create();
  forest->setMaxDepth(settings.max_depth);
  forest->setMinSampleCount(settings.min_samples);
  forest->setRegressionAccuracy(0);
  forest->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER, settings.trees, 0));
  // The forest's bootstrap samples and feature subsets are drawn from the thread's cv::theRNG():
  // a fixed state makes training deterministic; the caller's state is put back after.
  const std::uint64_t caller_state = cv::theRNG().state;
  cv::theRNG().state = 0x12345678;
  forest->train(cv::ml::TrainData::create(to_mat(features), cv::ml::ROW_SAMPLE, labels));
  cv::theRNG().state = caller_state;
  auto impl = std::make_shared<Impl>();
  impl->forest = forest;
  return std::make_shared<const EdgeModel>(std::move(impl));
}

void EdgeModel::save(const std::filesystem::path& file) const {
  try {
    impl_->forest->save(file.string());
  } catch (const cv::Exception& e) {
    throw Error("cannot write the edge model " + file.string() + ": " + e.what());
  }
}

std::vector<float> EdgeModel::predict(const std::vector<EdgeFeatures>& rows) const {
  std::vector<float> out(rows.size(), 0.0f);
  if (rows.empty()) return out;
  cv::Mat result;
  impl_->forest->predict(to_mat(rows), result);
  for (std::size_t r = 0; r < rows.size(); ++r) out[r] = result.at<float>(static_cast<int>(r));
  return out;
}

std::filesystem::path edge_model_path(const std::filesystem::path& models_dir) {
  if (!models_dir.empty()) return models_dir / "edges.yml.gz";
  if (const char* env = std::getenv("UNSTACK_MODELS"); env != nullptr && *env != '\0') {
    return std::filesystem::path(env) / "edges.yml.gz";
  }
  return std::filesystem::path(UNSTACK_MODELS_DIR) / "edges.yml.gz";
}

std::shared_ptr<const EdgeModel> load_edge_model(const std::filesystem::path& models_dir) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const EdgeModel>> cache;
  const std::string path = edge_model_path(models_dir).string();
  const std::lock_guard<std::mutex> lock(mutex);
  auto& slot = cache[path];
  if (!slot) slot = EdgeModel::load(path);
  return slot;
}

}  // namespace unstack
