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
#include <vector>

#include "common/iac/partition.h"
#include "common/iac/resume.h"
#include "common/iac/step.h"

namespace iac {

// A part of a step that does not belong to it, and why.
struct Refusal {
  enum Part { kSplit, kProgress, kStats } part;
  std::uint64_t step;
  std::string why;
};

class StepAssembler {
 public:
  // Starts collecting step `step`, decided in region `region`; the parts of
  // the step before must have been taken by TryComplete.
  void Begin(std::uint64_t step, RegionId region);
  bool in_flight() const { return in_flight_; }

  // Each throws std::invalid_argument, naming why, when the part cannot
  // belong to the step in flight: another step, a region that is neither
  // the step's nor new in `partition` (the replica before the step), a
  // duplicate.
  void AddSplit(const SplitEvent& s, const Partition& partition);
  void AddProgress(RegionId region, const ProgressRecord& r, const Partition& partition);
  void AddStats(RegionId region, std::uint64_t step, std::vector<float> mean_outcome,
                const Partition& partition);

  // The step's outcome once its parts are in: the region's progress and
  // statistics and, if the progress reports a split, the split and both
  // children's. Parts of other regions are then refused: one Refusal each
  // goes to `refused`. The assembler is empty afterwards.
  std::optional<StepOutcome> TryComplete(std::vector<Refusal>& refused);

 private:
  void CheckInFlight(std::uint64_t step, RegionId region, const Partition& partition) const;
  bool Has(RegionId id) const { return progress_.count(id) && stats_.count(id); }
  RegionUpdate Take(RegionId id);

  bool in_flight_ = false;
  std::uint64_t step_ = 0;
  RegionId region_ = 0;
  std::map<RegionId, ProgressRecord> progress_;
  std::map<RegionId, std::vector<float>> stats_;
  std::optional<SplitEvent> split_;
};

}  // namespace iac
