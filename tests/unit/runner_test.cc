#include "common/runner/runner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "common/runner/pool.h"

namespace iac {
namespace {

// Keeps every step and split as text, to compare runs exactly.
class Capture final : public TraceSink {
 public:
  void OnStep(const StepRow& r) override {
    std::ostringstream o;
    o.precision(17);
    o << r.step;
    for (float v : r.m) o << ',' << v;
    for (float v : r.s) o << ',' << v;
    for (float v : r.s_next) o << ',' << v;
    o << ',' << r.region << ',' << r.error << ',' << r.progress << ',' << r.greedy;
    rows.push_back(o.str());
  }
  void OnSplit(const SplitEvent& s) override { splits.push_back(s); }
  std::vector<std::string> rows;
  std::vector<SplitEvent> splits;
};

Capture RunOnce(const Experiment& c, std::uint64_t seed) {
  Capture cap;
  Runner(c, seed).Run(&cap);
  return cap;
}

TEST(RunnerTest, SameSeedAndConfigGiveTheSameTrace) {
  // Tests determinism: two runs of one seed agree on every step and split,
  // for both worlds and every policy; another seed differs.
  for (const char* world : {"toy_room", "playground"}) {
    for (PolicyKind k :
         {PolicyKind::kIac, PolicyKind::kMax, PolicyKind::kRandom, PolicyKind::kGlobalProgress}) {
      Experiment c;
      c.world = ParseWorldKind(world);
      c.steps = 1200;
      c.policy.kind = k;
      const Capture a = RunOnce(c, 3), b = RunOnce(c, 3), other = RunOnce(c, 4);
      ASSERT_EQ(a.rows.size(), 1200u);
      EXPECT_EQ(a.rows, b.rows) << world;
      EXPECT_EQ(a.splits, b.splits) << world;
      EXPECT_NE(a.rows, other.rows) << world;
    }
  }
}

TEST(RunnerTest, ToyRoomFirstSplitIsOnFrequencyAtAZoneBorder) {
  // Tests the paper's §6.4 observation with its parameters, over 10 seeds:
  // the first split (at T + 1 = 251 exemplars) cuts the frequency near a
  // zone border, and f1 gets under a third of the time after step 1000.
  // Measured over 100 seeds: always the frequency, within 0.05 of a border
  // in 82 of them (docs/results-core.md); seeds 1-10 give 9 of 10.
  Experiment c;
  c.steps = 5000;
  int near = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Runner runner(c, seed);
    const RunStats st = runner.Run(nullptr);
    ASSERT_FALSE(st.splits.empty());
    const SplitEvent& first = st.splits.front();
    EXPECT_EQ(first.step, 250u) << "seed " << seed;
    EXPECT_EQ(first.dim, 2u) << "seed " << seed;  // (l, r, f, d): f
    const double border = std::min(std::abs(first.cut - 1.0 / 3), std::abs(first.cut - 2.0 / 3));
    EXPECT_LT(border, 0.1) << "seed " << seed << " cut " << first.cut;
    near += border < 0.05;
    std::uint64_t f1 = 0, all = 0;
    const auto& zone = st.label_counts[0];
    for (std::size_t w = 2; w < zone.size(); ++w) {
      f1 += zone[w][0];
      for (auto n : zone[w]) all += n;
    }
    EXPECT_LT(static_cast<double>(f1) / static_cast<double>(all), 1.0 / 3) << "seed " << seed;
  }
  EXPECT_GE(near, 8);
}

TEST(RunnerTest, BatchWritesTraceSplitsAndSummary) {
  // Tests the output folder of a two-run batch: a trace row per step, the
  // split history matching the summary, and the summary's JSON.
  Experiment c;
  c.steps = 600;
  c.runs = 2;
  const auto dir = std::filesystem::temp_directory_path() / "iac_runner_test";
  std::filesystem::remove_all(dir);
  const auto stats = RunBatch(c, dir, 2, true, false);
  ASSERT_EQ(stats.size(), 2u);
  for (std::uint64_t seed : {1u, 2u}) {
    const auto run = dir / ("seed_" + std::to_string(seed));
    std::ifstream trace(run / "trace.csv");
    std::string line;
    std::getline(trace, line);
    EXPECT_EQ(line,
              "step,m_left,m_right,m_frequency,s_distance,next_distance,region,error,progress,"
              "greedy,zone");
    std::size_t rows = 0;
    while (std::getline(trace, line)) ++rows;
    EXPECT_EQ(rows, 600u);
    std::ifstream splits(run / "splits.csv");
    std::size_t split_rows = 0;
    std::getline(splits, line);
    while (std::getline(splits, line)) ++split_rows;
    EXPECT_EQ(split_rows, stats[seed - 1].splits.size());
    EXPECT_TRUE(std::filesystem::exists(run / "summary.json"));
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "summary.json"));
  std::filesystem::remove_all(dir);
}

std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// A run's summary.json without its timings (which are measurements).
nlohmann::json SummaryWithoutTimes(const std::filesystem::path& p) {
  nlohmann::json j = nlohmann::json::parse(ReadFile(p));
  j.erase("seconds");
  j.erase("steps_per_second");
  return j;
}

