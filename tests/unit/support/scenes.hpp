// Scenes for the support tests, written with object names instead of region ids.
#pragma once

#include <algorithm>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <vector>

#include "unstack/support/relations.hpp"

namespace unstack::support::testing {

class NamedScene {
 public:
  explicit NamedScene(std::vector<std::string> names) : names_(std::move(names)) {}

  [[nodiscard]] RegionId id(const std::string& name) const {
    const auto it = std::find(names_.begin(), names_.end(), name);
    if (it == names_.end()) throw std::out_of_range("no object " + name);
    return static_cast<RegionId>(it - names_.begin());
  }

  NamedScene& add(const std::string& supporter, const std::string& supported,
                  SupportType type = SupportType::kBelow, double probability = 1.0) {
    relations_.push_back(SupportRelation{id(supporter), id(supported), type, probability});
    return *this;
  }

  [[nodiscard]] std::vector<std::string> names(const std::vector<RegionId>& ids) const {
    std::vector<std::string> out;
    for (const RegionId i : ids) out.push_back(names_.at(i));
    return out;
  }

  [[nodiscard]] std::size_t size() const { return names_.size(); }
  [[nodiscard]] const std::vector<SupportRelation>& relations() const { return relations_; }

 private:
  std::vector<std::string> names_;
  std::vector<SupportRelation> relations_;
};

/// The paper's Fig. 3, as DESIGN.md reads it (same as tests/data/relations/fig3.json).
inline NamedScene fig3() {
  NamedScene s({"O", "O1", "O2", "O3", "O4", "O5", "O6", "O7", "O8", "O9"});
  s.add("O", "O1").add("O", "O4").add("O", "O7").add("O", "O8");
  s.add("O1", "O2").add("O1", "O3").add("O2", "O3");
  s.add("O4", "O5", SupportType::kContain).add("O4", "O6", SupportType::kContain);
  s.add("O7", "O9").add("O8", "O9", SupportType::kSide);
  return s;
}

using Names = std::vector<std::string>;

}  // namespace unstack::support::testing
