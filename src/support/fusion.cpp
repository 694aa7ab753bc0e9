// Fusion of a learned pair classifier with the geometric model (support/fusion.hpp).
#include "unstack/support/fusion.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace unstack::support {

FusedSupportClassifier::FusedSupportClassifier(ProbabilisticPairClassifier& learned,
                                               GeometricSupportModel& geometric,
                                               FusionConfig config)
    : learned_(learned), geometric_(geometric), config_(config) {
  if (config_.learned_weight < 0 || config_.geometric_weight < 0 ||
      config_.learned_weight + config_.geometric_weight <= 0) {
    throw std::invalid_argument("FusionConfig: weights must be >= 0 and not both 0");
  }
  if (config_.geometric_floor < 0 || config_.geometric_floor > 1 || config_.veto_factor < 0 ||
      config_.veto_factor > 1) {
    throw std::invalid_argument("FusionConfig: geometric_floor and veto_factor must be in [0, 1]");
  }
  if (!(config_.veto_container_width >= 0)) {
    throw std::invalid_argument("FusionConfig: veto_container_width must be >= 0");
  }
}

std::array<bool, 4> FusedSupportClassifier::vetoed(RegionId a, RegionId b,
                                                   const PairFeatures& f) const {
  std::array<bool, 4> v{false, false, false, false};
  if (!config_.veto) return v;
  const Scene& scene = geometric_.scene();
  const double tol = contact_tolerance(scene, a, b);
  if (surface_distance(scene, a, b, f) > tol + config_.veto_distance) {
    v[class_index(SupportType::kBelow)] = true;
    v[class_index(SupportType::kSide)] = true;
    v[class_index(SupportType::kContain)] = true;
    return v;
  }
  if (feature(f, PairFeature::kVerticalGap) < -config_.veto_sunk) {
    v[class_index(SupportType::kBelow)] = true;
  }
  // A container is an object wider than what it holds (the geometric model's definition, and
  // what keeps a plate under a narrow bowl from being "inside" the bowl: part of the plate lies
  // in the bowl's hull, but the plate is wider than the bowl).
  const bool wider_than_container =
      config_.veto_container_width > 0 &&
      scene.region(a).footprint_area >
          config_.veto_container_width * scene.region(b).footprint_area;
  if (scene.region(b).is_plane() || wider_than_container ||
      feature(f, PairFeature::kContainment) < config_.veto_containment) {
    v[class_index(SupportType::kContain)] = true;
  }
  return v;
}

SupportDistribution FusedSupportClassifier::distribution(RegionId a, RegionId b) {
  const PairFeatures f = pair_features(geometric_.scene(), a, b);
  const SupportDistribution pl = learned_.distribution(a, b);
  const SupportDistribution pg = geometric_.distribution(a, b, f);
  SupportDistribution p{};
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (config_.rule == FusionConfig::Rule::kProduct) {
      p[k] = std::pow(std::max(pl[k], 0.0), config_.learned_weight) *
             std::pow(std::max(pg[k], config_.geometric_floor), config_.geometric_weight);
    } else {
      p[k] = config_.learned_weight * pl[k] + config_.geometric_weight * pg[k];
    }
  }
  const auto veto = vetoed(a, b, f);
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (veto[k]) p[k] *= config_.veto_factor;
  }
  double sum = 0;
  for (const double v : p) sum += v;
  if (!(sum > 0)) return SupportDistribution{0, 0, 0, 1};
  for (double& v : p) v /= sum;
  return p;
}

}  // namespace unstack::support