TEST(RunnerTest, BatchRecordsEachRunsSeedAndEqualsItsSingleRun) {
  // Tests a batch of 3 runs from seed 5: summary.json lists seeds 5, 6, 7
  // under the batch's config; each run's own summary.json names its seed
  // (and runs 1) in its config; each run's trace, splits, summary and stats
  // equal those of the run of that seed alone.
  Experiment c;
  c.steps = 700;
  c.seed = 5;
  c.runs = 3;
  const auto dir = std::filesystem::temp_directory_path() / "iac_runner_seed_test";
  std::filesystem::remove_all(dir);
  const auto batch = RunBatch(c, dir / "batch", 2, true, false);
  ASSERT_EQ(batch.size(), 3u);
  const auto summary = nlohmann::json::parse(ReadFile(dir / "batch" / "summary.json"));
  EXPECT_EQ(summary["config"]["seed"], 5);
  EXPECT_EQ(summary["config"]["runs"], 3);
  ASSERT_EQ(summary["runs"].size(), 3u);
  for (std::uint64_t i = 0; i < 3; ++i) {
    const std::uint64_t seed = 5 + i;
    EXPECT_EQ(summary["runs"][i]["seed"], seed);
    Experiment one = c;
    one.seed = seed;
    one.runs = 1;
    const auto single_dir = dir / ("single_" + std::to_string(seed));
    const auto single = RunBatch(one, single_dir, 1, true, false);
    ASSERT_EQ(single.size(), 1u);
    const RunStats& a = batch[i];
    const RunStats& b = single[0];
    EXPECT_EQ(a.seed, seed);
    EXPECT_EQ(b.seed, seed);
    EXPECT_EQ(a.splits, b.splits);
    EXPECT_EQ(a.regions, b.regions);
    EXPECT_EQ(a.label_counts, b.label_counts);
    EXPECT_EQ(a.final_mean_error, b.final_mean_error);
    EXPECT_EQ(a.memory_bytes, b.memory_bytes);
    const auto run_dir = dir / "batch" / ("seed_" + std::to_string(seed));
    EXPECT_EQ(ReadFile(run_dir / "trace.csv"), ReadFile(single_dir / "trace.csv"));
    EXPECT_EQ(ReadFile(run_dir / "splits.csv"), ReadFile(single_dir / "splits.csv"));
    const auto own = SummaryWithoutTimes(run_dir / "summary.json");
    EXPECT_EQ(own["seed"], seed);
    EXPECT_EQ(own["config"]["seed"], seed);
    EXPECT_EQ(own["config"]["runs"], 1);
    EXPECT_EQ(own, SummaryWithoutTimes(single_dir / "summary.json"));
  }
  // Different seeds gave different runs (the comparison above can fail).
  EXPECT_NE(ReadFile(dir / "batch" / "seed_5" / "trace.csv"),
            ReadFile(dir / "batch" / "seed_6" / "trace.csv"));
  std::filesystem::remove_all(dir);
}

TEST(PoolTest, RunsEveryIndexOnceAndKeepsEachError) {
  // Tests RunJobs on 3 threads over 20 jobs: every index runs exactly once,
  // and the jobs that throw (the multiples of 7) leave their message at their
  // index, the others nothing; ThrowIfAnyFailed names the first one's seed.
  std::mutex m;
  std::multiset<std::uint32_t> seen;
  const auto errors = RunJobs(
      20, 3, 0,
      [&](std::uint32_t i, std::atomic<std::uint64_t>& steps) {
        {
          std::lock_guard<std::mutex> lock(m);
          seen.insert(i);
        }
        steps.fetch_add(i);
        if (i % 7 == 0) throw std::runtime_error("job " + std::to_string(i));
      },
      nullptr);
  ASSERT_EQ(errors.size(), 20u);
  EXPECT_EQ(seen.size(), 20u);
  for (std::uint32_t i = 0; i < 20; ++i) {
    EXPECT_EQ(seen.count(i), 1u) << i;
    EXPECT_EQ(errors[i], i % 7 == 0 ? "job " + std::to_string(i) : "") << i;
  }
  EXPECT_THROW(ThrowIfAnyFailed(errors, 10), std::runtime_error);
  try {
    ThrowIfAnyFailed(errors, 10);
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "run with seed 10 failed: job 0");
  }
  EXPECT_NO_THROW(ThrowIfAnyFailed(std::vector<std::string>(4), 1));
}

TEST(PoolTest, ProgressLineHandWorked) {
  // Tests the progress line: 250 of 1000 steps in 0.5 s is 500 steps/s and
  // 25 %; on a terminal the line starts with \r and has no newline.
  const ProgressStyle with{.tag = "iac-run", .percent = true};
  EXPECT_EQ(ProgressLine(with, false, 1, 4, 250, 1000, 0.5),
            "[iac-run] runs 1/4  steps 250/1000 (25%)  500 steps/s\n");
  const ProgressStyle without{.tag = "toy-room IAC"};
  EXPECT_EQ(ProgressLine(without, true, 4, 4, 1000, 1000, 0.0),
            "\r[toy-room IAC] runs 4/4  steps 1000/1000  0 steps/s");
  EXPECT_EQ(ProgressLine(with, false, 0, 0, 0, 0, 1.0),
            "[iac-run] runs 0/0  steps 0/0 (100%)  0 steps/s\n");
}

}  // namespace
}  // namespace iac
