#include "common/runner/runner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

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

}  // namespace
}  // namespace iac
