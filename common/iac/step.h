// The step protocol's records (docs/architecture.md, "The step protocol"):
// what one step of IAC changes in the learning state, in the order every
// driver applies it. The learner produces a StepOutcome in one process; over
// DDS the predictor and the assessor produce its parts and the selector
// assembles them (StepAssembler); the Decider applies it the same way in both.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "common/iac/partition.h"
#include "common/iac/progress.h"
#include "common/iac/spec.h"

namespace iac {

// A region's learning-progress values once a step's error is in its list.
struct ProgressUpdate {
  RegionId region = 0;
  double progress = 0.0;
  double mean_error = 0.0;
  std::uint64_t errors = 0;
  bool operator==(const ProgressUpdate&) const = default;
};

// Everything a selector holds of a region after a step.
struct RegionUpdate {
  ProgressUpdate value;
  std::vector<float> mean_outcome;  // mean S(t+1) of the region's exemplars
  bool operator==(const RegionUpdate&) const = default;
};

// What step `step` changed: the error of the prediction made in `region`,
// the split it caused if any, and the new values of the regions it touched:
// `region` first, then (after a split) the left and the right child.
struct StepOutcome {
  std::uint64_t step = 0;
  RegionId region = 0;
  double error = 0.0;
  std::optional<SplitEvent> split;
  std::vector<RegionUpdate> updates;
  bool operator==(const StepOutcome&) const = default;
};

// The one implementation of a step's learning progress (paper §4.5), used by
// the learner and by the assessor service: records `error` in `region`'s
// list, then, if `split` is given (a split of `region` at this step), gives
// both children the parent's list. Returns the values of the touched regions
// in StepOutcome's order. Throws std::invalid_argument (nothing changed) if
// `region` is not a leaf of `assessor` or `split` does not split it.
std::vector<ProgressUpdate> RecordProgress(ProgressAssessor& assessor, RegionId region,
                                           double error, const std::optional<SplitEvent>& split);

// Throws std::invalid_argument unless `split` cuts a dimension of `spec`'s
// SM inside its declared range.
void CheckSplitFits(const SplitEvent& split, const WorldSpec& spec);

// Throws std::invalid_argument unless `mean_outcome` has one value per
// sensor of `spec`.
void CheckOutcomeFits(std::span<const float> mean_outcome, const WorldSpec& spec);

// Sets a table entry's progress fields from `u` (the mean outcome is kept).
void SetProgress(RegionValue& v, const ProgressUpdate& u);

}  // namespace iac
