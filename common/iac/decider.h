// The selector's side of the step protocol (docs/architecture.md, "The step
// protocol"): the policy, with a replica of the region partition and of the
// regions' values built only from StepOutcomes. The in-process runner and the
// selector service both drive it, so the order in which a step's results
// reach the policy is written once: decide M(t), then apply step t's outcome
// (the region's value, the split, the children's values, the policy's
// Observe), then decide M(t+1).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "common/iac/partition.h"
#include "common/iac/policy.h"
#include "common/iac/progress.h"
#include "common/iac/step.h"

namespace iac {

// Where a resumed Decider continues a run: step k is the next to decide.
struct ResumePoint {
  std::uint64_t step = 0;                    // k
  std::uint64_t policy_draws = 0;            // the generator's draws once M(k-1) was chosen
  std::vector<std::uint64_t> policy_visits;  // Policy::Visits() once M(k-1) was chosen
  std::vector<SplitEvent> splits;            // every split of steps < k, in step order
  std::vector<RegionUpdate> values;          // the latest value of every leaf region
};

class Decider {
 public:
  // The policy draws from Rng(seed, 2), as the runner seeds it. The table
  // starts with the root's value: zero progress, zero mean outcome.
  // Free-running (`lockstep` false), a decision does not wait for the
  // outcome of the one before: Decide moves to the next step at once, and
  // the results are applied by FreeRunning (free_running.h), not Apply.
  Decider(const PolicyParams& policy, const ProgressParams& progress, const WorldSpec& spec,
          std::uint64_t seed, bool lockstep = true);

  // Chooses M(step) in context S(step) and remembers SM(step). `step` must
  // be next_step() and (lockstep) no step may be in flight; throws
  // std::logic_error otherwise, std::invalid_argument on a bad S.
  const Decision& Decide(std::uint64_t step, std::span<const float> s);

  // Applies the outcome of the step in flight, in the order of
  // Learner::Learn, then tells the policy the step's error. Throws
  // std::invalid_argument, changing nothing, unless `o` is a complete
  // outcome of that step: its step, the decided region, one update (or,
  // after a split of that region, three: it and both new children).
  void Apply(const StepOutcome& o);

  // Continues a run at `p.step` (a fresh Decider only): the partition from
  // the splits, the table from the values, the generator and the policy's
  // visits where they were. Throws std::invalid_argument if the history is
  // inconsistent (a split of a region that is not a leaf, a value of a
  // region that is not one), std::runtime_error for GLOBAL_PROGRESS, whose
  // memory of recent errors is on no topic, and for Q_LEARNING, whose
  // action values are on none either.
  void Resume(const ResumePoint& p);

  const Partition& partition() const { return partition_; }
  const ProgressTable& table() const { return table_; }
  ProgressTable& mutable_table() { return table_; }
  Partition& mutable_partition() { return partition_; }
  Policy& policy() { return policy_; }
  const Policy& policy() const { return policy_; }
  const Decision& decision() const { return decision_; }
  // SM(t) of the last decision.
  std::span<const float> sm() const { return sm_; }
  // The step to decide next (lockstep), or the step in flight.
  std::uint64_t next_step() const { return next_; }
  bool in_flight() const { return in_flight_; }
  const WorldSpec& spec() const { return spec_; }

 private:
  void SetValue(const RegionUpdate& u);

  WorldSpec spec_;
  Policy policy_;
  Partition partition_;
  ProgressTable table_;
  Decision decision_;
  std::vector<float> sm_;
  bool lockstep_;
  std::uint64_t next_ = 0;
  bool in_flight_ = false;
};

}  // namespace iac
