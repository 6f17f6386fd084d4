#include "common/iac/partition.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace iac {

Partition::Partition(RegionId root) {
  nodes_.push_back(Node{.id = root});
  index_.emplace(root, 0);
}

std::size_t Partition::IndexOf(RegionId id) const {
  auto it = index_.find(id);
  if (it == index_.end()) throw std::invalid_argument("unknown region " + std::to_string(id));
  return static_cast<std::size_t>(it->second);
}

bool Partition::IsLeaf(RegionId id) const { return nodes_[IndexOf(id)].left < 0; }

RegionId Partition::Parent(RegionId id) const {
  const Node& n = nodes_[IndexOf(id)];
  return n.parent < 0 ? id : nodes_[static_cast<std::size_t>(n.parent)].id;
}

void Partition::Apply(const SplitEvent& split) {
  auto it = index_.find(split.parent);
  if (it == index_.end()) {
    throw std::invalid_argument("split of unknown region " + std::to_string(split.parent));
  }
  if (nodes_[static_cast<std::size_t>(it->second)].left >= 0) {
    throw std::invalid_argument("split of region " + std::to_string(split.parent) +
                                ", which is already split");
  }
  if (split.left == split.right || Contains(split.left) || Contains(split.right)) {
    throw std::invalid_argument("split of region " + std::to_string(split.parent) +
                                " names child ids already in use (" + std::to_string(split.left) +
                                ", " + std::to_string(split.right) + ")");
  }
  if (!std::isfinite(split.cut)) {
    throw std::invalid_argument("split of region " + std::to_string(split.parent) +
                                " has a non-finite cut value");
  }
  const auto p = it->second;
  const auto l = static_cast<std::int32_t>(nodes_.size());
  nodes_.push_back(Node{.parent = p, .id = split.left});
  nodes_.push_back(Node{.parent = p, .id = split.right});
  Node& parent = nodes_[static_cast<std::size_t>(p)];
  parent.left = l;
  parent.right = l + 1;
  parent.dim = split.dim;
  parent.cut = split.cut;
  index_.emplace(split.left, l);
  index_.emplace(split.right, l + 1);
  splits_.push_back(split);
}

std::vector<CutTest> Partition::History(RegionId id) const {
  std::vector<CutTest> out;
  auto n = static_cast<std::int32_t>(IndexOf(id));
  while (nodes_[static_cast<std::size_t>(n)].parent >= 0) {
    const std::int32_t p = nodes_[static_cast<std::size_t>(n)].parent;
    const Node& pn = nodes_[static_cast<std::size_t>(p)];
    out.push_back(CutTest{.dim = pn.dim, .cut = pn.cut, .below = pn.left == n});
    n = p;
  }
  std::reverse(out.begin(), out.end());
  return out;
}

std::size_t Partition::MemoryBytes() const {
  return nodes_.capacity() * sizeof(Node) + splits_.capacity() * sizeof(SplitEvent) +
         index_.size() * (sizeof(RegionId) + sizeof(std::int32_t) + 2 * sizeof(void*)) +
         index_.bucket_count() * sizeof(void*);
}

}  // namespace iac
