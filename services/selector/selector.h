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
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "common/dds/service.h"
#include "common/iac/partition.h"
#include "common/iac/policy.h"
#include "common/iac/progress.h"

namespace iac::svc {

class Selector final : public dds::Service {
 public:
  enum class Mode { kLockstep, kFree };
  Selector(const dds::ServiceOptions& opts, const Experiment& config,
           Mode mode = Mode::kLockstep);

  const Partition& partition() const { return partition_; }
  const ProgressTable& table() const { return table_; }
  // The step whose command is next to send, or in flight.
  std::uint64_t step() const { return t_; }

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
  void TakeSpec();
  void TakeSensors();
  void TakeSplits();
  void TakeProgress();
  void TakeStats();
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

  std::optional<WorldSpec> spec_;
  std::unique_ptr<Policy> policy_;
  Partition partition_;
  ProgressTable table_;
  std::uint64_t steps_ = 0;
  std::uint64_t t_ = 0;      // the step to decide, or whose results are awaited
  bool in_flight_ = false;   // the command of t_ is sent
  Decision decision_;
  std::vector<float> sm_;    // SM(t_) of the command in flight
  std::map<std::uint64_t, std::vector<float>> sensors_;        // S(step)
  std::map<RegionId, Progress> progress_;                      // of step t_, by region
  std::map<RegionId, Stats> stats_;                            // of step t_, by region
  std::optional<SplitEvent> split_;                            // of step t_
  // Free-running: results by step, applied as they come.
  std::map<std::uint64_t, SplitEvent> free_splits_;             // by step, not yet applied
  std::map<RegionId, std::uint64_t> value_step_;                // step of each region's value
  std::map<std::uint64_t, std::vector<float>> free_sm_;         // SM of steps awaiting their error
  std::optional<std::uint64_t> newest_progress_;                // newest step whose progress is in
};

}  // namespace iac::svc
