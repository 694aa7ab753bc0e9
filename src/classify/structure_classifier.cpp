// The structure classifier: OpenCV ml::LogisticRegression (mini-batch) over normalised region
// features. Prediction evaluates the learnt one-vs-rest thetas directly (same numbers OpenCV's
// predict() uses) so that each class gets a probability, not just a label.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>
#include <stdexcept>

#include "classify/model_io.hpp"
#include "unstack/classify/structure.hpp"
#include "unstack/core/error.hpp"

namespace unstack::classify {

namespace {
constexpr const char* kFormat = "unstack-structure-classifier";
constexpr int kVersion = 1;
}  // namespace

FeatureScaler FeatureScaler::fit(std::span<const float> rows, std::size_t dims) {
  FeatureScaler s;
  s.mean.assign(dims, 0.0);
  s.scale.assign(dims, 1.0);
  const std::size_t n = dims ? rows.size() / dims : 0;
  if (n == 0) return s;
  std::vector<double> sq(dims, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t d = 0; d < dims; ++d) s.mean[d] += rows[i * dims + d];
  }
  for (double& m : s.mean) m /= static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t d = 0; d < dims; ++d) {
      const double v = rows[i * dims + d] - s.mean[d];
      sq[d] += v * v;
    }
  }
  for (std::size_t d = 0; d < dims; ++d) {
    s.scale[d] = std::max(std::sqrt(sq[d] / static_cast<double>(n)), 1e-6);
  }
  return s;
}

void FeatureScaler::apply(std::span<float> row) const {
  for (std::size_t d = 0; d < row.size() && d < mean.size(); ++d) {
    row[d] = static_cast<float>((row[d] - mean[d]) / scale[d]);
  }
}

struct StructureClassifier::Impl {
  FeatureScaler scaler;
  std::vector<StructureClass> classes;  ///< output k is classes[k]
  cv::Mat thetas;                       ///< CV_32F, rows = outputs (1 for two classes), bias first
  cv::Ptr<cv::ml::LogisticRegression> lr;
  StructureTrainingOptions options;
  std::size_t samples = 0;
};

StructureClassifier::StructureClassifier() = default;
StructureClassifier::~StructureClassifier() = default;
StructureClassifier::StructureClassifier(StructureClassifier&&) noexcept = default;
StructureClassifier& StructureClassifier::operator=(StructureClassifier&&) noexcept = default;

bool StructureClassifier::empty() const noexcept { return !impl_; }

const std::vector<StructureClass>& StructureClassifier::classes() const noexcept {
  static const std::vector<StructureClass> none;
  return impl_ ? impl_->classes : none;
}

