#include "unstack/support/order.hpp"

#include <algorithm>
#include <deque>
#include <stdexcept>
#include <string>
#include <utility>

namespace unstack::support {

namespace {

std::string describe_cycle(const std::vector<RegionId>& cycle) {
  std::string s = "support cycle among regions ";
  for (std::size_t i = 0; i < cycle.size(); ++i) {
    if (i > 0) s += " -> ";
    s += std::to_string(cycle[i]);
  }
  return s;
}

bool by_pair(const SupportRelation& a, const SupportRelation& b) {
  return std::pair(a.supporter, a.supported) < std::pair(b.supporter, b.supported);
}

/// The relations of type != kNone, checked against the contract of plan_support_order().
std::vector<SupportRelation> checked_supports(std::size_t region_count,
                                              std::span<const SupportRelation> relations,
                                              bool reject_self_and_duplicates) {
  std::vector<SupportRelation> supports;
  for (const SupportRelation& r : relations) {
    if (r.supporter >= region_count || r.supported >= region_count) {
      throw std::invalid_argument("support relation names region " +
                                  std::to_string(std::max(r.supporter, r.supported)) + " of " +
                                  std::to_string(region_count));
    }
    if (r.type == SupportType::kNone) continue;
    if (reject_self_and_duplicates && r.supporter == r.supported) {
      throw std::invalid_argument("support relation: region " + std::to_string(r.supporter) +
                                  " supports itself");
    }
    supports.push_back(r);
  }
  std::sort(supports.begin(), supports.end(), by_pair);
  if (reject_self_and_duplicates) {
    const auto dup = std::adjacent_find(
        supports.begin(), supports.end(), [](const SupportRelation& a, const SupportRelation& b) {
          return a.supporter == b.supporter && a.supported == b.supported;
        });
    if (dup != supports.end()) {
      throw std::invalid_argument("support relation (" + std::to_string(dup->supporter) + ", " +
                                  std::to_string(dup->supported) + ") given twice");
    }
  }
  return supports;
}

/// Supported objects of each region, in index order (supports must be sorted by pair).
std::vector<std::vector<RegionId>> successors(std::size_t region_count,
                                              const std::vector<SupportRelation>& supports) {
  std::vector<std::vector<RegionId>> out(region_count);
  for (const SupportRelation& r : supports) out[r.supporter].push_back(r.supported);
  return out;
}

/// Iterative depth-first search for a cycle, starting from each of `starts` in turn.
std::optional<std::vector<RegionId>> find_cycle(const std::vector<std::vector<RegionId>>& out,
                                                const std::vector<RegionId>& starts) {
  enum class Colour { kWhite, kGrey, kBlack };
  std::vector<Colour> colour(out.size(), Colour::kWhite);
  for (const RegionId start : starts) {
    if (colour[start] != Colour::kWhite) continue;
    // (node, index of the next successor to visit); the stack is the current path.
    std::vector<std::pair<RegionId, std::size_t>> stack{{start, 0}};
    colour[start] = Colour::kGrey;
    while (!stack.empty()) {
      auto& [node, next] = stack.back();
      if (next == out[node].size()) {
        colour[node] = Colour::kBlack;
        stack.pop_back();
        continue;
      }
      const RegionId succ = out[node][next++];
      if (colour[succ] == Colour::kGrey) {
        std::vector<RegionId> cycle;
        auto it = std::find_if(stack.begin(), stack.end(),
                               [succ](const auto& entry) { return entry.first == succ; });
        for (; it != stack.end(); ++it) cycle.push_back(it->first);
        cycle.push_back(succ);
        return cycle;
      }
      if (colour[succ] == Colour::kWhite) {
        colour[succ] = Colour::kGrey;
        stack.emplace_back(succ, 0);
      }
    }
  }
  return std::nullopt;
}

void insert_sorted(std::vector<RegionId>& v, RegionId id) {
  v.insert(std::upper_bound(v.begin(), v.end(), id), id);
}

bool contains(const std::vector<RegionId>& v, RegionId id) {
  return std::find(v.begin(), v.end(), id) != v.end();
}

/// Replays removals on a tree: what leaves with each, what it frees, what is left unsupported.
class Replay {
 public:
  Replay(const SupportTree& tree, const StabilityModel& stability)
      : tree_(tree), stability_(stability) {
    std::size_t size = tree.root + 1;
    for (const TreeNode& node : tree.nodes) size = std::max(size, node.id + 1);
    present_.assign(size, false);
    carried_.assign(size, false);
    in_tree_.assign(size, false);
    supporters_.resize(size);
    supported_.resize(size);
    content_.resize(size);
    for (const TreeNode& node : tree.nodes) {
      present_[node.id] = true;
      in_tree_[node.id] = true;
      carried_[node.id] = node.carried();
    }
    for (const auto* list : {&tree.edges, &tree.pruned}) {
      for (const SupportRelation& r : *list) {
        insert_sorted(supporters_[r.supported], r.supporter);
        insert_sorted(supported_[r.supporter], r.supported);
      }
    }
    // Content: what lies inside a node, following kept containment edges transitively.
    std::vector<std::vector<RegionId>> inside(size);
    for (const SupportRelation& r : tree.edges) {
      if (r.type == SupportType::kContain) inside[r.supporter].push_back(r.supported);
    }
    for (const TreeNode& node : tree.nodes) {
      std::vector<RegionId> todo{node.id};
      while (!todo.empty()) {
        const RegionId at = todo.back();
        todo.pop_back();
        for (const RegionId c : inside[at]) {
          if (!contains(content_[node.id], c)) {
            insert_sorted(content_[node.id], c);
            todo.push_back(c);
          }
        }
      }
    }
    free_ = current_free();
  }

