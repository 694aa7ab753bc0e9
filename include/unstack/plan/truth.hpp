// Ground truth for planning and evaluation: matching segmented regions to ground-truth objects,
// a pair classifier that answers from ground truth, and the OSD support files (docs/EVAL.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "unstack/core/image.hpp"
#include "unstack/support/relations.hpp"

namespace unstack::plan {

/// The share of a segmented region's pixels that must lie on one ground-truth object for the
/// region to take that object's label (docs/EVAL.md).
inline constexpr double kDefaultMatchOverlap = 0.5;

/// For every segmented region id r (index r of the result, 0..max id), the ground-truth object it
/// overlaps most, when that object holds at least `min_overlap` of r's pixels; 0 otherwise.
/// `truth` holds object ids (0 = none; pixels with no truth still count in r's size). Same size
/// images, else std::invalid_argument.
[[nodiscard]] std::vector<std::uint16_t> match_regions(const LabelImage& truth,
                                                       const LabelImage& segmented,
                                                       double min_overlap = kDefaultMatchOverlap);

/// OSD instance labels (0 invalid, 1-9 table, 10k+j part j of object k) to object ids: the table
/// becomes 1, object k stays k (k >= 2; OSD never uses k = 1).
[[nodiscard]] LabelImage osd_object_labels(const LabelImage& osd_labels);

/// How `supporter` supports `supported` (ground-truth object ids).
using TruthFunction = std::function<support::SupportType(int supported, int supporter)>;

/// Answers classify(a, b) from ground truth: `objects[i]` is the ground-truth object of dense
/// index i (0 = unmatched). Unmatched regions and two regions of one object are kNone; otherwise
/// truth(objects[a], objects[b]) with probability 1. For checking the planner and the evaluation
/// harness, never for reporting a classifier's accuracy.
class TruthClassifier final : public support::PairClassifier {
 public:
  TruthClassifier(std::vector<int> objects, TruthFunction truth)
      : objects_(std::move(objects)), truth_(std::move(truth)) {}
  [[nodiscard]] support::PairResult classify(support::RegionId a, support::RegionId b) override;

 private:
  std::vector<int> objects_;
  TruthFunction truth_;
};

/// One object of an OSD support file.
struct OsdObject {
  int id = 0;
  std::string structure;  ///< "furniture" (the table) or "graspable"
};

struct OsdRelation {
  int supporter = 0;
  int supported = 0;
  support::SupportType type = support::SupportType::kBelow;
};

struct OsdTarget {
  int target = 0;
  std::vector<int> order;  ///< expected removal order, the target last
};

/// tests/data/osd-support/learnN.json (format unstack-osd-support/1, docs/EVAL.md).
struct OsdSupportTruth {
  std::string scene;  ///< "learn17"
  int number = 0;     ///< 17
  std::string category;
  std::vector<OsdObject> objects;
  std::vector<OsdRelation> relations;
  std::vector<OsdTarget> targets;

  /// How `supporter` supports `supported` here (kNone when it does not, directly).
  [[nodiscard]] support::SupportType support(int supported, int supporter) const;
  [[nodiscard]] const OsdObject* find(int id) const;
};

/// Reads and checks one file. Throws InputError naming the file and the JSON path at fault.
[[nodiscard]] OsdSupportTruth load_osd_support(const std::filesystem::path& file);

/// Every learnN.json of a folder, sorted by N. Throws InputError when the folder has none.
[[nodiscard]] std::vector<OsdSupportTruth> load_osd_support_dir(const std::filesystem::path& dir);

}  // namespace unstack::plan
