#include "unstack/synth/ground_truth.hpp"

#include <algorithm>
#include <deque>
#include <map>
#include <set>
#include <stdexcept>

namespace unstack::synth {

SupportType support_class(const std::vector<SupportLink>& links, int supported, int supporter) {
  for (const auto& l : links) {
    if (l.supported == supported && l.supporter == supporter) return l.type;
  }
  return SupportType::kNone;
}

namespace {

// Everything resting on `target` directly or through others (target excluded), sorted.
std::set<int> dependents_of(const std::vector<SupportLink>& links, int target) {
  std::set<int> seen{target};
  std::deque<int> queue{target};
  while (!queue.empty()) {
    const int n = queue.front();
    queue.pop_front();
    for (const auto& l : links) {
      if (l.supporter == n && seen.insert(l.supported).second) queue.push_back(l.supported);
    }
  }
  seen.erase(target);
  return seen;
}

// The objects lifted together with `o`: o, what it contains, recursively, within `set`.
std::set<int> carried_with(const std::vector<SupportLink>& links, int o, const std::set<int>& set) {
  std::set<int> carried{o};
  bool grew = true;
  while (grew) {
    grew = false;
    for (const auto& l : links) {
      if (l.type == SupportType::kContain && carried.count(l.supporter) != 0 &&
          set.count(l.supported) != 0 && carried.insert(l.supported).second) {
        grew = true;
      }
    }
  }
  return carried;
}

}  // namespace

SupportPlan support_plan(const std::vector<SupportLink>& links, int target) {
  SupportPlan plan;
  plan.target = target;
  const std::set<int> deps = dependents_of(links, target);
  std::set<int> members = deps;
  members.insert(target);

  // Longest support chain from the target (relaxation over a DAG; more rounds than nodes = cycle).
  std::map<int, int> level{{target, 0}};
  for (int d : deps) level[d] = 1;
  for (std::size_t round = 0;; ++round) {
    if (round > members.size() + 1) {
      throw std::logic_error("support_plan: the support links contain a cycle");
    }
    bool changed = false;
    for (const auto& l : links) {
      if (deps.count(l.supported) == 0 || members.count(l.supporter) == 0) continue;
      if (level[l.supported] < level[l.supporter] + 1) {
        level[l.supported] = level[l.supporter] + 1;
        changed = true;
      }
    }
    if (!changed) break;
  }

  for (int d : deps) {
    plan.dependents.push_back(d);
    plan.levels.push_back(level[d]);
    for (const auto& l : links) {
      if (l.supported == d && members.count(l.supporter) != 0 &&
          level[l.supporter] == level[d] - 1) {
        plan.tree.push_back({d, l.supporter, l.type});
      }
    }
  }
  std::sort(plan.tree.begin(), plan.tree.end(), [](const TreeEdge& a, const TreeEdge& b) {
    return a.child != b.child ? a.child < b.child : a.parent < b.parent;
  });

  std::set<int> visited{target};
  std::deque<int> queue{target};
  while (!queue.empty()) {
    const int n = queue.front();
    queue.pop_front();
    plan.level_order.push_back(n);
    std::vector<int> children;
    for (const auto& e : plan.tree) {
      if (e.parent == n) children.push_back(e.child);
    }
    std::sort(children.begin(), children.end());
    for (int c : children) {
      if (visited.insert(c).second) queue.push_back(c);
    }
  }

  for (auto it = plan.level_order.rbegin(); it != plan.level_order.rend(); ++it) {
    const bool contained = std::any_of(plan.tree.begin(), plan.tree.end(), [&](const TreeEdge& e) {
      return e.child == *it && e.type == SupportType::kContain;
    });
    if (!contained) plan.removal_order.push_back(*it);
  }
  return plan;
}

std::string check_removal_order(const std::vector<SupportLink>& links, int target,
                                const std::vector<int>& order) {
  std::set<int> remaining = dependents_of(links, target);
  remaining.insert(target);
  if (order.empty() || order.back() != target) return "the order does not end with the target";
  for (int o : order) {
    if (remaining.count(o) == 0) {
      return "object " + std::to_string(o) + " is not (or no longer) there to remove";
    }
    const std::set<int> carried = carried_with(links, o, remaining);
    for (const auto& l : links) {
      if (carried.count(l.supporter) != 0 && carried.count(l.supported) == 0 &&
          remaining.count(l.supported) != 0) {
        return "removing " + std::to_string(o) + " while " + std::to_string(l.supported) +
               " still rests on " + std::to_string(l.supporter);
      }
    }
    for (int c : carried) remaining.erase(c);
  }
  if (!remaining.empty()) {
    return "object " + std::to_string(*remaining.begin()) + " is never removed";
  }
  return {};
}

std::vector<int> simulate_removal(const std::vector<SupportLink>& links, int target,
                                  const std::vector<double>& top_z) {
  std::set<int> remaining = dependents_of(links, target);
  std::vector<int> order;
  auto is_content = [&](int o) {
    return std::any_of(links.begin(), links.end(), [&](const SupportLink& l) {
      return l.supported == o && l.type == SupportType::kContain &&
             (remaining.count(l.supporter) != 0 || l.supporter == target);
    });
  };
  while (!remaining.empty()) {
    int best = 0;
    for (int o : remaining) {
      if (is_content(o)) continue;
      const std::set<int> carried = carried_with(links, o, remaining);
      const bool free = std::none_of(links.begin(), links.end(), [&](const SupportLink& l) {
        return carried.count(l.supporter) != 0 && carried.count(l.supported) == 0 &&
               remaining.count(l.supported) != 0;
      });
      if (!free) continue;
      const double z = top_z.at(static_cast<std::size_t>(o));
      if (best == 0 || z > top_z.at(static_cast<std::size_t>(best))) best = o;
    }
    if (best == 0) {
      // Only contents of the target are left: they go with it.
      break;
    }
    order.push_back(best);
    for (int c : carried_with(links, best, remaining)) remaining.erase(c);
  }
  order.push_back(target);
  return order;
}

}  // namespace unstack::synth