  /// The objects still to be removed (present, not carried) with nothing on them, index order.
  [[nodiscard]] const std::vector<RegionId>& free_now() const { return free_; }

  [[nodiscard]] PlanStep remove(RegionId id) {
    if (id >= present_.size() || !in_tree_[id]) {
      throw std::invalid_argument("removal order names region " + std::to_string(id) +
                                  ", which is not in the tree of support");
    }
    if (!present_[id]) {
      throw std::invalid_argument("removal order names region " + std::to_string(id) +
                                  " after it was removed or carried away");
    }
    PlanStep step;
    step.removed = id;
    present_[id] = false;
    for (const RegionId c : content_[id]) {
      if (present_[c]) {
        present_[c] = false;
        step.carries.push_back(c);
      }
    }
    std::vector<RegionId> now_free = current_free();
    std::set_difference(now_free.begin(), now_free.end(), free_.begin(), free_.end(),
                        std::back_inserter(step.frees));
    free_ = std::move(now_free);

    std::vector<RegionId> remaining;
    for (const TreeNode& node : tree_.nodes) {
      if (!present_[node.id] || node.id == tree_.root) continue;
      remaining.clear();
      for (const RegionId s : supporters_[node.id]) {
        if (present_[s]) remaining.push_back(s);
      }
      if (!stability_.is_supported(node.id, remaining)) insert_sorted(step.unsupported, node.id);
    }
    return step;
  }

 private:
  [[nodiscard]] bool is_free(RegionId y) const {
    const auto loaded = [&](RegionId holder) {
      for (const RegionId c : supported_[holder]) {
        if (present_[c] && c != y && !contains(content_[y], c)) return true;
      }
      return false;
    };
    if (loaded(y)) return false;
    for (const RegionId c : content_[y]) {
      if (present_[c] && loaded(c)) return false;
    }
    return true;
  }

  [[nodiscard]] std::vector<RegionId> current_free() const {
    std::vector<RegionId> result;
    for (RegionId id = 0; id < present_.size(); ++id) {
      if (present_[id] && !carried_[id] && is_free(id)) result.push_back(id);
    }
    return result;
  }

