// Experiment 1 (§6), the toy room: what it runs (the plan, resolved once from
// the options), running it, and the data its report is written from
// (toy_room_report.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "common/config/config.h"
#include "services/experiments/batch.h"
#include "services/experiments/experiments.h"
#include "services/experiments/summary.h"

namespace iac::experiments {

// Everything the toy-room experiment runs; every option is read here once.
struct ToyRoomPlan {
  Experiment base;  // the options' config with world toy_room and the steps
  std::vector<std::pair<std::string, Experiment>> policies;  // name, its config
  std::uint32_t runs = 0;
  std::uint64_t first_seed = 1, steps = 0;
  std::uint64_t eval_period = 100;  // actions between two f2 evaluations
  unsigned threads = 1;
  ToyRules rules;
};
ToyRoomPlan PlanToyRoom(const ToyRoomOptions& o);

// The runs of one policy.
struct PolicyBatch {
  std::string policy;
  std::vector<RunRecord> runs;  // in seed order
  double wall_seconds = 0;
};

// What the toy-room report is written from.
struct ToyRoomData {
  ToyRoomPlan plan;
  std::size_t test_size = 0;         // transitions in the f2 test set
  std::vector<PolicyBatch> batches;  // in the plan's policy order
};

// Runs the plan: per policy, the typical run (the first seed, in runner
// layout with generalisation.csv) into out/typical_<POLICY>/, then the batch.
ToyRoomData RunToyRoom(const ToyRoomPlan& plan, const std::filesystem::path& out);

}  // namespace iac::experiments
