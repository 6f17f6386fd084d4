// Lockstep over DDS (docs/architecture.md, "The step protocol"): the parts of
// one step's outcome arrive as separate samples, from the predictor (the
// split, each region's statistics) and the assessor (each region's
// progress), in any order. The assembler checks that each part can belong
// to the step in flight and hands out the StepOutcome once it is complete.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/iac/partition.h"
#include "common/iac/resume.h"
#include "common/iac/step.h"

namespace iac {

// A part of a step that does not belong to it, and why.
struct Refusal {
  enum Part { kSplit, kProgress, kStats, kSensors } part;
  std::uint64_t step;
  std::string why;
};

// Where a selector puts a step's results as they arrive: the lockstep
// StepAssembler or the free-running FreeRunning. Each Add throws
// std::invalid_argument, naming why, for a result that cannot be taken.
class StepResults {
 public:
  virtual ~StepResults() = default;
  virtual void AddSplit(const SplitEvent& s) = 0;
  virtual void AddProgress(RegionId region, const ProgressRecord& r) = 0;
  virtual void AddStats(RegionId region, StatsRecord r) = 0;
};

class StepAssembler final : public StepResults {
 public:
  // Starts collecting step `step`, decided in region `region` of `replica`
  // (the partition before the step; it must outlive the step). The parts of
  // the step before must have been taken by TryComplete.
  void Begin(std::uint64_t step, RegionId region, const Partition& replica);
  bool in_flight() const { return in_flight_; }

  // Each refuses a part that cannot belong to the step in flight: another
  // step, a region that is neither the step's nor new in the replica, a
  // duplicate.
  void AddSplit(const SplitEvent& s) override;
  void AddProgress(RegionId region, const ProgressRecord& r) override;
  void AddStats(RegionId region, StatsRecord r) override;

  // The step's outcome once its parts are in: the region's progress and
  // statistics and, if the progress reports a split, the split and both
  // children's. Parts of other regions are then refused: one Refusal each
  // goes to `refused`. The assembler is empty afterwards.
  std::optional<StepOutcome> TryComplete(std::vector<Refusal>& refused);
  // The first part the step in flight still lacks, and a phrase naming it
  // ("the learning progress of region 5"); nullopt when nothing is in
  // flight or every part is in.
  std::optional<std::pair<Refusal::Part, std::string>> Missing() const;

 private:
  void CheckInFlight(std::uint64_t step, RegionId region) const;
  bool Has(RegionId id) const { return progress_.count(id) && stats_.count(id); }
  RegionUpdate Take(RegionId id);

  bool in_flight_ = false;
  const Partition* replica_ = nullptr;
  std::uint64_t step_ = 0;
  RegionId region_ = 0;
  std::map<RegionId, ProgressRecord> progress_;
  std::map<RegionId, std::vector<float>> stats_;
  std::optional<SplitEvent> split_;
};

}  // namespace iac