  const SupportTree& tree_;
  const StabilityModel& stability_;
  std::vector<bool> present_;
  std::vector<bool> carried_;
  std::vector<bool> in_tree_;
  std::vector<std::vector<RegionId>> supporters_;  ///< all tree relations, kept and pruned
  std::vector<std::vector<RegionId>> supported_;
  std::vector<std::vector<RegionId>> content_;
  std::vector<RegionId> free_;
};

}  // namespace

SupportCycleError::SupportCycleError(std::vector<RegionId> cycle)
    : Error(describe_cycle(cycle)), cycle_(std::move(cycle)) {}

std::optional<std::vector<RegionId>> find_support_cycle(
    std::size_t region_count, std::span<const SupportRelation> relations) {
  const std::vector<SupportRelation> supports = checked_supports(region_count, relations, false);
  for (const SupportRelation& r : supports) {
    if (r.supporter == r.supported) return std::vector<RegionId>{r.supporter, r.supporter};
  }
  std::vector<RegionId> starts(region_count);
  for (RegionId id = 0; id < region_count; ++id) starts[id] = id;
  return find_cycle(successors(region_count, supports), starts);
}

const TreeNode* SupportTree::find(RegionId id) const noexcept {
  for (const TreeNode& node : nodes) {
    if (node.id == id) return &node;
  }
  return nullptr;
}

bool TopologicalStability::is_supported(RegionId /*object*/,
                                        std::span<const RegionId> remaining_supporters) const {
  return !remaining_supporters.empty();
}

bool SupportPlan::stable() const noexcept {
  return std::all_of(steps.begin(), steps.end(),
                     [](const PlanStep& step) { return step.unsupported.empty(); });
}

SupportPlan plan_support_order(std::size_t region_count, RegionId target,
                               std::span<const SupportRelation> relations,
                               const StabilityModel& stability) {
  if (target >= region_count) {
    throw std::invalid_argument("support order: target " + std::to_string(target) +
                                " is not one of the " + std::to_string(region_count) + " regions");
  }
  const std::vector<SupportRelation> supports = checked_supports(region_count, relations, true);
  const std::vector<std::vector<RegionId>> out = successors(region_count, supports);

  // What rests on the target, directly or through others.
  std::vector<bool> above(region_count, false);
  above[target] = true;
  std::vector<RegionId> todo{target};
  while (!todo.empty()) {
    const RegionId at = todo.back();
    todo.pop_back();
    for (const RegionId succ : out[at]) {
      if (!above[succ]) {
        above[succ] = true;
        todo.push_back(succ);
      }
    }
  }
  if (auto cycle = find_cycle(out, {target})) throw SupportCycleError(std::move(*cycle));

  std::vector<SupportRelation> tree_relations;
  for (const SupportRelation& r : supports) {
    if (above[r.supporter]) tree_relations.push_back(r);
  }

  // Levels: the longest support path from the target (Kahn's order; acyclic by now).
  std::vector<std::size_t> in_degree(region_count, 0);
  for (const SupportRelation& r : tree_relations) ++in_degree[r.supported];
  std::vector<std::size_t> level(region_count, 0);
  std::deque<RegionId> ready{target};
  while (!ready.empty()) {
    const RegionId at = ready.front();
    ready.pop_front();
    for (const RegionId succ : out[at]) {
      level[succ] = std::max(level[succ], level[at] + 1);
      if (--in_degree[succ] == 0) ready.push_back(succ);
    }
  }

  SupportPlan plan;
  SupportTree& tree = plan.tree;
  tree.root = target;
  std::vector<std::vector<RegionId>> kept_children(region_count);
  std::vector<std::vector<RegionId>> kept_parents(region_count);
  std::vector<std::vector<RegionId>> containers(region_count);
  for (const SupportRelation& r : tree_relations) {
    if (level[r.supporter] + 1 == level[r.supported]) {
      tree.edges.push_back(r);
      kept_children[r.supporter].push_back(r.supported);
      kept_parents[r.supported].push_back(r.supporter);
      if (r.type == SupportType::kContain) containers[r.supported].push_back(r.supporter);
    } else {
      tree.pruned.push_back(r);
    }
  }
  for (auto& list : kept_parents) std::sort(list.begin(), list.end());
  for (auto& list : containers) std::sort(list.begin(), list.end());

  // Breadth-first over the kept edges, children in index order (they are sorted by construction).
  std::vector<bool> visited(region_count, false);
  std::deque<RegionId> queue{target};
  visited[target] = true;
  while (!queue.empty()) {
    const RegionId at = queue.front();
    queue.pop_front();
    tree.nodes.push_back(
        TreeNode{at, level[at], kept_parents[at], kept_children[at], containers[at]});
    for (const RegionId child : kept_children[at]) {
      if (!visited[child]) {
        visited[child] = true;
        queue.push_back(child);
      }
    }
  }

  for (auto it = tree.nodes.rbegin(); it != tree.nodes.rend(); ++it) {
    if (!it->carried()) plan.order.push_back(it->id);
  }

  Replay replay(tree, stability);
  plan.initially_free = replay.free_now();
  for (const RegionId id : plan.order) plan.steps.push_back(replay.remove(id));
  return plan;
}

SupportPlan plan_support_order(std::size_t region_count, RegionId target,
                               std::span<const SupportRelation> relations) {
  return plan_support_order(region_count, target, relations, TopologicalStability{});
}

std::vector<std::vector<RegionId>> check_removal_order(const SupportTree& tree,
                                                       std::span<const RegionId> order,
                                                       const StabilityModel& stability) {
  Replay replay(tree, stability);
  std::vector<std::vector<RegionId>> result;
  result.reserve(order.size());
  for (const RegionId id : order) result.push_back(replay.remove(id).unsupported);
  return result;
}

}  // namespace unstack::support
