// The action selector (paper §4.6; docs/architecture.md): a thin DDS adapter
// over iac::Decider, the selector's side of the step protocol. It moves
// samples in and out: SensorState and the step's results (RegionSplit,
// LearningProgress, RegionStats) in, MotorCommand out. In lockstep a
// StepAssembler collects step t's results and the Decider applies them before
// M(t+1) is decided, so a run over DDS makes the decisions of the in-process
// run of the seed. Free-running, iac::FreeRunning decides each step as soon
// as S(t) is in, on the newest values it has.
//
// A selector that is killed and started again (same flags) resumes the run:
// the world's heartbeat says which command it waits for, k; SensorState(k),
// which the world keeps for late joiners, says how far the policy's
// generator had drawn and its stale-progress visits; the partition and the
// table come from the TRANSIENT_LOCAL splits, progress and statistics
// (iac::BuildResumePoint). In lockstep the resumed run equals the
// uninterrupted one (policies IAC, MAX and RANDOM, every option;
// GLOBAL_PROGRESS keeps a memory of recent errors that no topic holds, and
// is refused).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/dds/service.h"
#include "common/iac/decider.h"
#include "common/iac/free_running.h"
#include "common/iac/resume.h"
#include "common/iac/step_assembler.h"

namespace iac::svc {

class Selector final : public dds::Service {
 public:
  enum class Mode { kLockstep, kFree };
  Selector(const dds::ServiceOptions& opts, const Experiment& config, Mode mode = Mode::kLockstep);

  // The replica (null before the world spec is in).
  const Partition& partition() const { return decider_->partition(); }
  const ProgressTable& table() const { return decider_->table(); }
  // The step whose command is next to send, or in flight.
  std::uint64_t step() const { return decider_ ? decider_->next_step() : 0; }
  // The step this selector resumed the run at (0: it started the run).
  std::uint64_t resumed_at() const { return resumed_at_; }

 protected:
  void Poll() override;
  bool Prepared() const override { return decider_ != nullptr; }

 private:
  // A SensorState, copied out of its loan.
  struct SensorIn {
    std::uint64_t step, policy_draws;
    std::vector<float> values;
    std::vector<std::uint64_t> policy_visits;
  };
  void TakeSpec();
  void TakeStatus();
  void TakeSensors();
  void TakeSplits();
  void TakeProgress();
  void TakeStats();
  // What each result does once the run has started here; throw
  // std::invalid_argument to refuse it.
  void OnSensors(SensorIn in);
  void OnSplit(const SplitEvent& s);
  void OnProgress(RegionId region, const ProgressRecord& r);
  void OnStats(RegionId region, StatsRecord r);
  // Throws SampleError unless the statistics fit the world spec.
  void CheckFits(const StatsRecord& r) const;
  // Before the run has started here: starts it at S(0), or resumes it at
  // S(k), k the step the world waits for, once what the resume needs is in.
  void TryStart();
  // The newest early S(k) that fits the spec becomes start_.
  void PickStart();
  // Lockstep resume at step k: resumes the Decider if the early samples hold
  // everything up to step k-1; returns whether it did.
  bool ResumeLockstep(std::uint64_t k);
  // Hands the early results to the handlers (free-running resume; or a fresh
  // start, where they are refused as not the step in flight).
  void ReplayEarly();
  // Lockstep: a result of a step before the one this selector resumed at
  // (TRANSIENT_LOCAL history delivered after the resume); ignored.
  bool Historical(std::uint64_t step) const {
    return mode_ == Mode::kLockstep && resumed_at_ != 0 && step < resumed_at_;
  }
  // Decides and applies steps while their inputs are in.
  void Advance();
  void AdvanceFree();
  void Decide();
  void Publish(const Decision& d, std::uint64_t step, std::uint64_t age);
  void RefuseAll(const std::vector<Refusal>& refused);
  // Logs `what` at most every 2 s (a resume that waits).
  void LogWaiting(const std::string& what);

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
  std::unique_ptr<Decider> decider_;
  std::unique_ptr<FreeRunning> free_;
  StepAssembler assembler_;
  std::uint64_t steps_ = 0;
  std::map<std::uint64_t, std::vector<float>> sensors_;  // S(step)
  // Before the run has started here (no S(t) accepted yet): what came in,
  // kept for a resume.
  bool started_ = false;
  std::uint64_t resumed_at_ = 0;
  std::vector<SensorIn> early_sensors_;
  RunHistory early_;
  std::optional<SensorIn> start_;  // the newest S(k) in
  // The step the world waits for, from its latest heartbeat (running or
  // done): the S(k) to start at is S(world_step_), not an older one.
  std::optional<std::uint64_t> world_step_;
  std::chrono::steady_clock::time_point last_wait_log_{};
};

}  // namespace iac::svc
