#include "common/runner/runner.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/runner/pool.h"

namespace iac {

Runner::Runner(const Experiment& config, std::uint64_t seed) : config_(config), seed_(seed) {
  Validate(config_);
  world_ = MakeWorld(config_);
  world_->Reset(seed_);
  learner_ =
      std::make_unique<Learner>(world_->spec(), config_.expert, config_.regions, config_.progress);
  decider_ = std::make_unique<Decider>(config_.policy, config_.progress, world_->spec(), seed_);
}

Runner::~Runner() = default;

namespace {

// The stats of a run before its first step: its seed, names and empty counts.
RunStats StartStats(const World& world, std::uint64_t seed) {
  RunStats stats;
  stats.seed = seed;
  stats.label_names = world.LabelNames();
  for (const Channel& c : world.spec().motors) stats.motor_names.push_back(c.name);
  stats.label_counts.resize(stats.label_names.size());
  return stats;
}

// Counts each label's value of one step in window `w` of stats.label_counts
// (negative values count as 0).
void CountLabels(std::span<const int> labels, std::size_t w, RunStats& stats) {
  for (std::size_t l = 0; l < labels.size(); ++l) {
    auto& windows = stats.label_counts[l];
    if (windows.size() <= w) windows.resize(w + 1);
    auto& counts = windows[w];
    const auto v = static_cast<std::size_t>(std::max(labels[l], 0));
    if (counts.size() <= v) counts.resize(v + 1, 0);
    ++counts[v];
  }
}

// The mean of the errors of the last `window` of `steps` steps.
class FinalError {
 public:
  FinalError(std::uint64_t steps, std::size_t window) : steps_(steps), window_(window) {}
  void Add(std::uint64_t t, double error) {
    if (t + window_ < steps_) return;
    sum_ += error;
    ++n_;
  }
  double Mean() const { return n_ ? sum_ / static_cast<double>(n_) : 0.0; }

