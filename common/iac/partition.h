// The partition of SM space into regions (paper §4.3): a binary tree of cuts
// whose leaves are the regions. It holds no exemplars, so that an action
// selector can replicate it from split events alone (docs/architecture.md).
#pragma once

#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

namespace iac {

using RegionId = std::uint32_t;

// One application of criterion C2: region `parent` is cut on SM dimension
// `dim` at `cut`; exemplars with SM[dim] < cut go to `left`, the others to
// `right`.
struct SplitEvent {
  std::uint64_t step = 0;
  RegionId parent = 0;
  RegionId left = 0;
  RegionId right = 0;
  std::uint32_t dim = 0;
  double cut = 0.0;
  std::uint32_t left_count = 0;
  std::uint32_t right_count = 0;
  bool operator==(const SplitEvent&) const = default;
};

// One test on the path from the root to a region: SM[dim] < cut if `below`.
struct CutTest {
  std::uint32_t dim = 0;
  double cut = 0.0;
  bool below = true;
  bool operator==(const CutTest&) const = default;
};

class Partition {
 public:
  // A partition with the single root region `root` (paper's R1).
  explicit Partition(RegionId root = 0);

  // The leaf region covering `sm`: a walk of comparisons from the root.
  RegionId Locate(std::span<const float> sm) const {
    std::int32_t n = 0;
    while (nodes_[static_cast<std::size_t>(n)].left >= 0) {
      const Node& node = nodes_[static_cast<std::size_t>(n)];
      n = static_cast<double>(sm[node.dim]) < node.cut ? node.left : node.right;
    }
    return nodes_[static_cast<std::size_t>(n)].id;
  }

  // Applies a split. Throws std::invalid_argument if the parent is unknown or
  // not a leaf, or a child id is already in use; the partition is then
  // unchanged.
  void Apply(const SplitEvent& split);

  bool Contains(RegionId id) const { return index_.count(id) != 0; }
  bool IsLeaf(RegionId id) const;
  // The cut tests from the root down to `id` (the region's cut history).
  std::vector<CutTest> History(RegionId id) const;
  // The parent of `id`, or `id` itself for the root.
  RegionId Parent(RegionId id) const;
  std::size_t depth(RegionId id) const { return History(id).size(); }

  RegionId root() const { return nodes_[0].id; }
  std::size_t region_count() const { return nodes_.size(); }
  std::size_t leaf_count() const { return (nodes_.size() + 1) / 2; }
  // Every split applied, in order.
  const std::vector<SplitEvent>& splits() const { return splits_; }
  // Bytes held by the tree's nodes and index.
  std::size_t MemoryBytes() const;

 private:
  struct Node {
    std::int32_t left = -1;  // node index; -1 for a leaf
    std::int32_t right = -1;
    std::int32_t parent = -1;
    std::uint32_t dim = 0;
    double cut = 0.0;
    RegionId id = 0;
  };
  std::size_t IndexOf(RegionId id) const;

  std::vector<Node> nodes_;
  std::unordered_map<RegionId, std::int32_t> index_;
  std::vector<SplitEvent> splits_;
};

}  // namespace iac
