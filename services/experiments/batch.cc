#include "services/experiments/batch.h"

#include <chrono>
#include <cstdio>
#include <sstream>

#include "common/runner/pool.h"
#include "common/runner/runner.h"
#include "services/experiments/format.h"

namespace iac::experiments {
namespace {

// Keeps the labels of each step (and forwards to a file writer, if any).
class LabelSink final : public TraceSink {
 public:
  // Reserves `steps` labels for each label it keeps.
  LabelSink(RunRecord& rec, const std::vector<std::string>& names, std::uint64_t steps,
            TraceSink* next)
      : next_(next) {
    for (const std::string& n : names) {
      if (n == "zone") slots_.push_back(&rec.zone);
      else if (n == "kind") slots_.push_back(&rec.kind);
      else if (n == "gaze") slots_.push_back(&rec.gaze);
      else if (n == "bite") slots_.push_back(&rec.bite);
      else if (n == "bash") slots_.push_back(&rec.bash);
      else if (n == "area") slots_.push_back(&rec.area);
      else if (n == "door") slots_.push_back(&rec.door);
      else if (n == "open_room") slots_.push_back(&rec.open_room);
      else slots_.push_back(nullptr);
      if (slots_.back()) slots_.back()->reserve(steps);
    }
  }
  void OnStep(const StepRow& row) override {
    for (std::size_t i = 0; i < slots_.size() && i < row.labels.size(); ++i) {
      if (slots_[i]) slots_[i]->push_back(row.labels[i]);
    }
    if (next_) next_->OnStep(row);
  }
  void OnSplit(const SplitEvent& s) override {
    if (next_) next_->OnSplit(s);
  }

 private:
  TraceSink* next_;
  std::vector<std::vector<int>*> slots_;
};

RunRecord RunOne(const Experiment& config, std::uint64_t seed, const analysis::TestSet* test,
                 std::uint64_t period, TraceSink* file, std::atomic<std::uint64_t>* progress,
                 RunStats* stats_out = nullptr) {
  RunRecord rec;
  rec.seed = seed;
  Runner runner(config, seed);
  const auto names = runner.world().LabelNames();
  if (test) {
    runner.SetEvaluator(period, [&rec, test](std::uint64_t, const Learner& l) {
      rec.mse.push_back(analysis::TestMse(l, *test));
    });
  }
  LabelSink sink(rec, names, config.steps, file);
  RunStats stats = runner.Run(&sink, progress);
  rec.seconds = stats.seconds;
  rec.regions = stats.regions;
  rec.splits = stats.splits.size();
  for (const SplitEvent& s : stats.splits) {
    if (s.left_count == 1 || s.right_count == 1) ++rec.single_cuts;
  }
  if (stats_out) *stats_out = std::move(stats);
  return rec;
}

// generalisation.csv of one run: step,mse, one row per evaluation.
std::string GeneralisationCsv(const std::vector<double>& mse, std::uint64_t period) {
  std::ostringstream g;
  g << "step,mse\n";
  for (std::size_t i = 0; i < mse.size(); ++i) {
    char b[64];
    std::snprintf(b, sizeof b, "%llu,%.17g\n", static_cast<unsigned long long>(i * period), mse[i]);
    g << b;
  }
  return g.str();
}

}  // namespace

std::vector<RunRecord> RunBatch(const Experiment& config, const BatchOptions& opt) {
  Validate(config);
  std::vector<RunRecord> out(opt.runs);
  const auto job = [&](std::uint32_t i, std::atomic<std::uint64_t>& steps) {
    out[i] = RunOne(config, opt.first_seed + i, opt.test, opt.eval_period, nullptr, &steps);
  };
  const ProgressStyle style{.tag = opt.label, .pipe_period = std::chrono::milliseconds(3000)};
  const std::uint64_t total = static_cast<std::uint64_t>(opt.runs) * config.steps;
  ThrowIfAnyFailed(RunJobs(opt.runs, opt.threads, total, job, opt.progress ? &style : nullptr),
                   opt.first_seed);
  return out;
}

RunRecord RunToFolder(const Experiment& config, std::uint64_t seed,
                      const std::filesystem::path& dir, const analysis::TestSet* test,
                      std::uint64_t eval_period) {
  Runner probe(config, seed);
  CsvTraceWriter writer(dir, probe.world().spec(), probe.world().LabelNames());
  RunStats stats;
  RunRecord rec = RunOne(config, seed, test, eval_period, &writer, nullptr, &stats);
  WriteText(dir / "summary.json", SummaryJson(config, stats) + "\n");
  if (test) WriteText(dir / "generalisation.csv", GeneralisationCsv(rec.mse, eval_period));
  return rec;
}

}  // namespace iac::experiments