StructureClassifier StructureClassifier::train(std::span<const RegionFeatures> features,
                                               std::span<const StructureClass> labels,
                                               const StructureTrainingOptions& o) {
  if (features.size() != labels.size()) {
    throw std::invalid_argument("StructureClassifier::train: features and labels differ in count");
  }
  // Samples per class (kOther ignored).
  std::vector<std::vector<std::size_t>> by_class(kStructureClassCount);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const int c = static_cast<int>(labels[i]);
    if (c < kStructureClassCount) by_class[static_cast<std::size_t>(c)].push_back(i);
  }
  std::vector<StructureClass> classes;
  std::size_t most = 0;
  for (int c = 0; c < kStructureClassCount; ++c) {
    if (!by_class[static_cast<std::size_t>(c)].empty()) {
      classes.push_back(static_cast<StructureClass>(c));
      most = std::max(most, by_class[static_cast<std::size_t>(c)].size());
    }
  }
  if (classes.size() < 2) {
    throw std::invalid_argument(
        "StructureClassifier::train: needs samples of at least two classes");
  }
  // The sample list: balanced by replication, then shuffled with our own Fisher-Yates on
  // mt19937_64 bits (std::shuffle's mapping is implementation-defined).
  std::vector<std::size_t> order;
  for (const auto& idx : by_class) {
    if (idx.empty()) continue;
    const std::size_t target = o.balance ? most : idx.size();
    for (std::size_t k = 0; k < target; ++k) order.push_back(idx[k % idx.size()]);
  }
  shuffle_indices(order, o.seed);

  std::vector<float> rows;
  rows.reserve(features.size() * kRegionFeatureCount);
  for (const RegionFeatures& f : features) rows.insert(rows.end(), f.begin(), f.end());
  // Statistics over the distinct samples (before replication).
  std::vector<float> distinct;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (static_cast<int>(labels[i]) < kStructureClassCount) {
      distinct.insert(distinct.end(), features[i].begin(), features[i].end());
    }
  }
  auto impl = std::make_unique<Impl>();
  impl->scaler = FeatureScaler::fit(distinct, kRegionFeatureCount);
  impl->classes = classes;
  impl->options = o;
  impl->samples = order.size();

  cv::Mat X(static_cast<int>(order.size()), static_cast<int>(kRegionFeatureCount), CV_32F);
  cv::Mat Y(static_cast<int>(order.size()), 1, CV_32F);
  for (std::size_t r = 0; r < order.size(); ++r) {
    float* row = X.ptr<float>(static_cast<int>(r));
    std::copy_n(features[order[r]].begin(), kRegionFeatureCount, row);
    impl->scaler.apply({row, kRegionFeatureCount});
    Y.at<float>(static_cast<int>(r)) = static_cast<float>(labels[order[r]]);
  }
  auto lr = cv::ml::LogisticRegression::create();
  lr->setLearningRate(o.learning_rate);
  lr->setIterations(o.iterations);
  lr->setMiniBatchSize(o.batch);
  lr->setTrainMethod(cv::ml::LogisticRegression::MINI_BATCH);
  lr->setRegularization(o.l2 ? cv::ml::LogisticRegression::REG_L2
                             : cv::ml::LogisticRegression::REG_DISABLE);
  lr->setTermCriteria(cv::TermCriteria(cv::TermCriteria::COUNT, o.iterations, 0.0));
  if (!lr->train(cv::ml::TrainData::create(X, cv::ml::ROW_SAMPLE, Y))) {
    throw std::runtime_error("StructureClassifier::train: OpenCV LogisticRegression failed");
  }
  impl->thetas = lr->get_learnt_thetas().clone();
  impl->lr = lr;
  StructureClassifier out;
  out.impl_ = std::move(impl);
  return out;
}

StructurePrediction StructureClassifier::predict(const RegionFeatures& features) const {
  if (!impl_) throw std::logic_error("StructureClassifier::predict: no model loaded");
  RegionFeatures x = features;
  impl_->scaler.apply(x);
  const cv::Mat& T = impl_->thetas;
  std::vector<double> p(impl_->classes.size(), 0.0);
  auto sigmoid_row = [&](int r) {
    const float* t = T.ptr<float>(r);
    double z = t[0];
    for (std::size_t d = 0; d < kRegionFeatureCount; ++d) z += static_cast<double>(t[d + 1]) * x[d];
    return 1.0 / (1.0 + std::exp(-z));
  };
  if (T.rows == 1) {  // two classes: the sigmoid is P(second class)
    p[1] = sigmoid_row(0);
    p[0] = 1.0 - p[1];
  } else {
    for (int r = 0; r < T.rows; ++r) p[static_cast<std::size_t>(r)] = sigmoid_row(r);
  }
  const auto best = static_cast<std::size_t>(std::max_element(p.begin(), p.end()) - p.begin());
  double sum = 0;
  for (const double v : p) sum += v;
  StructurePrediction out;
  out.cls = impl_->classes[best];
  out.probability = sum > 0 ? p[best] / sum : 0.0;
  return out;
}

std::vector<StructurePrediction> StructureClassifier::predict(
    std::span<const RegionFeatures> features) const {
  std::vector<StructurePrediction> out;
  out.reserve(features.size());
  for (const RegionFeatures& f : features) out.push_back(predict(f));
  return out;
}

std::vector<StructurePrediction> StructureClassifier::predict(const Segmentation& s,
                                                              const DepthStageResult& depth,
                                                              const RgbImage& rgb) const {
  const std::vector<RegionFeatures> f = region_features(s.labels, s.regions, depth, rgb);
  std::vector<StructurePrediction> out = predict(f);
  for (std::size_t i = 0; i < out.size(); ++i) out[i].id = s.regions[i].id;
  return out;
}

