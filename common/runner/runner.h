// The in-process runner: one experiment (world, learner, policy) stepped in a
// loop in one thread, with no DDS. The distributed stack must reproduce its
// runs exemplar for exemplar.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/config/config.h"
#include "common/iac/decider.h"
#include "common/iac/learner.h"
#include "common/worlds/world.h"

namespace iac {

// One row of the per-step trace.
struct StepRow {
  std::uint64_t step = 0;
  std::span<const float> m, s, s_next;
  RegionId region = 0;
  double error = 0.0;
  double progress = 0.0;
  bool greedy = false;
  std::span<const int> labels;
};

// Receives a run's steps and splits as they happen (files, tests, services).
class TraceSink {
 public:
  virtual ~TraceSink() = default;
  virtual void OnStep(const StepRow& row) = 0;
  virtual void OnSplit(const SplitEvent& split) = 0;
};

// What a run did, for the summary.
struct RunStats {
  std::uint64_t seed = 0;
  std::uint64_t steps = 0;
  double seconds = 0.0;
  std::size_t regions = 0;
  std::vector<SplitEvent> splits;
  std::vector<std::string> label_names;
  std::vector<std::string> motor_names;
  // Per label: its values' counts in consecutive windows of `window` steps.
  std::size_t window = 500;
  std::vector<std::vector<std::vector<std::uint64_t>>> label_counts;  // [label][window][value]
  double final_mean_error = 0.0;  // mean error of the last `window` steps
  std::size_t memory_bytes = 0;
};

// Steps one experiment. Everything random comes from `seed`; the same config
// and seed give the same trace. `progress`, if given, is advanced once per
// step (for a progress display). Throws on invalid config.
class Runner {
 public:
  Runner(const Experiment& config, std::uint64_t seed);
  ~Runner();

  // Runs `config.steps` steps, feeding `sink` if not null.
  RunStats Run(TraceSink* sink, std::atomic<std::uint64_t>* progress = nullptr);

  // Calls `fn(actions_done, learner)` before the first step and after every
  // `period` actions (the frozen learner of §6.5's generalisation test: `fn`
  // must not change it). period 0 or an empty fn: off.
  using Evaluator = std::function<void(std::uint64_t, const Learner&)>;
  void SetEvaluator(std::uint64_t period, Evaluator fn) {
    eval_period_ = period;
    evaluator_ = std::move(fn);
  }

  const Learner& learner() const { return *learner_; }
  World& world() { return *world_; }

 private:
  struct Buffers;  // one step's vectors, reused from step to step

  // Steps t: chooses and performs an action, learns from its consequence and
  // labels it, leaving S(t), M(t), S(t+1) and the labels in `b`.
  LearnResult Step(std::uint64_t t, Buffers& b);

  Experiment config_;
  std::uint64_t seed_;
  std::unique_ptr<World> world_;
  std::unique_ptr<Learner> learner_;
  std::unique_ptr<Decider> decider_;
  std::uint64_t eval_period_ = 0;
  Evaluator evaluator_;
};

// Writes trace.csv and splits.csv into a folder (created if missing).
class CsvTraceWriter final : public TraceSink {
 public:
  CsvTraceWriter(const std::filesystem::path& dir, const WorldSpec& spec,
                 const std::vector<std::string>& label_names);
  ~CsvTraceWriter() override;
  void OnStep(const StepRow& row) override;
  void OnSplit(const SplitEvent& split) override;

 private:
  std::FILE* trace_ = nullptr;
  std::FILE* splits_ = nullptr;
  std::vector<char> trace_buf_, splits_buf_;
};

// The summary of one run as JSON text (config, first split, time shares).
// Its config is the run's own: `config` with seed = stats.seed and runs = 1,
// so that it reproduces the run when given back to iac-run.
std::string SummaryJson(const Experiment& config, const RunStats& stats);

// Runs `seed` of `config` and writes its summary.json into `dir` (created if
// missing), with trace.csv and splits.csv when `write_trace`. `progress`, if
// given, is advanced once per step.
RunStats RunSeedToFolder(const Experiment& config, std::uint64_t seed,
                         const std::filesystem::path& dir, bool write_trace,
                         std::atomic<std::uint64_t>* progress = nullptr);

// Runs `runs` seeds (seed, seed+1, ...) on up to `threads` threads, each into
// out/seed_<s>/ (or out/ itself for a single run), showing progress on stderr
// when `show_progress`. A batch of several runs also writes out/summary.json:
// the batch's config and every run's summary, each with its own seed.
// Returns the stats in seed order; each equals the run of its seed alone.
// Throws ConfigError on an invalid config, std::runtime_error naming the
// seed of a run that failed.
std::vector<RunStats> RunBatch(const Experiment& config, const std::filesystem::path& out,
                               unsigned threads, bool write_trace, bool show_progress);

}  // namespace iac
