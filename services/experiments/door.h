// The door-room experiment (docs/study.md, "The door room"): IAC, Q-learning
// over learning progress and RANDOM in a world with memory, over declared
// settings of the algorithm, each a batch of seeds. The plan reads every
// option once; the run returns the measures its report needs.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "services/experiments/batch.h"
#include "services/experiments/experiments.h"

namespace iac::experiments {

// One setting of the algorithm, the same for every policy: config overrides.
struct DoorSetting {
  std::string name;
  std::vector<std::string> sets;
};

// The settings, declared before any policy was measured on the door room.
std::vector<DoorSetting> DoorSettings();

// One run's measures.
struct DoorRun {
  std::uint64_t seed = 0;
  double room = 0, door_open = 0, open_room = 0;  // shares of all steps
  std::vector<double> open_room_windows;          // share per 1000-step window
  double final_mse = 0;                           // open-room test MSE at the last step
  std::vector<double> mse;                        // every eval_period steps, from 0
  std::size_t regions = 0, splits = 0, single_cuts = 0;
};

// The measures of one run from its record (its labels and test MSEs).
DoorRun MeasureDoorRun(const RunRecord& r);

struct DoorBatch {
  std::string setting, policy;
  std::vector<DoorRun> runs;
};

struct DoorPlan {
  std::vector<std::pair<DoorSetting, std::vector<std::pair<std::string, Experiment>>>> configs;
  std::uint32_t runs = 30;
  std::uint64_t first_seed = 1, steps = 5000, eval_period = 500;
  unsigned threads = 2;
  std::uint64_t test_seed = 1000003;
  std::size_t test_size = 500;
};

DoorPlan PlanDoor(const DoorOptions& o);
std::vector<DoorBatch> RunDoor(const DoorPlan& plan);

// door.md (returned), runs.csv and curves.csv in `out`.
std::string WriteDoorReport(const DoorPlan& plan, const std::vector<DoorBatch>& batches,
                            const std::filesystem::path& out);

}  // namespace iac::experiments
