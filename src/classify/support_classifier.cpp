// The learned support classifier: a d -> H -> 4 network, sigmoid units, per-output binary
// cross-entropy against the one-hot class, mini-batch SGD with class weights. Double precision and
// a single thread, so training is bit-for-bit deterministic for a seed.
#include "unstack/classify/support_classifier.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <random>
#include <stdexcept>
#include <unordered_map>

#include "classify/model_io.hpp"
#include "unstack/core/error.hpp"
#include "unstack/support/synth_scene.hpp"
#include "unstack/synth/ground_truth.hpp"

namespace unstack::classify {

namespace {

constexpr const char* kFormat = "unstack-support-classifier";
constexpr int kVersion = 1;

using Mat = Eigen::MatrixXd;
using Vec = Eigen::VectorXd;

std::vector<std::string> support_class_names() {
  std::vector<std::string> out;
  for (int k = 0; k < static_cast<int>(kSupportClassCount); ++k) {
    out.emplace_back(support::to_string(static_cast<support::SupportType>(k)));
  }
  return out;
}

Eigen::ArrayXXd sigmoid(const Eigen::ArrayXXd& z) { return 1.0 / (1.0 + (-z).exp()); }

/// Uniform in [-a, a) from raw mt19937_64 bits (the standard distributions are
/// implementation-defined).
double uniform_sym(std::mt19937_64& rng, double a) {
  return a * (2.0 * (static_cast<double>(rng() >> 11) * 0x1.0p-53) - 1.0);
}

cv::Mat to_cv(const Mat& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < out.rows; ++r) {
    for (int c = 0; c < out.cols; ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

}  // namespace

support::StructureClass to_support(StructureClass c) {
  switch (c) {
    case StructureClass::kFloor:
      return support::StructureClass::kFloor;
    case StructureClass::kWall:
      return support::StructureClass::kWall;
    case StructureClass::kFurniture:
      return support::StructureClass::kFurniture;
    case StructureClass::kGraspable:
      return support::StructureClass::kGraspable;
    case StructureClass::kOther:
      break;
  }
  return support::StructureClass::kOther;
}

void SupportSamples::append(const SupportSamples& other) {
  features.insert(features.end(), other.features.begin(), other.features.end());
  labels.insert(labels.end(), other.labels.begin(), other.labels.end());
}

support::Scene truth_scene(const LabelledFrame& frame) {
  if (frame.scene) return support::build_ground_truth_scene(*frame.scene, frame.truth, frame.depth);
  std::vector<support::RegionSpec> specs;
  for (std::size_t i = 0; i < frame.truth_regions.size(); ++i) {
    support::RegionSpec s;
    s.label = frame.truth_regions[i].id;
    const StructureClass c = frame.truth_classes[i];
    s.kind = (c == StructureClass::kFloor || c == StructureClass::kWall ||
              c == StructureClass::kFurniture)
                 ? RegionKind::kPlane
                 : RegionKind::kObject;
    s.structure = to_support(c);
    specs.push_back(s);
  }
  return support::build_scene_from_labels(frame.truth, frame.depth, specs);
}

void support_samples(const LabelledFrame& frame, SupportSamples* gt, SupportSamples* segmented) {
  if (!frame.scene) return;
  const std::vector<synth::SupportLink> links = frame.scene->active_links();
  if (gt != nullptr) {
    const support::Scene scene = truth_scene(frame);
    const std::vector<std::uint16_t> ids = scene.labels();
    for (support::RegionId a = 0; a < scene.size(); ++a) {
      for (support::RegionId b = 0; b < scene.size(); ++b) {
        if (a == b) continue;
        gt->features.push_back(support::pair_features(scene, a, b));
        gt->labels.push_back(synth::support_class(links, ids[a], ids[b]));
      }
    }
  }
  if (segmented != nullptr) {
    const Segmentation& s = frame.segmentation;
    const std::vector<std::uint16_t> match = match_to_truth(s.labels, s.regions, frame.truth);
    std::unordered_map<std::uint16_t, std::uint16_t> truth_of;
    for (std::size_t i = 0; i < s.regions.size(); ++i) truth_of[s.regions[i].id] = match[i];
    const support::Scene scene = support::build_scene(s, frame.depth);
    const std::vector<std::uint16_t> ids = scene.labels();
    for (support::RegionId a = 0; a < scene.size(); ++a) {
      const std::uint16_t ta = truth_of.count(ids[a]) ? truth_of.at(ids[a]) : 0;
      if (ta == 0) continue;
      for (support::RegionId b = 0; b < scene.size(); ++b) {
        const std::uint16_t tb = truth_of.count(ids[b]) ? truth_of.at(ids[b]) : 0;
        if (a == b || tb == 0 || tb == ta) continue;
        segmented->features.push_back(support::pair_features(scene, a, b));
        segmented->labels.push_back(synth::support_class(links, ta, tb));
      }
    }
  }
}

struct LearnedSupportModel::Impl {
  FeatureScaler scaler;
  Mat W1;  ///< hidden x features
  Vec b1;
  Mat W2;  ///< outputs x hidden
  Vec b2;
  SupportTrainingOptions options;
  std::size_t samples = 0;
  std::array<double, kSupportClassCount> class_weight{};
};

LearnedSupportModel::LearnedSupportModel() = default;
LearnedSupportModel::~LearnedSupportModel() = default;
LearnedSupportModel::LearnedSupportModel(LearnedSupportModel&&) noexcept = default;
LearnedSupportModel& LearnedSupportModel::operator=(LearnedSupportModel&&) noexcept = default;

bool LearnedSupportModel::empty() const noexcept { return !impl_; }

LearnedSupportModel LearnedSupportModel::train(const SupportSamples& samples,
                                               const SupportTrainingOptions& o) {
  const std::size_t n = samples.size();
  constexpr std::size_t d = support::kPairFeatureCount;
  if (n == 0 || samples.features.size() != n) {
    throw std::invalid_argument("LearnedSupportModel::train: no samples");
  }
  if (o.hidden < 1 || o.batch < 1 || o.updates < 0) {
    throw std::invalid_argument("LearnedSupportModel::train: hidden, batch must be >= 1");
  }
  auto impl = std::make_unique<Impl>();
  impl->options = o;
  impl->samples = n;
  std::vector<float> rows;
  rows.reserve(n * d);
  for (const auto& f : samples.features) rows.insert(rows.end(), f.begin(), f.end());
  impl->scaler = FeatureScaler::fit(rows, d);
  Mat X(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(n));  // column per sample
  for (std::size_t i = 0; i < n; ++i) {
    std::span<float> row(rows.data() + i * d, d);
    impl->scaler.apply(row);
    for (std::size_t k = 0; k < d; ++k)
      X(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(i)) = row[k];
  }
  // Class weights: share^-power, normalised to mean 1 over the samples.
  std::array<double, kSupportClassCount> count{};
  for (const auto t : samples.labels) count[static_cast<std::size_t>(t)] += 1;
  std::array<double, kSupportClassCount> weight{};
  double mean_w = 0;
  for (std::size_t k = 0; k < kSupportClassCount; ++k) {
    weight[k] = count[k] > 0 ? std::pow(count[k] / static_cast<double>(n), -o.weight_power) : 0.0;
    mean_w += weight[k] * count[k];
  }
  mean_w /= static_cast<double>(n);
  for (double& w : weight) w /= mean_w;
  impl->class_weight = weight;

  std::mt19937_64 rng(o.seed);
  const auto H = static_cast<Eigen::Index>(o.hidden);
  const auto K = static_cast<Eigen::Index>(kSupportClassCount);
  impl->W1 = Mat(H, static_cast<Eigen::Index>(d));
  impl->W2 = Mat(K, H);
  const double a1 = 1.0 / std::sqrt(static_cast<double>(d)),
               a2 = 1.0 / std::sqrt(static_cast<double>(H));
  for (Eigen::Index i = 0; i < impl->W1.size(); ++i) impl->W1.data()[i] = uniform_sym(rng, a1);
  for (Eigen::Index i = 0; i < impl->W2.size(); ++i) impl->W2.data()[i] = uniform_sym(rng, a2);
  impl->b1 = Vec::Zero(H);
  impl->b2 = Vec::Zero(K);

  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  shuffle_indices(order, rng());
  std::size_t pos = 0;
  const auto B = static_cast<std::size_t>(o.batch);
  Mat xb(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(B));
  Mat yb(K, static_cast<Eigen::Index>(B));
  Vec wb(static_cast<Eigen::Index>(B));
  for (int u = 0; u < o.updates; ++u) {
    yb.setZero();
    for (std::size_t j = 0; j < B; ++j) {
      if (pos == n) {
        shuffle_indices(order, rng());
        pos = 0;
      }
      const std::size_t i = order[pos++];
      xb.col(static_cast<Eigen::Index>(j)) = X.col(static_cast<Eigen::Index>(i));
      const auto t = static_cast<std::size_t>(samples.labels[i]);
      yb(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(j)) = 1.0;
      wb(static_cast<Eigen::Index>(j)) = weight[t];
    }
    // Forward.
    const Mat h = sigmoid((impl->W1 * xb).colwise() + impl->b1).matrix();
    const Mat out = sigmoid((impl->W2 * h).colwise() + impl->b2).matrix();
    // Cross-entropy with sigmoid outputs: dL/dz2 = (out - y), weighted per sample.
    const Mat d2 = (out - yb) * wb.asDiagonal();
    const Mat d1 = ((impl->W2.transpose() * d2).array() * h.array() * (1.0 - h.array())).matrix();
    const double step = o.learning_rate / static_cast<double>(B);
    impl->W2.noalias() -= step * d2 * h.transpose();
    impl->b2 -= step * d2.rowwise().sum();
    impl->W1.noalias() -= step * d1 * xb.transpose();
    impl->b1 -= step * d1.rowwise().sum();
  }
  LearnedSupportModel m;
  m.impl_ = std::move(impl);
  return m;
}

std::array<double, kSupportClassCount> LearnedSupportModel::outputs(
    const support::PairFeatures& features) const {
  if (!impl_) throw std::logic_error("LearnedSupportModel: no model loaded");
  support::PairFeatures f = features;
  impl_->scaler.apply(f);
  Vec x(static_cast<Eigen::Index>(f.size()));
  for (std::size_t k = 0; k < f.size(); ++k) x(static_cast<Eigen::Index>(k)) = f[k];
  const Vec h = sigmoid((impl_->W1 * x + impl_->b1).array()).matrix();
  const Vec o = sigmoid((impl_->W2 * h + impl_->b2).array()).matrix();
  std::array<double, kSupportClassCount> out{};
  for (std::size_t k = 0; k < kSupportClassCount; ++k) out[k] = o(static_cast<Eigen::Index>(k));
  return out;
}

support::PairResult LearnedSupportModel::predict(const support::PairFeatures& features) const {
  const auto o = outputs(features);
  std::size_t best = 0;
  double sum = 0;
  for (std::size_t k = 0; k < kSupportClassCount; ++k) {
    sum += o[k];
    if (o[k] > o[best]) best = k;
  }
  return {static_cast<support::SupportType>(best), sum > 0 ? o[best] / sum : 0.0};
}

void LearnedSupportModel::save(const std::filesystem::path& path) const {
  if (!impl_) throw std::logic_error("LearnedSupportModel::save: no model");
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
  for (const std::string& n : support_class_names()) fs << n;
  fs << "]";
  write_feature_block(fs, support::pair_feature_names(), impl_->scaler);
  const SupportTrainingOptions& o = impl_->options;
  fs << "training"
     << "{";
  fs << "method"
     << "sigmoid MLP, per-output cross-entropy, mini-batch SGD, class weights";
  fs << "hidden" << o.hidden << "learning_rate" << o.learning_rate << "batch" << o.batch;
  fs << "updates" << o.updates << "weight_power" << o.weight_power;
  fs << "seed" << std::to_string(o.seed) << "samples" << static_cast<int>(impl_->samples);
  fs << "class_weight"
     << "[";
  for (const double w : impl_->class_weight) fs << w;
  fs << "]";
  fs << "}";
  fs << "W1" << to_cv(impl_->W1) << "b1" << to_cv(impl_->b1);
  fs << "W2" << to_cv(impl_->W2) << "b2" << to_cv(impl_->b2);
  fs.release();
}

LearnedSupportModel LearnedSupportModel::load(const std::filesystem::path& path) {
  const std::string p = path.string();
  cv::FileStorage fs = open_model_file(path, kFormat, kVersion);
  auto impl = std::make_unique<Impl>();
  const cv::FileNode cn = fs["classes"];
  const std::vector<std::string> names = support_class_names();
  if (!cn.isSeq() || cn.size() != names.size()) {
    throw ConfigError(p, "classes", "expected below, side, contain, none");
  }
  for (std::size_t k = 0; k < names.size(); ++k) {
    const cv::FileNode c = cn[static_cast<int>(k)];
    if (!c.isString() || c.string() != names[k]) {
      throw ConfigError(p, "classes", "expected below, side, contain, none");
    }
  }
  impl->scaler = read_feature_block(fs, p, support::pair_feature_names());
  const auto read = [&](const char* key, int rows, int cols) {
    cv::Mat m;
    try {
      fs[key] >> m;
    } catch (const cv::Exception& e) {
      throw ConfigError(p, key, std::string("unreadable: ") + e.what());
    }
    if (m.type() != CV_64F || (rows >= 0 && m.rows != rows) || (cols >= 0 && m.cols != cols)) {
      throw ConfigError(p, key, "missing or of the wrong size");
    }
    Mat out(m.rows, m.cols);
    for (int r = 0; r < m.rows; ++r) {
      for (int c = 0; c < m.cols; ++c) out(r, c) = m.at<double>(r, c);
    }
    return out;
  };
  const int d = static_cast<int>(support::kPairFeatureCount);
  impl->W1 = read("W1", -1, d);
  const auto H = static_cast<int>(impl->W1.rows());
  if (H < 1) throw ConfigError(p, "W1", "no hidden units");
  impl->b1 = read("b1", H, 1).col(0);
  impl->W2 = read("W2", static_cast<int>(kSupportClassCount), H);
  impl->b2 = read("b2", static_cast<int>(kSupportClassCount), 1).col(0);
  const cv::FileNode tn = fs["training"];
  if (tn.isMap()) {
    impl->options.hidden = H;
    impl->options.learning_rate = static_cast<double>(tn["learning_rate"]);
    impl->options.batch = static_cast<int>(tn["batch"]);
    impl->options.updates = static_cast<int>(tn["updates"]);
    impl->options.weight_power = static_cast<double>(tn["weight_power"]);
    impl->options.seed = std::strtoull(static_cast<std::string>(tn["seed"]).c_str(), nullptr, 10);
    impl->samples = static_cast<std::size_t>(static_cast<int>(tn["samples"]));
    const cv::FileNode cw = tn["class_weight"];
    for (std::size_t k = 0; k < kSupportClassCount && cw.isSeq() && k < cw.size(); ++k) {
      impl->class_weight[k] = static_cast<double>(cw[static_cast<int>(k)]);
    }
  }
  LearnedSupportModel m;
  m.impl_ = std::move(impl);
  return m;
}

LearnedSupportClassifier::LearnedSupportClassifier(const LearnedSupportModel& model,
                                                   const support::Scene& scene)
    : model_(model), scene_(scene) {}

support::PairResult LearnedSupportClassifier::classify(support::RegionId a, support::RegionId b) {
  ++calls_;
  return model_.predict(support::pair_features(scene_, a, b));
}

ConfusionMatrix evaluate(const LearnedSupportModel& model, const SupportSamples& samples) {
  ConfusionMatrix m(support_class_names());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const support::PairResult r = model.predict(samples.features[i]);
    m.add(static_cast<std::size_t>(samples.labels[i]), static_cast<std::size_t>(r.type));
  }
  return m;
}

std::filesystem::path default_support_model() { return default_models_dir() / "support.yml"; }

}  // namespace unstack::classify
