// iac::Shard, its snapshot half (docs/distribution.md, "Snapshots"): a
// single instance's state before a step, saved and loaded.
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

void Shard::Load(Snapshot s) {
  if (layout_.count != 1 || joining_) {
    throw std::invalid_argument(
        "a snapshot is loaded by a single predictor only, not by instance " +
        std::to_string(layout_.index) + " of " + std::to_string(layout_.count));
  }
  if (queued_ != 0 || !splits_.empty()) {
    throw std::logic_error("a snapshot is loaded by a new shard only");
  }
  const std::size_t n = s.learner.splits.size();
  if (s.left_owners.size() != n || s.right_owners.size() != n) {
    throw std::invalid_argument("owners of " + std::to_string(s.left_owners.size()) + " and " +
                                std::to_string(s.right_owners.size()) + " splits, for " +
                                std::to_string(n) + " splits");
  }
  std::optional<std::uint64_t> before;
  for (const SplitEvent& e : s.learner.splits) {
    if ((before && e.step <= *before) || e.step >= s.step) {
      throw std::invalid_argument("split of step " + std::to_string(e.step) +
                                  " in a snapshot before step " + std::to_string(s.step) +
                                  (before ? ", after one of step " + std::to_string(*before) : ""));
    }
    before = e.step;
  }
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
