// Resuming a run in the middle (docs/architecture.md, "Resuming after the
// selector dies"): what the topics keep for a late joiner (every split, the
// newest progress and statistics of each region), and the check that it
// holds everything up to step k-1 before a Decider continues at step k.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "common/iac/decider.h"
#include "common/iac/step.h"

namespace iac {

// One region's learning progress at `step` (a LearningProgress sample).
struct ProgressRecord {
  std::uint64_t step = 0;
  ProgressUpdate value;
  double step_error = 0.0;   // the step's error
  RegionId step_region = 0;  // the region it was made in
  bool split = false;        // whether the step split step_region
};

// One region's statistics at `step` (a RegionStats sample).
struct StatsRecord {
  std::uint64_t step = 0;
  std::vector<float> mean_outcome;
};

// What a late joiner received of a run.
struct RunHistory {
  std::vector<SplitEvent> splits;               // in any order
  std::map<RegionId, ProgressRecord> progress;  // the newest of each region
  std::map<RegionId, StatsRecord> stats;        // the newest of each region

  // Keep `r` for `region`; throw std::invalid_argument, keeping what is in,
  // unless `r` is newer than the record of the region already in.
  void AddProgress(RegionId region, const ProgressRecord& r);
  void AddStats(RegionId region, StatsRecord r);
};

// The point at which a Decider continues at step k >= 1 (`draws` and
// `visits` as SensorState(k) echoes them), if `h` holds every split of the
// steps before k and the complete results of step k-1 and of every leaf;
// otherwise a phrase naming the first thing missing, e.g. "the learning
// progress of step 41".
std::variant<ResumePoint, std::string> BuildResumePoint(std::uint64_t k, std::uint64_t draws,
                                                        std::vector<std::uint64_t> visits,
                                                        const RunHistory& h);

}  // namespace iac