void StructureClassifier::save(const std::filesystem::path& path) const {
  if (!impl_) throw std::logic_error("StructureClassifier::save: no model");
  cv::FileStorage fs;
  try {
    fs.open(path.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception&) {
  }
  if (!fs.isOpened()) throw InputError(path.string(), "cannot write the model file");
  fs << "format" << kFormat;
  fs << "version" << kVersion;
  fs << "classes"
     << "[";
  for (const StructureClass c : impl_->classes) fs << std::string(structure_class_name(c));
  fs << "]";
  write_feature_block(fs, region_feature_names(), impl_->scaler);
  const StructureTrainingOptions& o = impl_->options;
  fs << "training"
     << "{";
  fs << "method"
     << "opencv ml::LogisticRegression MINI_BATCH";
  fs << "learning_rate" << o.learning_rate << "iterations" << o.iterations << "batch" << o.batch;
  fs << "l2" << static_cast<int>(o.l2) << "balance" << static_cast<int>(o.balance);
  fs << "seed" << std::to_string(o.seed) << "samples" << static_cast<int>(impl_->samples);
  fs << "}";
  fs << "logistic_regression"
     << "{";
  impl_->lr->write(fs);
  fs << "}";
  fs.release();
}

StructureClassifier StructureClassifier::load(const std::filesystem::path& path) {
  const std::string p = path.string();
  cv::FileStorage fs = open_model_file(path, kFormat, kVersion);
  auto impl = std::make_unique<Impl>();
  const cv::FileNode cn = fs["classes"];
  if (!cn.isSeq() || cn.size() < 2) throw ConfigError(p, "classes", "needs at least two classes");
  for (const auto& node : cn) {
    const std::string name = node.isString() ? node.string() : std::string{};
    const auto c = structure_class_from_name(name);
    if (!c || *c == StructureClass::kOther) {
      throw ConfigError(p, "classes", "unknown structure class '" + name + "'");
    }
    impl->classes.push_back(*c);
  }
  impl->scaler = read_feature_block(fs, p, region_feature_names());
  auto lr = cv::ml::LogisticRegression::create();
  const cv::FileNode ln = fs["logistic_regression"];
  if (!ln.isMap()) throw ConfigError(p, "logistic_regression", "missing");
  try {
    lr->read(ln);
  } catch (const cv::Exception& e) {
    throw ConfigError(p, "logistic_regression", std::string("unreadable: ") + e.what());
  }
  impl->thetas = lr->get_learnt_thetas().clone();
  const int outputs = impl->classes.size() == 2 ? 1 : static_cast<int>(impl->classes.size());
  if (impl->thetas.type() != CV_32F || impl->thetas.rows != outputs ||
      impl->thetas.cols != static_cast<int>(kRegionFeatureCount) + 1) {
    throw ConfigError(p, "logistic_regression.learnt_thetas",
                      "expected " + std::to_string(outputs) + " x " +
                          std::to_string(kRegionFeatureCount + 1) + " floats");
  }
  impl->lr = lr;
  const cv::FileNode tn = fs["training"];
  if (tn.isMap()) {
    impl->options.learning_rate = static_cast<double>(tn["learning_rate"]);
    impl->options.iterations = static_cast<int>(tn["iterations"]);
    impl->options.batch = static_cast<int>(tn["batch"]);
    impl->options.l2 = static_cast<int>(tn["l2"]) != 0;
    impl->options.balance = static_cast<int>(tn["balance"]) != 0;
    impl->options.seed = std::strtoull(static_cast<std::string>(tn["seed"]).c_str(), nullptr, 10);
    impl->samples = static_cast<std::size_t>(static_cast<int>(tn["samples"]));
  }
  StructureClassifier out;
  out.impl_ = std::move(impl);
  return out;
}

std::filesystem::path default_structure_model() { return default_models_dir() / "structure.yml"; }

std::filesystem::path model_in(const std::filesystem::path& models_dir,
                               const std::filesystem::path& default_model) {
  return models_dir.empty() ? default_model : models_dir / default_model.filename();
}

}  // namespace unstack::classify
