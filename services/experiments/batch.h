// The experiments' runs: batches of in-process runs (common/runner) that keep
// what the measures need, and single runs written in runner layout.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/analysis/analysis.h"
#include "common/config/config.h"

namespace iac::experiments {

// What one run left for the measures.
struct RunRecord {
  std::uint64_t seed = 0;
  double seconds = 0.0;
  std::size_t regions = 0;
  std::vector<int> zone;                    // toy room: label per step
  std::vector<int> kind, gaze, bite, bash;  // playground: labels per step
  std::vector<int> area, door, open_room;   // door room: labels per step
  std::vector<double> mse;                  // test-set MSE every eval_period actions, from 0
  std::size_t splits = 0;
  std::size_t single_cuts = 0;  // splits that left one exemplar on a side
};

struct BatchOptions {
  std::uint32_t runs = 1;
  std::uint64_t first_seed = 1;
  unsigned threads = 2;
  std::string label;                        // shown in the progress line
  const analysis::TestSet* test = nullptr;  // evaluate on it (toy room, door room)
  std::uint64_t eval_period = 100;
  bool progress = true;
};

// Runs `opt.runs` seeds of `config` (its runs/seed fields are ignored) on a
// pool of threads, showing progress on stderr. Results are in seed order and
// do not depend on the number of threads. Throws std::runtime_error naming
// the seed of a run that failed.
std::vector<RunRecord> RunBatch(const Experiment& config, const BatchOptions& opt);

// One run of `seed` in runner layout (trace.csv, splits.csv, summary.json)
// in `dir`, plus generalisation.csv (step,mse) when `test` is given.
RunRecord RunToFolder(const Experiment& config, std::uint64_t seed,
                      const std::filesystem::path& dir, const analysis::TestSet* test,
                      std::uint64_t eval_period);

}  // namespace iac::experiments
