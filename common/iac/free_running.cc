#include "common/iac/free_running.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace iac {

FreeRunning::FreeRunning(Decider& decider, std::uint64_t resumed_at)
    : d_(decider), resumed_at_(resumed_at) {}

const Decision& FreeRunning::Decide(std::span<const float> s) {
  const std::uint64_t t = d_.next_step();
  const Decision& decision = d_.Decide(t, s);
  age_ = newest_ ? t - 1 - *newest_ : t;
  age_sum_ += age_;
  age_max_ = std::max(age_max_, age_);
  ++decisions_;
  sm_.emplace(t, std::vector<float>(d_.sm().begin(), d_.sm().end()));
  return decision;
}

double FreeRunning::mean_age() const {
  return decisions_ ? static_cast<double>(age_sum_) / static_cast<double>(decisions_) : 0.0;
}

void FreeRunning::CheckDecided(std::uint64_t step) const {
  if (step >= d_.next_step()) {
    throw std::invalid_argument("a step not yet decided (next: " + std::to_string(d_.next_step()) +
                                ")");
  }
}

void FreeRunning::AddSplit(const SplitEvent& s) {
  CheckDecided(s.step);
  if (splits_.count(s.step)) throw std::invalid_argument("a second split in one step");
  splits_.emplace(s.step, s);
}

void FreeRunning::AddProgress(RegionId region, const ProgressRecord& r) {
  CheckDecided(r.step);
  auto& at = value_step_[region];
  if (r.step >= at) {
    at = r.step;
    SetProgress(d_.mutable_table().Mutable(region), r.value);
  }
  if (region != r.step_region) return;
  const auto sm = sm_.find(r.step);
  if (sm != sm_.end()) {
    d_.policy().Observe(sm->second, r.step_error);
    sm_.erase(sm);
  } else if (r.step >= resumed_at_) {
    return;  // a step this selector did not decide and that is not history
  }
  if (!newest_ || r.step > *newest_) newest_ = r.step;
}

void FreeRunning::AddStats(RegionId region, StatsRecord r) {
  CheckDecided(r.step);
  d_.mutable_table().Mutable(region).mean_outcome = std::move(r.mean_outcome);
}

void FreeRunning::ApplySplits(std::vector<Refusal>& refused) {
  Partition& p = d_.mutable_partition();
  for (auto it = splits_.begin(); it != splits_.end();) {
    const SplitEvent& s = it->second;
    if (!p.Contains(s.parent) || !p.IsLeaf(s.parent)) return;
    try {
      p.Apply(s);
    } catch (const std::invalid_argument& e) {
      refused.push_back({Refusal::kSplit, s.step, e.what()});
    }
    it = splits_.erase(it);
  }
}

}  // namespace iac
