// iac::Shard, its membership half (docs/distribution.md, "Joining and
// leaving"): pauses, changes of the set of instances, and the start of an
// instance that joins.
#include <algorithm>
#include <iterator>
#include <stdexcept>
#include <string>

#include "common/iac/shard.h"

namespace iac {

std::uint64_t Shard::Pause() {
  const std::uint64_t p = std::max(next_step(), located_);
  pause_at_ = pause_at_ ? std::min(*pause_at_, p) : p;
  return *pause_at_;
}

void Shard::AddChange(const MemberChange& c) {
  if (c.epoch <= applied_.size()) {
    if (!(applied_[c.epoch - 1] == c)) {
      throw std::invalid_argument("membership change of epoch " + std::to_string(c.epoch) +
                                  " differs from the one applied");
    }
    return;
  }
  const auto [it, added] = changes_.emplace(c.epoch, c);
  if (!added && !(it->second == c)) {
    throw std::invalid_argument("membership change of epoch " + std::to_string(c.epoch) +
                                " differs from the one known");
  }
  pause_at_.reset();
}

void Shard::AddSplitsBefore(std::uint64_t step, std::uint64_t count) {
  splits_before_.emplace(step, count);
}

std::optional<std::uint64_t> Shard::SplitsBefore(std::uint64_t step) const {
  if (frontier_ < step || joining_) return std::nullopt;
  return static_cast<std::uint64_t>(std::distance(splits_.begin(), splits_.lower_bound(step)));
}

bool Shard::Members(const Exemplar& x) {
  if (left_) return false;
  if (pause_at_ && x.step >= *pause_at_) {
    Wait("the decision on a change of the predictor instances (paused before step " +
         std::to_string(*pause_at_) + ")");
    return false;
  }
  while (!changes_.empty()) {
    const MemberChange c = changes_.begin()->second;
    if (x.step < c.step) return true;
    if (c.epoch != applied_.size() + 1) {
      Wait("the membership change of epoch " + std::to_string(applied_.size() + 1));
      return false;
    }
    // Every step before the change learnt here, with its outcome known.
    if (next_step() < c.step || !Known(c.step)) return false;
    if (c.kind == MemberChange::Kind::kLeave && c.index == layout_.index) {
      AdoptPending();
      for (RegionId id : ownership_.LeavesOf(layout_.index, c.step)) {
        if (learner_.Holds(id)) continue;
        Wait("region " + std::to_string(id) + " from its owners " + OwnersText(id) +
             ", to hand it over before leaving");
        return false;
      }
    }
    changes_.erase(changes_.begin());
    ApplyChange(c);
    if (left_) return false;
  }
  return true;
}

void Shard::ApplyChange(const MemberChange& c) {
  if (c.kind == MemberChange::Kind::kJoin) {
    ownership_.Join(c.index, c.step);
  } else {
    const auto moved = ownership_.Leave(c.index, c.step);
    if (c.index == layout_.index) {
      for (const auto& [id, owners] : moved) {
        departing_.push_back(Handover{c.step, owners, learner_.Release(id)});
      }
      left_ = true;
    }
  }
  applied_.push_back(c);
  AdoptPending();
}

bool Shard::Joined() {
  const auto own = std::find_if(changes_.begin(), changes_.end(), [&](const auto& e) {
    return e.second.kind == MemberChange::Kind::kJoin && e.second.index == layout_.index;
  });
  if (own == changes_.end()) {
    Wait("the decision on its own join");
    return false;
  }
  const MemberChange join = own->second;
  for (std::uint32_t e = 1; e < join.epoch; ++e) {
    if (changes_.count(e)) continue;
    Wait("the membership change of epoch " + std::to_string(e));
    return false;
  }
  const auto k = splits_before_.find(join.step);
  const auto known =
      static_cast<std::uint64_t>(std::distance(splits_.begin(), splits_.lower_bound(join.step)));
  if (k == splits_before_.end() || known < k->second) {
    Wait("the splits before step " + std::to_string(join.step) + " (" + std::to_string(known) +
         (k == splits_before_.end() ? "" : " of " + std::to_string(k->second)) + " known)");
    return false;
  }
  if (!queue_.empty() && queue_.front().step > join.step) {
    throw std::logic_error("a joiner without the transition of step " + std::to_string(join.step));
  }
  // The set of instances as it was made, then this one in it.
  while (!changes_.empty() && changes_.begin()->first <= join.epoch) {
    ApplyChange(changes_.begin()->second);
    changes_.erase(changes_.begin());
  }
  while (!queue_.empty() && queue_.front().step < join.step) queue_.pop_front();
  located_ = join.step;
  sized_from_ = join.step;
  // Past its step when it was given every outcome from step 0 on (a restart
  // from the recording).
  frontier_ = std::max(frontier_, join.step);
  outcomes_.erase(outcomes_.begin(), outcomes_.lower_bound(join.step));
  MoveFrontier();
  joining_ = false;
  return true;
}

}  // namespace iac
