#include "unstack/support/relations.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace unstack::support {

std::string_view to_string(SupportType type) noexcept {
  switch (type) {
    case SupportType::kBelow:
      return "below";
    case SupportType::kSide:
      return "side";
    case SupportType::kContain:
      return "contain";
    case SupportType::kNone:
      return "none";
  }
  return "none";
}

std::optional<SupportType> support_type_from_string(std::string_view text) noexcept {
  for (const SupportType type :
       {SupportType::kBelow, SupportType::kSide, SupportType::kContain, SupportType::kNone}) {
    if (text == to_string(type)) return type;
  }
  return std::nullopt;
}

TableClassifier::TableClassifier(std::size_t region_count,
                                 std::span<const SupportRelation> relations)
    : region_count_(region_count) {
  table_.reserve(relations.size());
  for (const SupportRelation& r : relations) {
    if (r.supporter >= region_count || r.supported >= region_count) {
      throw std::invalid_argument("TableClassifier: relation names region " +
                                  std::to_string(std::max(r.supporter, r.supported)) + " of " +
                                  std::to_string(region_count));
    }
    if (r.supporter == r.supported) {
      throw std::invalid_argument("TableClassifier: region " + std::to_string(r.supporter) +
                                  " supports itself");
    }
    const std::uint64_t key = static_cast<std::uint64_t>(r.supported) * region_count + r.supporter;
    if (!table_.emplace(key, PairResult{r.type, r.probability}).second) {
      throw std::invalid_argument("TableClassifier: pair (" + std::to_string(r.supporter) + ", " +
                                  std::to_string(r.supported) + ") given twice");
    }
  }
}

PairResult TableClassifier::classify(RegionId a, RegionId b) {
  if (a >= region_count_ || b >= region_count_) return PairResult{};
  const auto it = table_.find(static_cast<std::uint64_t>(a) * region_count_ + b);
  return it == table_.end() ? PairResult{} : it->second;
}

}  // namespace unstack::support
