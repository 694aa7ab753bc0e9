#include "unstack/segment/evaluation.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>

namespace unstack {

std::vector<ObjectScore> score_osd_objects(const LabelImage& truth, const LabelImage& prediction) {
  if (truth.width() != prediction.width() || truth.height() != prediction.height()) {
    throw std::invalid_argument("score_osd_objects: label images differ in size");
  }
  std::map<std::uint16_t, std::size_t> gt_area, pred_area;
  std::map<std::pair<std::uint16_t, std::uint16_t>, std::size_t> inter;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const std::uint16_t g = truth.data()[i] / 10u;
    const std::uint16_t p = prediction.data()[i];
    if (p) ++pred_area[p];
    if (g >= 2) {
      ++gt_area[g];
      if (p) ++inter[{g, p}];
    }
  }
  std::vector<ObjectScore> out;
  for (const auto& [g, area] : gt_area) {
    ObjectScore s;
    s.object = g;
    s.pixels = area;
    std::uint16_t best = 0;
    std::vector<std::size_t> covers;
    for (auto it = inter.lower_bound({g, 0}); it != inter.end() && it->first.first == g; ++it) {
      const std::size_t k = it->second;
      const double iou =
          static_cast<double>(k) / static_cast<double>(area + pred_area[it->first.second] - k);
      if (iou > s.best_iou) {
        s.best_iou = iou;
        best = it->first.second;
      }
    }
    for (auto it = inter.lower_bound({g, 0}); it != inter.end() && it->first.first == g; ++it) {
      if (it->first.second != best &&
          static_cast<double>(it->second) >= 0.2 * static_cast<double>(area)) {
        s.over = true;
      }
    }
    s.best_region = best;
    if (best) {
      for (const auto& [h, harea] : gt_area) {
        if (h == g) continue;
        const auto it = inter.find({h, best});
        if (it != inter.end() &&
            static_cast<double>(it->second) >= 0.2 * static_cast<double>(harea)) {
          s.under = true;
          s.under_with.push_back(h);
        }
      }
    }
    out.push_back(s);
  }
  return out;
}

ScoreSummary summarise(const std::vector<ObjectScore>& scores) {
  ScoreSummary s;
  s.objects = scores.size();
  if (scores.empty()) return s;
  for (const ObjectScore& o : scores) {
    s.mean_iou += o.best_iou;
    s.iou50 += o.best_iou >= 0.5 ? 1 : 0;
    s.iou80 += o.best_iou >= 0.8 ? 1 : 0;
    s.over += o.over ? 1 : 0;
    s.under += o.under ? 1 : 0;
  }
  const auto n = static_cast<double>(scores.size());
  s.mean_iou /= n;
  s.iou50 /= n;
  s.iou80 /= n;
  s.over /= n;
  s.under /= n;
  return s;
}

std::string osd_learn_category(int scene) {
  if (scene >= 0 && scene <= 16) return "boxes";
  if (scene >= 17 && scene <= 24) return "stacked";
  if (scene >= 25 && scene <= 32) return "occluded";
  if (scene >= 33 && scene <= 44) return "cylinders";
  return "other";
}

}  // namespace unstack
