// iac-experiment's library: the paper's two experiments (§6, §7) and the
// study, each a batch of in-process runs (common/runner) in parallel over the
// cores, measured with common/analysis. docs/experiments.md says what each
// writes and how each measure is defined.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/analysis/analysis.h"
#include "common/config/config.h"
#include "common/runner/runner.h"

namespace iac::experiments {

// What one run left for the measures.
struct RunRecord {
  std::uint64_t seed = 0;
  double seconds = 0.0;
  std::size_t regions = 0;
  std::vector<int> zone;                    // toy room: label per step
  std::vector<int> kind, gaze, bite, bash;  // playground: labels per step
  std::vector<double> mse;  // toy room: f2 test MSE every eval_period actions, from 0
};

struct BatchOptions {
  std::uint32_t runs = 1;
  std::uint64_t first_seed = 1;
  unsigned threads = 2;
  std::string label;                        // shown in the progress line
  const analysis::TestSet* test = nullptr;  // toy room: evaluate on it
  std::uint64_t eval_period = 100;
  bool progress = true;
};

// Runs `opt.runs` seeds of `config` (its runs/seed fields are ignored) on a
// pool of threads, showing progress on stderr. Results are in seed order and
// do not depend on the number of threads.
std::vector<RunRecord> RunBatch(const Experiment& config, const BatchOptions& opt);

// One run of `seed` in runner layout (trace.csv, splits.csv, summary.json)
// in `dir`, plus generalisation.csv (step,mse) when `test` is given.
RunRecord RunToFolder(const Experiment& config, std::uint64_t seed,
                      const std::filesystem::path& dir, const analysis::TestSet* test,
                      std::uint64_t eval_period);

// The definitions that every command uses (docs/experiments.md).
struct ToyRules {
  analysis::ShiftRule shift;
  analysis::PlateauRule plateau_relative{10, 0.0025, true};
  analysis::PlateauRule plateau_paper{5, 1e-4, false};
  std::vector<double> mse_levels{0.01, 0.005, 0.003, 0.002};
  std::size_t test_size = 500;
  std::uint64_t test_seed = 1000003;
};

struct CommonOptions {
  std::filesystem::path out;
  std::uint64_t seed = 1;
  unsigned threads = 2;
  std::vector<std::string> sets;  // config overrides (algorithm only), in order
  std::string config_file;        // optional base config (a preset)
  bool quick = false;
};

struct ToyRoomOptions : CommonOptions {
  std::uint32_t runs = 100;
  std::uint64_t steps = 15000;
  std::vector<std::string> policies{"IAC", "MAX", "RANDOM", "GLOBAL_PROGRESS"};
};
int ToyRoomExperiment(const ToyRoomOptions& o);

struct PlaygroundOptions : CommonOptions {
  std::uint32_t runs = 200;
  std::uint64_t steps = 15000;
};
int PlaygroundExperiment(const PlaygroundOptions& o);

struct StudyOptions : CommonOptions {
  std::uint32_t toy_runs = 50, playground_runs = 50;
  std::uint64_t toy_steps = 10000, playground_steps = 15000;
  std::uint32_t preset_toy_runs = 100, preset_playground_runs = 200;
  std::string only;  // run only settings whose name contains this
};
int Study(const StudyOptions& o);

// Reads trace.csv of a runner-layout folder (iac-run, or iac-tool export
// --runner-layout) and writes the observer's measures beside it: zone shares
// and shift (toy room), or curves' peaks.csv and table1.json (playground).
int Analyse(const std::filesystem::path& dir);

}  // namespace iac::experiments
