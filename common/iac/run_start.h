// Where a selector starts a run (docs/architecture.md, "Resuming after the
// selector dies"): at S(0), or, started again after it died, at S(k), the
// step the world waits for, once the history a resume needs is in. Before
// the start, everything a selector receives is kept here; DDS-free.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/iac/resume.h"
#include "common/iac/spec.h"
#include "common/iac/step_assembler.h"

namespace iac {

// One SensorState: S(step), with the policy's state the world echoes.
struct SensorRecord {
  std::uint64_t step = 0;
  std::uint64_t policy_draws = 0;
  std::vector<float> values;
  std::vector<std::uint64_t> policy_visits;
};

// What TryStart found: the S(k) to start at and, for k > 0, where the
// Decider resumes (lockstep: with the partition and the table; free-running:
// only the generator and the visits, the values come as they come).
struct StartPoint {
  SensorRecord start;
  std::optional<ResumePoint> resume;
};

class RunStart {
 public:
  void AddSensors(SensorRecord s) { sensors_.push_back(std::move(s)); }
  // The world's step from its heartbeat (running or done): the command it
  // waits for.
  void SetWorldStep(std::uint64_t step) { world_step_ = step; }
  RunHistory& history() { return history_; }

  // The start point once the newest S(k) that fits `spec` is of the world's
  // step and (lockstep, k > 0) the history holds everything up to k-1;
  // otherwise nullopt, with `waiting` saying what for (empty when nothing
  // is in yet). Samples that do not fit the spec go to `refused`, once.
  std::optional<StartPoint> TryStart(const WorldSpec& spec, bool lockstep, std::string& waiting,
                                     std::vector<Refusal>& refused);

 private:
  void PickNewest(const WorldSpec& spec, std::vector<Refusal>& refused);
  void DropUnfit(const WorldSpec& spec, std::vector<Refusal>& refused);

  std::vector<SensorRecord> sensors_;
  std::optional<SensorRecord> newest_;
  std::optional<std::uint64_t> world_step_;
  RunHistory history_;
};

}  // namespace iac