 private:
  std::uint64_t steps_;
  std::size_t window_;
  double sum_ = 0.0;
  std::uint64_t n_ = 0;
};

}  // namespace

struct Runner::Buffers {
  Buffers(const WorldSpec& spec, std::size_t label_count)
      : s(spec.sensor_dim()), s_next(spec.sensor_dim()), sm(spec.sm_dim()), labels(label_count) {}
  std::vector<float> s, s_next, sm;
  std::vector<int> labels;
  Decision d;
  StepOutcome outcome;  // reused every step
};

LearnResult Runner::Step(std::uint64_t t, Buffers& b) {
  const WorldSpec& spec = world_->spec();
  const auto now = world_->sensors();
  std::copy(now.begin(), now.end(), b.s.begin());
  // The step protocol (common/iac/decider.h), as the selector drives it.
  b.d = decider_->Decide(t, b.s);
  std::copy(b.d.action.begin(), b.d.action.end(), b.sm.begin());
  std::copy(b.s.begin(), b.s.end(), b.sm.begin() + static_cast<std::ptrdiff_t>(spec.motor_dim()));
  world_->Act(b.d.action);
  const auto next = world_->sensors();
  std::copy(next.begin(), next.end(), b.s_next.begin());
  const LearnResult r = learner_->Learn(b.sm, b.s_next, t);
  MakeOutcome(*learner_, r, t, b.outcome);
  decider_->Apply(b.outcome);
  world_->Label(b.d.action, b.s_next, b.labels);
  return r;
}

RunStats Runner::Run(TraceSink* sink, std::atomic<std::uint64_t>* progress) {
  RunStats stats = StartStats(*world_, seed_);
  Buffers b(world_->spec(), stats.label_names.size());
  const std::uint64_t steps = config_.steps;
  FinalError final_error(steps, stats.window);
  const auto t0 = std::chrono::steady_clock::now();
  const bool evaluate = eval_period_ > 0 && evaluator_;
  if (evaluate) evaluator_(0, *learner_);
  for (std::uint64_t t = 0; t < steps; ++t) {
    const LearnResult r = Step(t, b);
    CountLabels(b.labels, static_cast<std::size_t>(t / stats.window), stats);
    final_error.Add(t, r.error);
    if (r.split) stats.splits.push_back(*r.split);
    if (sink) {
      sink->OnStep(StepRow{.step = t,
                           .m = b.d.action,
                           .s = b.s,
                           .s_next = b.s_next,
                           .region = r.region,
                           .error = r.error,
                           .progress = r.progress,
                           .greedy = b.d.greedy,
                           .labels = b.labels});
      if (r.split) sink->OnSplit(*r.split);
    }
    if (evaluate && (t + 1) % eval_period_ == 0) evaluator_(t + 1, *learner_);
    if (progress) progress->fetch_add(1, std::memory_order_relaxed);
  }
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats.steps = steps;
  stats.regions = learner_->partition().leaf_count();
  stats.final_mean_error = final_error.Mean();
  stats.memory_bytes = learner_->MemoryBytes();
  return stats;
}

CsvTraceWriter::CsvTraceWriter(const std::filesystem::path& dir, const WorldSpec& spec,
                               const std::vector<std::string>& label_names) {
  std::filesystem::create_directories(dir);
  trace_ = std::fopen((dir / "trace.csv").c_str(), "w");
  splits_ = std::fopen((dir / "splits.csv").c_str(), "w");
  if (!trace_ || !splits_) {
    if (trace_) std::fclose(trace_);
    if (splits_) std::fclose(splits_);
    throw std::runtime_error("cannot write the trace files in " + dir.string());
  }
  trace_buf_.resize(1 << 20);
  splits_buf_.resize(1 << 16);
  std::setvbuf(trace_, trace_buf_.data(), _IOFBF, trace_buf_.size());
  std::setvbuf(splits_, splits_buf_.data(), _IOFBF, splits_buf_.size());
  std::fprintf(trace_, "step");
  for (const Channel& c : spec.motors) std::fprintf(trace_, ",m_%s", c.name.c_str());
  for (const Channel& c : spec.sensors) std::fprintf(trace_, ",s_%s", c.name.c_str());
  for (const Channel& c : spec.sensors) std::fprintf(trace_, ",next_%s", c.name.c_str());
  std::fprintf(trace_, ",region,error,progress,greedy");
  for (const std::string& l : label_names) std::fprintf(trace_, ",%s", l.c_str());
  std::fprintf(trace_, "\n");
  std::fprintf(splits_, "step,parent,left,right,dim,cut,left_count,right_count\n");
}

CsvTraceWriter::~CsvTraceWriter() {
  std::fclose(trace_);
  std::fclose(splits_);
}

void CsvTraceWriter::OnStep(const StepRow& row) {
  std::fprintf(trace_, "%llu", static_cast<unsigned long long>(row.step));
  for (float v : row.m) std::fprintf(trace_, ",%.9g", static_cast<double>(v));
  for (float v : row.s) std::fprintf(trace_, ",%.9g", static_cast<double>(v));
  for (float v : row.s_next) std::fprintf(trace_, ",%.9g", static_cast<double>(v));
  std::fprintf(trace_, ",%u,%.17g,%.17g,%d", row.region, row.error, row.progress,
               row.greedy ? 1 : 0);
  for (int l : row.labels) std::fprintf(trace_, ",%d", l);
  std::fputc('\n', trace_);
}

void CsvTraceWriter::OnSplit(const SplitEvent& sp) {
  std::fprintf(splits_, "%llu,%u,%u,%u,%u,%.17g,%u,%u\n", static_cast<unsigned long long>(sp.step),
               sp.parent, sp.left, sp.right, sp.dim, sp.cut, sp.left_count, sp.right_count);
}

namespace {

nlohmann::json SplitJson(const SplitEvent& sp, const std::vector<std::string>& dims) {
  return {{"step", sp.step},
          {"parent", sp.parent},
          {"left", sp.left},
          {"right", sp.right},
          {"dim", sp.dim},
          {"dim_name", sp.dim < dims.size() ? dims[sp.dim] : ""},
          {"cut", sp.cut},
          {"left_count", sp.left_count},
          {"right_count", sp.right_count}};
}

nlohmann::json StatsJson(const RunStats& stats, const WorldSpec& spec) {
  std::vector<std::string> dims = stats.motor_names;
  for (const Channel& c : spec.sensors) dims.push_back(c.name);
  nlohmann::json j;
  j["seed"] = stats.seed;
  j["steps"] = stats.steps;
  j["seconds"] = stats.seconds;
  j["steps_per_second"] =
      stats.seconds > 0 ? static_cast<double>(stats.steps) / stats.seconds : 0.0;
  j["regions"] = stats.regions;
  j["splits"] = stats.splits.size();
  j["memory_bytes"] = stats.memory_bytes;
  j["final_mean_error"] = stats.final_mean_error;
  j["first_split"] =
      stats.splits.empty() ? nlohmann::json(nullptr) : SplitJson(stats.splits[0], dims);
  nlohmann::json shares;
  for (std::size_t l = 0; l < stats.label_names.size(); ++l) {
    std::size_t values = 0;
    for (const auto& w : stats.label_counts[l]) values = std::max(values, w.size());
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& w : stats.label_counts[l]) {
      std::uint64_t total = 0;
      for (auto c : w) total += c;
      nlohmann::json row = nlohmann::json::array();
      for (std::size_t v = 0; v < values; ++v) {
        row.push_back(v < w.size() && total ? static_cast<double>(w[v]) / static_cast<double>(total)
                                            : 0.0);
      }
      rows.push_back(row);
    }
    shares[stats.label_names[l]] = {{"window", stats.window}, {"shares", rows}};
  }
  j["label_shares"] = shares;
  return j;
}

}  // namespace

