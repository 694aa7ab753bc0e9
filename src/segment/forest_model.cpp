#include "unstack/segment/forest_model.hpp"

#include <cstdlib>
#include <map>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>
#include <stdexcept>
#include <string>

#include "unstack/core/error.hpp"
#include "unstack/segment/edge_model.hpp"
#include "unstack/segment/region_model.hpp"

namespace unstack {

template <class Kind>
struct ForestModel<Kind>::Impl {
  cv::Ptr<cv::ml::RTrees> forest;
};

namespace {
template <class Rows>
cv::Mat to_mat(const Rows& rows, std::size_t columns) {
  cv::Mat m(static_cast<int>(rows.size()), static_cast<int>(columns), CV_32F);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    std::copy(rows[r].begin(), rows[r].end(), m.ptr<float>(static_cast<int>(r)));
  }
  return m;
}
}  // namespace

template <class Kind>
std::shared_ptr<const ForestModel<Kind>> ForestModel<Kind>::load(
    const std::filesystem::path& file) {
  const std::string what = Kind::what;
  if (!std::filesystem::exists(file)) {
    throw ConfigError(file.string(), "",
                      what + " not found (train one: " + std::string(Kind::trainer) + ")");
  }
  cv::Ptr<cv::ml::RTrees> forest;
  try {
    forest = cv::ml::RTrees::load(file.string());
  } catch (const cv::Exception& e) {
    throw ConfigError(file.string(), "", what + " unreadable: " + e.what());
  }
  if (forest.empty() || !forest->isTrained()) {
    throw ConfigError(file.string(), "", what + " unreadable: not a trained OpenCV RTrees model");
  }
  if (forest->getVarCount() != static_cast<int>(Kind::features)) {
    throw ConfigError(file.string(), "",
                      what + " reads " + std::to_string(forest->getVarCount()) +
                          " features, this build computes " + std::to_string(Kind::features));
  }
  auto impl = std::make_shared<Impl>();
  impl->forest = forest;
  return std::make_shared<const ForestModel>(std::move(impl));
}

template <class Kind>
std::shared_ptr<const ForestModel<Kind>> ForestModel<Kind>::train(
    const std::vector<Features>& features, const std::vector<std::uint8_t>& same,
    const ForestTraining& settings) {
  const std::string who = std::string(Kind::what) + " training";
  if (features.empty() || features.size() != same.size()) {
    throw std::invalid_argument(who + ": no samples, or labels do not match them");
  }
  std::size_t ones = 0;
  for (const std::uint8_t s : same) ones += s ? 1 : 0;
  if (ones == 0 || ones == same.size()) {
    throw std::invalid_argument(who + ": samples of one class only");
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
  forest->train(
      cv::ml::TrainData::create(to_mat(features, Kind::features), cv::ml::ROW_SAMPLE, labels));
  cv::theRNG().state = caller_state;
  auto impl = std::make_shared<Impl>();
  impl->forest = forest;
  return std::make_shared<const ForestModel>(std::move(impl));
}

template <class Kind>
void ForestModel<Kind>::save(const std::filesystem::path& file) const {
  try {
    impl_->forest->save(file.string());
  } catch (const cv::Exception& e) {
    throw Error("cannot write the " + std::string(Kind::what) + " " + file.string() + ": " +
                e.what());
  }
}

template <class Kind>
std::vector<float> ForestModel<Kind>::predict(const std::vector<Features>& rows) const {
  std::vector<float> out(rows.size(), 0.0f);
  if (rows.empty()) return out;
  cv::Mat result;
  impl_->forest->predict(to_mat(rows, Kind::features), result);
  for (std::size_t r = 0; r < rows.size(); ++r) out[r] = result.at<float>(static_cast<int>(r));
  return out;
}

template <class Kind>
std::filesystem::path forest_model_path(const std::filesystem::path& models_dir) {
  if (!models_dir.empty()) return models_dir / Kind::file;
  if (const char* env = std::getenv("UNSTACK_MODELS"); env != nullptr && *env != '\0') {
    return std::filesystem::path(env) / Kind::file;
  }
  return std::filesystem::path(UNSTACK_MODELS_DIR) / Kind::file;
}

template <class Kind>
std::shared_ptr<const ForestModel<Kind>> load_forest_model(
    const std::filesystem::path& models_dir) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const ForestModel<Kind>>> cache;
  const std::string path = forest_model_path<Kind>(models_dir).string();
  const std::lock_guard<std::mutex> lock(mutex);
  auto& slot = cache[path];
  if (!slot) slot = ForestModel<Kind>::load(path);
  return slot;
}

template class ForestModel<EdgeKind>;
template class ForestModel<RegionPairKind>;
template std::filesystem::path forest_model_path<EdgeKind>(const std::filesystem::path&);
template std::filesystem::path forest_model_path<RegionPairKind>(const std::filesystem::path&);
template std::shared_ptr<const ForestModel<EdgeKind>> load_forest_model<EdgeKind>(
    const std::filesystem::path&);
template std::shared_ptr<const ForestModel<RegionPairKind>> load_forest_model<RegionPairKind>(
    const std::filesystem::path&);

}  // namespace unstack
