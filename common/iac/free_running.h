// Free-running over DDS (docs/architecture.md, "Free-running"): for robots
// that move at their own pace, the selector decides each step as soon as
// S(t) is in, on the newest values it has, and applies results as they come:
// each region's newest value wins, splits are applied in step order once
// their parent is a leaf of the replica, and each step's error goes to the
// policy once. DDS-free; drives a Decider made with lockstep = false.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <vector>

#include "common/iac/decider.h"
#include "common/iac/resume.h"
#include "common/iac/step_assembler.h"

namespace iac {

class FreeRunning final : public StepResults {
 public:
  // `resumed_at`: the step this selector resumed the run at (0: it started
  // it); results of earlier steps are history, applied without an error.
  FreeRunning(Decider& decider, std::uint64_t resumed_at);

  // Decides the next step in context `s`; progress_age() is then the
  // number of completed steps whose progress the decision did not see.
  const Decision& Decide(std::span<const float> s);
  std::uint64_t progress_age() const { return age_; }

  // Each refuses a result of a step not yet decided, or (a split) a second
  // one of its step.
  void AddSplit(const SplitEvent& s) override;
  void AddProgress(RegionId region, const ProgressRecord& r) override;
  void AddStats(RegionId region, StatsRecord r) override;
  // Applies the queued splits whose parent is a leaf, in step order; a split
  // the partition refuses goes to `refused`.
  void ApplySplits(std::vector<Refusal>& refused);

  // Whether the progress of step steps-1 is in (the run's last).
  bool Done(std::uint64_t steps) const { return newest_ && *newest_ + 1 >= steps; }
  std::uint64_t decisions() const { return decisions_; }
  double mean_age() const;
  std::uint64_t max_age() const { return age_max_; }

 private:
  void CheckDecided(std::uint64_t step) const;

  Decider& d_;
  std::uint64_t resumed_at_;
  std::map<std::uint64_t, SplitEvent> splits_;      // by step, not yet applied
  std::map<RegionId, std::uint64_t> value_step_;    // step of each region's value
  std::map<std::uint64_t, std::vector<float>> sm_;  // SM of steps awaiting their error
  std::optional<std::uint64_t> newest_;             // newest step whose progress is in
  std::uint64_t age_ = 0, age_sum_ = 0, age_max_ = 0, decisions_ = 0;
};

}  // namespace iac
