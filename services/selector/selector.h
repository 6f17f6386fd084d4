// The action selector (paper §4.6; docs/architecture.md, "The step
// protocol"): a thin DDS adapter over iac::Decider. SensorState and a step's
// results (RegionSplit, LearningProgress, RegionStats) come in; MotorCommand
// goes out. Lockstep, an iac::StepAssembler collects step t's results and the
// Decider applies them before M(t+1), so the run equals the in-process run
// of the seed; free-running, iac::FreeRunning decides as soon as S(t) is in.
// Killed and started again with the same flags, it resumes the run where the
// world waits (iac::RunStart; policies IAC, MAX and RANDOM with every option;
// GLOBAL_PROGRESS's memory of recent errors and Q_LEARNING's action values
// are on no topic, and are refused).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "common/dds/service.h"
#include "common/iac/decider.h"
#include "common/iac/free_running.h"
#include "common/iac/run_start.h"
#include "common/iac/sensor_queue.h"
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
  // What the run waits for from a peer now (docs/architecture.md, "No silent hang").
  std::optional<dds::Awaited> Awaiting() const override;
  bool Prepared() const override { return decider_ != nullptr; }

 private:
  // Takes the samples of `in` (TakeChecked): each goes to `early` before the
  // run has started here, to `on` after (unless it is history).
  template <class M, class Early, class On>
  void Intake(Input<M>& in, dds::TopicId topic, Early early, On on);
  void TakeSpec();
  void TakeStatus();
  void TakeSensors();
  void TakeSplits();
  void TakeProgress();
  void TakeStats();
  // What a sample does once the run has started here; throw
  // std::invalid_argument to refuse it.
  void OnSplit(const SplitEvent& s);
  void OnStats(RegionId region, StatsRecord r);
  // Before the run has started here: starts it at S(0), or resumes it at
  // S(k), once iac::RunStart says the history is in.
  void TryStart();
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
  void Publish(const Decision& d, std::uint64_t step, std::uint64_t age);
  void RefuseAll(const std::vector<Refusal>& refused);

  Mode mode_;
  Input<iac_msgs_WorldSpec> spec_in_;
  Input<iac_msgs_SensorState> sensor_in_;
  Input<iac_msgs_RegionSplit> split_in_;
  Input<iac_msgs_LearningProgress> progress_in_;
  Input<iac_msgs_RegionStats> stats_in_;
  dds::CopyFilter split_copies_,
      stats_copies_;  // predictor replicas' copies (docs/distribution.md)
  dds::Topic<iac_msgs_MotorCommand> command_topic_;
  dds::Writer<iac_msgs_MotorCommand> command_writer_;
  dds::Reader<iac_msgs_ServiceStatus> status_reader_;

  std::optional<WorldSpec> spec_;
  std::unique_ptr<Decider> decider_;
  std::unique_ptr<FreeRunning> free_;
  StepAssembler assembler_;
  StepResults* results_ = nullptr;  // assembler_ or *free_, once started
  std::uint64_t steps_ = 0;
  SensorQueue sensors_;
  // Before the run has started here (no S(t) accepted yet), what came in.
  bool started_ = false;
  std::uint64_t resumed_at_ = 0;
  RunStart start_;
  std::chrono::steady_clock::time_point last_wait_log_{};
};

}  // namespace iac::svc
