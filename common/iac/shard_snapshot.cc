// iac::Shard, its snapshot half (docs/distribution.md, "Snapshots"): a
// single instance's state before a step, saved and loaded.
#include <set>
#include <stdexcept>
#include <string>

#include "common/iac/shard.h"

namespace iac {

bool Shard::Snapshottable() const {
  return layout_.count == 1 && !joining_ && !left_ && applied_.empty() && queue_.empty() &&
         frontier_ == queued_ && outcomes_.empty() && pending_.empty();
}

Shard::Snapshot Shard::Save() const {
  if (!Snapshottable()) {
    throw std::logic_error("a snapshot of predictor " + std::to_string(layout_.index) + " of " +
                           std::to_string(layout_.count) + " before step " +
                           std::to_string(next_step()) + ": its state depends on later steps");
  }
  Snapshot s;
  s.step = queued_;
  s.learner = learner_.Save();
  for (const SplitEvent& e : s.learner.splits) {
    const KnownSplit& k = splits_.at(e.step);
    s.left_owners.push_back(k.left);
    s.right_owners.push_back(k.right);
  }
  return s;
}

namespace {

// The splits of a single predictor's snapshot: ids in turn, ascending steps
// before the snapshot's, a tree whose every leaf is held. Throws
// std::invalid_argument naming the first that is not so.
void CheckSplits(const Shard::Snapshot& s) {
  const std::size_t n = s.learner.splits.size();
  if (s.left_owners.size() != n || s.right_owners.size() != n) {
    throw std::invalid_argument("owners of " + std::to_string(s.left_owners.size()) + " and " +
                                std::to_string(s.right_owners.size()) + " splits, for " +
                                std::to_string(n) + " splits");
  }
  Partition tree;
  std::set<RegionId> leaves{0};
  for (std::size_t i = 0; i < n; ++i) {
    const SplitEvent& e = s.learner.splits[i];
    const std::string what = "split of step " + std::to_string(e.step);
    const auto next = static_cast<RegionId>(1 + 2 * i);
    if (e.left != next || e.right != next + 1) {
      throw std::invalid_argument(what + " makes regions " + std::to_string(e.left) + " and " +
                                  std::to_string(e.right) + ", split " + std::to_string(i + 1) +
                                  " of a run makes " + std::to_string(next) + " and " +
                                  std::to_string(next + 1));
    }
    if ((i > 0 && e.step <= s.learner.splits[i - 1].step) || e.step >= s.step) {
      throw std::invalid_argument(what + ": not after the split before it, or not before step " +
                                  std::to_string(s.step));
    }
    if (s.left_owners[i] != Owners{1} || s.right_owners[i] != Owners{1}) {
      throw std::invalid_argument(what + ": owners " + Text(s.left_owners[i]) + " and " +
                                  Text(s.right_owners[i]) + ", a single predictor's are {1}");
    }
    tree.Apply(e);  // throws for a parent that is no leaf
    leaves.erase(e.parent);
    leaves.insert({e.left, e.right});
  }
  for (const Learner::RegionState& r : s.learner.held) leaves.erase(r.region);
  if (!leaves.empty()) {
    throw std::invalid_argument("region " + std::to_string(*leaves.begin()) +
                                " is a leaf of the tree, but the snapshot does not hold it");
  }
}

}  // namespace

void Shard::Load(Snapshot s) {
  if (layout_.count != 1 || joining_) {
    throw std::invalid_argument(
        "a snapshot is loaded by a single predictor only, not by instance " +
        std::to_string(layout_.index) + " of " + std::to_string(layout_.count));
  }
  if (queued_ != 0 || !splits_.empty()) {
    throw std::logic_error("a snapshot is loaded by a new shard only");
  }
  CheckSplits(s);
  const std::size_t n = s.learner.splits.size();
  Ownership ownership(layout_.count, layout_.replicas);
  for (std::size_t i = 0; i < n; ++i) {
    ownership.Apply(s.learner.splits[i], s.left_owners[i], s.right_owners[i]);
  }
  std::vector<SplitEvent> splits = s.learner.splits;
  learner_.Load(std::move(s.learner));  // throws, with nothing changed, for what does not fit
  ownership_ = std::move(ownership);
  for (std::size_t i = 0; i < n; ++i) {
    splits_.emplace(splits[i].step, KnownSplit{splits[i], s.left_owners[i], s.right_owners[i]});
  }
  queued_ = frontier_ = located_ = s.step;
}

}  // namespace iac
