// The action selector (DESIGN §4, paper §4.6): wraps iac::Policy, with a
// replica of the region partition built from RegionSplit and a ProgressTable
// built from LearningProgress and RegionStats. In lockstep it decides step
// t+1 only once everything step t changed is in (the region's progress, its
// split and both children's values if it split, the statistics) and S(t+1)
// is known, and it calls Policy::Observe(SM(t), e) as iac::Runner does; so a
// run over DDS makes the same decisions as the in-process run of the seed.
// Free-running (for robots that move at their own pace) it decides each step
// as soon as S(t) is in, on the latest progress it has, and reports how many
// completed steps' progress that decision did not see (progress_age).
//
// A selector that is killed and started again (same flags) resumes the run
// (docs/architecture.md, "Resuming after the selector dies"): the world's
// heartbeat says which command it waits for, k; SensorState(k), which the
// world keeps for late joiners, says how far the policy's generator had
// drawn; the partition comes back from the TRANSIENT_LOCAL splits, and the
// table from the latest LearningProgress and RegionStats of each region. In
// lockstep the resumed run equals the uninterrupted one (policies IAC, MAX
// and RANDOM; GLOBAL_PROGRESS keeps a memory of recent errors that no topic
// holds, and is refused).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/dds/service.h"
#include "common/iac/partition.h"
#include "common/iac/policy.h"
#include "common/iac/progress.h"

namespace iac::svc {

class Selector final : public dds::Service {
 public:
  enum class Mode { kLockstep, kFree };
  Selector(const dds::ServiceOptions& opts, const Experiment& config, Mode mode = Mode::kLockstep);

  const Partition& partition() const { return partition_; }
  const ProgressTable& table() const { return table_; }
  // The step whose command is next to send, or in flight.
  std::uint64_t step() const { return t_; }
  // The step this selector resumed the run at (0: it started the run).
  std::uint64_t resumed_at() const { return resumed_at_; }

 protected:
  void Poll() override;
  bool Prepared() const override { return policy_ != nullptr; }

 private:
  struct Progress {
    double progress, mean_error, step_error;
    std::uint64_t errors;
    RegionId step_region;
    bool split;
    std::uint32_t step_samples;
  };
  struct Stats {
    std::vector<float> mean_outcome;
    std::uint32_t step_samples;
  };
  // Received samples, copied out of the loans and checked as far as they can
  // be without the world spec.
  struct SensorIn {
    std::uint64_t step, policy_draws;
    std::vector<float> values;
  };
  struct ProgressIn {
    RegionId region;
    std::uint64_t step;
    Progress p;
  };
  struct StatsIn {
    RegionId region;
    std::uint64_t step;
    Stats s;
  };
  void TakeSpec();
  void TakeStatus();
  void TakeSensors();
  void TakeSplits();
  void TakeProgress();
  void TakeStats();
  // What each sample does once the run has started here; throw SampleError
  // to refuse it.
  void OnSensors(SensorIn in);
  void OnSplit(const SplitEvent& s);
  void OnProgress(const ProgressIn& in);
  void OnStats(StatsIn in);
  // Throws SampleError unless the sample fits the world spec.
  void CheckFits(const SensorIn& in) const;
  void CheckFits(const StatsIn& in) const;
  // Before the run has started here: starts it at S(0), or resumes it at
  // S(k), k the step the world waits for, once what the resume needs is in.
  void TryStart();
  // Lockstep resume at step k: rebuilds the partition and the table from the
  // early samples if they hold everything up to step k-1 complete; returns
  // whether it did (`missing` says what is not in yet).
  bool RebuildFromHistory(std::uint64_t k, std::string& missing);
  // Hands the early samples to the handlers above (free-running resume, or a
  // fresh start where they are refused as not the step in flight).
  void ReplayEarly();
  // Lockstep: a result of a step before the one this selector resumed at,
  // history that TRANSIENT_LOCAL delivered after the rebuild (the values of
  // regions that are no longer leaves); ignored. (Free-running applies the
  // results of steps already made as they come.)
  bool Historical(std::uint64_t step) const {
    return mode_ == Mode::kLockstep && resumed_at_ != 0 && step < resumed_at_;
  }
  // Decides and applies steps while their inputs are in.
  void Advance();
  // Applies step t_'s results if they are all in; returns whether it did.
  bool ApplyStep();
  void Decide();
  // Throws SampleError unless a per-region result of `step` for `region`
  // could belong to the step in flight (lockstep) or to a step already
  // decided (free-running).
  void CheckInFlight(std::uint64_t step, RegionId region) const;
  // Free-running: decides whenever S(t_) is in; applies results as they come.
  void AdvanceFree();
  void ApplyFreeSplits();

  Mode mode_;
  dds::Topic<iac_msgs_WorldSpec> spec_topic_;
  dds::Reader<iac_msgs_WorldSpec> spec_reader_;
  dds::Topic<iac_msgs_SensorState> sensor_topic_;
  dds::Reader<iac_msgs_SensorState> sensor_reader_;
  dds::Topic<iac_msgs_RegionSplit> split_topic_;
  dds::Reader<iac_msgs_RegionSplit> split_reader_;
  dds::Topic<iac_msgs_LearningProgress> progress_topic_;
  dds::Reader<iac_msgs_LearningProgress> progress_reader_;
  dds::Topic<iac_msgs_RegionStats> stats_topic_;
  dds::Reader<iac_msgs_RegionStats> stats_reader_;
  dds::Topic<iac_msgs_MotorCommand> command_topic_;
  dds::Writer<iac_msgs_MotorCommand> command_writer_;
  dds::Reader<iac_msgs_ServiceStatus> status_reader_;

  std::optional<WorldSpec> spec_;
  std::unique_ptr<Policy> policy_;
  Partition partition_;
  ProgressTable table_;
  std::uint64_t steps_ = 0;
  std::uint64_t t_ = 0;     // the step to decide, or whose results are awaited
  bool in_flight_ = false;  // the command of t_ is sent
  Decision decision_;
  std::vector<float> sm_;                                // SM(t_) of the command in flight
  std::map<std::uint64_t, std::vector<float>> sensors_;  // S(step)
  std::map<RegionId, Progress> progress_;                // of step t_, by region
  std::map<RegionId, Stats> stats_;                      // of step t_, by region
  std::optional<SplitEvent> split_;                      // of step t_
  // Free-running: results by step, applied as they come.
  std::map<std::uint64_t, SplitEvent> free_splits_;          // by step, not yet applied
  std::map<RegionId, std::uint64_t> value_step_;             // step of each region's value
  std::map<std::uint64_t, std::vector<float>> free_sm_;      // SM of steps awaiting their error
  std::optional<std::uint64_t> newest_progress_;             // newest step whose progress is in
  std::uint64_t age_sum_ = 0, age_max_ = 0, decisions_ = 0;  // progress_age of the decisions
  // Before the run has started here (no S(t) accepted yet): what came in,
  // kept for a resume.
  bool started_ = false;
  std::uint64_t resumed_at_ = 0;
  std::vector<SensorIn> early_sensors_;
  std::vector<SplitEvent> early_splits_;
  std::map<RegionId, ProgressIn> early_progress_;  // the newest of each region
  std::map<RegionId, StatsIn> early_stats_;        // the newest of each region
  std::optional<SensorIn> start_;                  // the newest S(k) in
  // The step the world waits for, from its latest heartbeat (state running
  // or done) received here: the S(k) to start at is S(world_step_), not an
  // older one that the writer resends along with it.
  std::optional<std::uint64_t> world_step_;
  std::chrono::steady_clock::time_point last_resume_log_{};
};

}  // namespace iac::svc
