// Experiment 2 (§7), the playground: what it runs (the plan, resolved once
// from the options), running it, and the data its report is written from
// (playground_report.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "common/config/config.h"
#include "services/experiments/batch.h"
#include "services/experiments/experiments.h"
#include "services/experiments/summary.h"

namespace iac::experiments {

// Everything the playground experiment runs; every option is read here once.
struct PlaygroundPlan {
  Experiment iac;     // the options' config with world playground and the steps
  Experiment random;  // the same with the RANDOM policy
  std::uint32_t runs = 0;
  std::uint64_t first_seed = 1, steps = 0;
  unsigned threads = 1;
};
PlaygroundPlan PlanPlayground(const PlaygroundOptions& o);

// What the playground report is written from.
struct PlaygroundData {
  PlaygroundPlan plan;
  std::vector<RunRecord> iac, random;  // the batches, in seed order
  double wall_iac = 0, wall_random = 0;
  PlaySummary iac_summary, random_summary;
  std::uint64_t typical_seed = 0;  // the typical run (TypicalRun), in out/typical/
  RunRecord typical;
};

// Runs the plan: the IAC and RANDOM batches, then the typical IAC run in
// runner layout into out/typical/.
PlaygroundData RunPlayground(const PlaygroundPlan& plan, const std::filesystem::path& out);

}  // namespace iac::experiments
