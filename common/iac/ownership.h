// Who keeps each region of a sharded learner (docs/distribution.md), and
// the set of predictor instances over a run: those it starts with, those
// that join, those that leave. DDS-free; iac::Shard keeps one.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/iac/partition.h"

namespace iac {

// Instance indices (1-based), ascending, distinct.
using Owners = std::vector<std::uint32_t>;

// The highest instance index of a run (deploy/iac-stack's limit too).
inline constexpr std::uint32_t kMaxInstances = 64;

class Ownership {
 public:
  // The members are instances 1 … count; the root (region 0) is kept by
  // instances 1 … replicas.
  Ownership(std::uint32_t count, std::uint32_t replicas);

  // The owners of region `id` (empty for an unknown id).
  const Owners& of(RegionId id) const;
  bool Keeps(RegionId id, std::uint32_t index) const;
  // The step of the split that made region `id` (0 for the root or an unknown id).
  std::uint64_t made(RegionId id) const { return id < regions_.size() ? regions_[id].made : 0; }
  // The instances that take part now, ascending.
  const Owners& members() const { return members_; }
  std::uint32_t replicas() const { return replicas_; }

  // The owners a split of `split.parent` gives its children: the left child
  // keeps the parent's owners, the right one goes to the `replicas` members
  // that keep the fewest exemplars (ties: the lower index). A leaf's
  // exemplars are its split's child count plus the steps counted in it
  // (Count) before `split.step` since it was made or since the last join,
  // whichever is later: figures every instance knows exactly, whatever
  // order it hears of the splits in. The splitter's rule; others apply its
  // answer. Every split before `split.step` must have been recorded, every
  // step before it counted, and every change of the members before it
  // applied.
  std::pair<Owners, Owners> Assign(const SplitEvent& split) const;
  // Counts the exemplar of `step` in `region`, its outcome. Steps are
  // counted in order, each once, from step 0 or from the join of an
  // instance that joins; the count of each is kept until Forget.
  void Count(std::uint64_t step, RegionId region);
  // Drops what Count kept of the steps below `below` (no split, join or
  // Weights before `below` is asked for any more).
  void Forget(std::uint64_t below);
  // Exemplars kept by each instance (index 1 first, kMaxInstances of
  // them), counted as Assign does, in the leaves of the tree before step
  // `before` (at or above what Forget dropped).
  std::vector<std::uint64_t> Weights(std::uint64_t before) const;
  // Records a split and its children's owners. Throws std::invalid_argument
  // for owners that are not `replicas` distinct, ascending indices in
  // [1, kMaxInstances].
  void Apply(const SplitEvent& split, const Owners& left, const Owners& right);
  // Exemplars kept by each instance (index 1 first, kMaxInstances of
  // them), a leaf's counted as it was made (its split's child count: an
  // instance that joins knows no more of the past), in the leaves of the
  // tree just before step `before`.
  std::vector<std::uint64_t> Loads(std::uint64_t before) const;
  std::size_t regions() const { return regions_.size(); }

  // `index` becomes a member before step `at`: the assignment counts it
  // from now on, and the steps of every leaf are counted again from `at`.
  // Throws std::invalid_argument for a member or an index out of range.
  void Join(std::uint32_t index, std::uint64_t at);
  // `index` leaves before step `at`: each leaf of the tree then (ascending
  // ids) that it keeps goes, in its place, to the member not among the
  // leaf's owners that keeps the fewest exemplars (ties: the lower index).
  // Returns the leaves moved with their new owners. Every split before `at`
  // must have been recorded. Throws std::invalid_argument for a non-member,
  // or when fewer than `replicas` members would be left.
  std::vector<std::pair<RegionId, Owners>> Leave(std::uint32_t index, std::uint64_t at);
  // The leaves of the tree just before step `at` that `index` keeps.
  std::vector<RegionId> LeavesOf(std::uint32_t index, std::uint64_t at) const;

 private:
  struct Region {
    Owners owners;
    std::uint64_t made = 0;              // the step of the split that made it (root: 0)
    std::uint64_t count = 0;             // its exemplars then
    std::optional<std::uint64_t> split;  // the step of its own split
    std::uint64_t grown = 0;             // steps counted in it since made (or the last join)
  };
  void Check(const Owners& o, RegionId id) const;
  // Whether region `id` is a leaf of the tree just before step `at`.
  bool LeafAt(RegionId id, std::uint64_t at) const;
  // The member not in `except` that keeps the fewest of `load` (ties: the lower index).
  std::uint32_t Lightest(const std::vector<std::uint64_t>& load, const Owners& except) const;

  std::uint32_t replicas_;
  Owners members_;
  std::vector<Region> regions_;                             // by region id
  std::deque<std::pair<std::uint64_t, RegionId>> counted_;  // Count's steps, not forgotten
};

// "{1,3}".
std::string Text(const Owners& o);
bool Contains(const Owners& o, std::uint32_t index);

}  // namespace iac
