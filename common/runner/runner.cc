#include "common/runner/runner.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

namespace iac {

Runner::Runner(const Experiment& config, std::uint64_t seed) : config_(config), seed_(seed) {
  Validate(config_);
  world_ = MakeWorld(config_);
  world_->Reset(seed_);
  learner_ =
      std::make_unique<Learner>(world_->spec(), config_.expert, config_.regions, config_.progress);
  decider_ =
      std::make_unique<Decider>(config_.policy, config_.progress, world_->spec(), seed_);
}

Runner::~Runner() = default;

RunStats Runner::Run(TraceSink* sink, std::atomic<std::uint64_t>* progress) {
  const WorldSpec& spec = world_->spec();
  RunStats stats;
  stats.seed = seed_;
  stats.label_names = world_->LabelNames();
  for (const Channel& c : spec.motors) stats.motor_names.push_back(c.name);
  stats.label_counts.resize(stats.label_names.size());

  std::vector<float> s(spec.sensor_dim()), s_next(spec.sensor_dim()), sm(spec.sm_dim());
  std::vector<int> labels(stats.label_names.size());
  const std::uint64_t steps = config_.steps;
  const std::size_t window = stats.window;
  double error_sum = 0.0;
  std::uint64_t error_n = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const bool evaluate = eval_period_ > 0 && evaluator_;
  if (evaluate) evaluator_(0, *learner_);
  for (std::uint64_t t = 0; t < steps; ++t) {
    const auto now = world_->sensors();
    std::copy(now.begin(), now.end(), s.begin());
    // The step protocol (common/iac/decider.h), as the selector drives it.
    const Decision& d = decider_->Decide(t, s);
    std::copy(d.action.begin(), d.action.end(), sm.begin());
    std::copy(s.begin(), s.end(), sm.begin() + static_cast<std::ptrdiff_t>(spec.motor_dim()));
    world_->Act(d.action);
    const auto next = world_->sensors();
    std::copy(next.begin(), next.end(), s_next.begin());
    const LearnResult r = learner_->Learn(sm, s_next, t);
    decider_->Apply(MakeOutcome(*learner_, r, t));

    world_->Label(d.action, s_next, labels);
    const std::size_t w = static_cast<std::size_t>(t / window);
    for (std::size_t l = 0; l < labels.size(); ++l) {
      auto& windows = stats.label_counts[l];
      if (windows.size() <= w) windows.resize(w + 1);
      auto& counts = windows[w];
      const auto v = static_cast<std::size_t>(std::max(labels[l], 0));
      if (counts.size() <= v) counts.resize(v + 1, 0);
      ++counts[v];
    }
    if (t + window >= steps) {
      error_sum += r.error;
      ++error_n;
    }
    if (r.split) stats.splits.push_back(*r.split);
    if (sink) {
      StepRow row{.step = t,
                  .m = d.action,
                  .s = s,
                  .s_next = s_next,
                  .region = r.region,
                  .error = r.error,
                  .progress = r.progress,
                  .greedy = d.greedy,
                  .labels = labels};
      sink->OnStep(row);
      if (r.split) sink->OnSplit(*r.split);
    }
    if (evaluate && (t + 1) % eval_period_ == 0) evaluator_(t + 1, *learner_);
    if (progress) progress->fetch_add(1, std::memory_order_relaxed);
  }
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats.steps = steps;
  stats.regions = learner_->partition().leaf_count();
  stats.final_mean_error = error_n ? error_sum / static_cast<double>(error_n) : 0.0;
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
  const auto world = MakeWorld(config);
  nlohmann::json j = StatsJson(stats, world->spec());
  j["config"] = nlohmann::json::parse(ToJson(config));
  return j.dump(2);
}

std::vector<RunStats> RunBatch(const Experiment& config, const std::filesystem::path& out,
                               unsigned threads, bool write_trace, bool show_progress) {
  Validate(config);
  const std::uint32_t runs = config.runs;
  threads = std::max(1u, std::min<unsigned>(threads, runs));
  std::filesystem::create_directories(out);
  std::vector<RunStats> results(runs);
  std::vector<std::string> errors(runs);
  std::atomic<std::uint32_t> next{0};
  std::atomic<std::uint64_t> done_steps{0};
  std::atomic<std::uint32_t> done_runs{0};
  const std::uint64_t total = static_cast<std::uint64_t>(runs) * config.steps;

  auto dir_of = [&](std::uint64_t seed) {
    return runs == 1 ? out : out / ("seed_" + std::to_string(seed));
  };
  auto worker = [&] {
    for (;;) {
      const std::uint32_t i = next.fetch_add(1);
      if (i >= runs) return;
      const std::uint64_t seed = config.seed + i;
      try {
        Runner runner(config, seed);
        std::unique_ptr<CsvTraceWriter> sink;
        if (write_trace) {
          sink = std::make_unique<CsvTraceWriter>(dir_of(seed), runner.world().spec(),
                                                  runner.world().LabelNames());
        }
        results[i] = runner.Run(sink.get(), &done_steps);
        std::filesystem::create_directories(dir_of(seed));
        std::ofstream(dir_of(seed) / "summary.json") << SummaryJson(config, results[i]) << "\n";
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
      done_runs.fetch_add(1);
    }
  };

  std::vector<std::thread> pool;
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(worker);
  if (show_progress) {
    const bool tty = isatty(STDERR_FILENO) != 0;
    const auto t0 = std::chrono::steady_clock::now();
    const auto period = std::chrono::milliseconds(tty ? 250 : 2000);
    auto last = t0;
    bool finished = false;
    while (!finished) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      finished = done_runs.load() >= runs;
      const auto now = std::chrono::steady_clock::now();
      if (!finished && now - last < period) continue;
      last = now;
      const double secs = std::chrono::duration<double>(now - t0).count();
      const std::uint64_t d = done_steps.load();
      std::fprintf(stderr, "%s[iac-run] runs %u/%u  steps %llu/%llu (%.0f%%)  %.0f steps/s%s",
                   tty ? "\r" : "", done_runs.load(), runs, static_cast<unsigned long long>(d),
                   static_cast<unsigned long long>(total),
                   total ? 100.0 * static_cast<double>(d) / static_cast<double>(total) : 100.0,
                   secs > 0 ? static_cast<double>(d) / secs : 0.0, tty ? "" : "\n");
    }
    if (tty) std::fprintf(stderr, "\n");
  }
  for (auto& th : pool) th.join();
  for (std::uint32_t i = 0; i < runs; ++i) {
    if (!errors[i].empty()) {
      throw std::runtime_error("run with seed " + std::to_string(config.seed + i) +
                               " failed: " + errors[i]);
    }
  }
  if (runs > 1) {
    const auto world = MakeWorld(config);
    nlohmann::json j;
    j["config"] = nlohmann::json::parse(ToJson(config));
    j["runs"] = nlohmann::json::array();
    for (const RunStats& s : results) j["runs"].push_back(StatsJson(s, world->spec()));
    std::ofstream(out / "summary.json") << j.dump(2) << "\n";
  }
  return results;
}

}  // namespace iac