std::string SummaryJson(const Experiment& config, const RunStats& stats) {
  Experiment own = config;
  own.seed = stats.seed;
  own.runs = 1;
  const auto world = MakeWorld(own);
  nlohmann::json j = StatsJson(stats, world->spec());
  j["config"] = nlohmann::json::parse(ToJson(own));
  return j.dump(2);
}

RunStats RunSeedToFolder(const Experiment& config, std::uint64_t seed,
                         const std::filesystem::path& dir, bool write_trace,
                         std::atomic<std::uint64_t>* progress) {
  Runner runner(config, seed);
  std::unique_ptr<CsvTraceWriter> sink;
  if (write_trace) {
    sink =
        std::make_unique<CsvTraceWriter>(dir, runner.world().spec(), runner.world().LabelNames());
  }
  RunStats stats = runner.Run(sink.get(), progress);
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "summary.json") << SummaryJson(config, stats) << "\n";
  return stats;
}

namespace {

// The summary of a batch: its config and each run's summary (without config).
void WriteBatchSummary(const Experiment& config, const std::vector<RunStats>& runs,
                       const std::filesystem::path& file) {
  const auto world = MakeWorld(config);
  nlohmann::json j;
  j["config"] = nlohmann::json::parse(ToJson(config));
  j["runs"] = nlohmann::json::array();
  for (const RunStats& s : runs) j["runs"].push_back(StatsJson(s, world->spec()));
  std::ofstream(file) << j.dump(2) << "\n";
}

}  // namespace

std::vector<RunStats> RunBatch(const Experiment& config, const std::filesystem::path& out,
                               unsigned threads, bool write_trace, bool show_progress) {
  Validate(config);
  const std::uint32_t runs = config.runs;
  std::filesystem::create_directories(out);
  std::vector<RunStats> results(runs);
  const auto job = [&](std::uint32_t i, std::atomic<std::uint64_t>& steps) {
    const std::uint64_t seed = config.seed + i;
    const auto dir = runs == 1 ? out : out / ("seed_" + std::to_string(seed));
    results[i] = RunSeedToFolder(config, seed, dir, write_trace, &steps);
  };
  const ProgressStyle style{.tag = "iac-run", .percent = true};
  const std::uint64_t total = static_cast<std::uint64_t>(runs) * config.steps;
  ThrowIfAnyFailed(RunJobs(runs, threads, total, job, show_progress ? &style : nullptr),
                   config.seed);
  if (runs > 1) WriteBatchSummary(config, results, out / "summary.json");
  return results;
}

}  // namespace iac
