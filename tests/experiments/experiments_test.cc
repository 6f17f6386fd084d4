// iac-experiment's pieces on hand-made data: the number formats, the batch
// measures, the study's settings, the toy-room report's per-run files and
// `analyse` on a hand-written trace.
#include "services/experiments/experiments.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "services/experiments/format.h"
#include "services/experiments/study.h"
#include "services/experiments/study_jobs.h"
#include "services/experiments/study_report.h"
#include "services/experiments/summary.h"
#include "services/experiments/toy_room_report.h"

namespace iac::experiments {
namespace {

std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// A fresh, empty folder under the temporary directory.
std::filesystem::path FreshDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Two toy-room runs worked by hand (default ToyRules, period 100):
// - seed 1: f2 MSE 0.004 at all 12 evaluations; zones f3 for 500 steps,
//   then f2 for 500 (the shift, one f2 window: not sustained);
// - seed 2: MSE 0.02, 0.01, then 0.002 ten times; zone f1 throughout.
std::vector<RunRecord> HandMadeToyRuns() {
  RunRecord a, b;
  a.seed = 1;
  a.seconds = 1.5;
  a.mse.assign(12, 0.004);
  a.zone.assign(500, 2);
  a.zone.insert(a.zone.end(), 500, 1);
  b.seed = 2;
  b.seconds = 0.5;
  b.mse = {0.02, 0.01};
  b.mse.insert(b.mse.end(), 10, 0.002);
  b.zone.assign(1000, 0);
  return {a, b};
}

TEST(FormatTest, HandWorkedNumbers) {
  // Tests the tables' number formats on values worked by hand.
  EXPECT_DOUBLE_EQ(Mean({1, 2, 3}), 2.0);
  EXPECT_TRUE(std::isnan(Mean({})));
  EXPECT_DOUBLE_EQ(Std({1, 2, 3}), 1.0);
  EXPECT_DOUBLE_EQ(Std({5}), 0.0);
  EXPECT_TRUE(std::isnan(Std({})));
  EXPECT_EQ(F(0.123456, 3), "0.123");
  EXPECT_EQ(F(4583.2), "4583");
  EXPECT_EQ(F(NAN), "–");
  EXPECT_EQ(Pct(0.254), "25 %");
  EXPECT_EQ(Pct(NAN), "–");
  EXPECT_EQ(MeanStd({1, 2, 3}), "2 ± 1");
  EXPECT_EQ(MeanStd({}), "–");
  EXPECT_EQ(Shares3(0.25, 0.5, 0.125), "0.25/0.50/0.12");
}

TEST(SummaryTest, ToyBatchHandWorked) {
  // Tests SummariseToy on the two hand-made runs: plateaus (relative rule at
  // evaluation 0 and 2; the paper's rule at 0 for both), MSE levels, the mean
  // curve, the shift shares and the zone shares.
  const ToyRules rules;
  const ToySummary s = SummariseToy("IAC", HandMadeToyRuns(), rules, 1.0 / 3, 100);
  EXPECT_EQ(s.name, "IAC");
  EXPECT_EQ(s.runs, 2u);
  EXPECT_EQ(s.plateau_t, (std::vector<double>{0, 200}));
  ASSERT_EQ(s.plateau_mse.size(), 2u);
  EXPECT_DOUBLE_EQ(s.plateau_mse[0], 0.004);
  EXPECT_DOUBLE_EQ(s.plateau_mse[1], 0.002);
  // The paper's rule (5 points, variance < 1e-4): run 2's first five points
  // have a variance of 5.056e-5, their mean is 0.0072.
  EXPECT_EQ(s.paper_t, (std::vector<double>{0, 0}));
  ASSERT_EQ(s.paper_mse.size(), 2u);
  EXPECT_NEAR(s.paper_mse[1], 0.0072, 1e-12);
  // Levels 0.01, 0.005, 0.003, 0.002.
  ASSERT_EQ(s.level_t.size(), 4u);
  EXPECT_EQ(s.level_t[0], (std::vector<double>{0, 100}));
  EXPECT_EQ(s.level_t[1], (std::vector<double>{0, 200}));
  EXPECT_EQ(s.level_t[2], (std::vector<double>{200}));
  EXPECT_EQ(s.level_t[3], (std::vector<double>{200}));
  EXPECT_EQ(s.final_mse, (std::vector<double>{0.004, 0.002}));
  ASSERT_EQ(s.mean_curve.size(), 12u);
  EXPECT_DOUBLE_EQ(MseAt(s, 0, 100), 0.012);
  EXPECT_DOUBLE_EQ(MseAt(s, 1150, 100), 0.003);
  EXPECT_TRUE(std::isnan(MseAt(s, 1200, 100)));
  EXPECT_DOUBLE_EQ(s.shift, 0.5);
  EXPECT_DOUBLE_EQ(s.sustained, 0.0);
  // From step 500 on: 500 steps of f2 (run 1) and 500 of f1 (run 2).
  EXPECT_DOUBLE_EQ(s.f1, 0.5);
  EXPECT_DOUBLE_EQ(s.f2, 0.5);
  EXPECT_DOUBLE_EQ(s.f3, 0.0);
  ASSERT_EQ(s.shares_over_time.size(), 1u);
  EXPECT_DOUBLE_EQ(s.shares_over_time[0][0], 0.5);
  EXPECT_DOUBLE_EQ(s.shares_over_time[0][1], 0.25);
  EXPECT_DOUBLE_EQ(s.shares_over_time[0][2], 0.25);
  EXPECT_DOUBLE_EQ(s.seconds, 2.0);
  EXPECT_EQ(ZoneSharesText(s, 1), "0.50/0.25/0.25");
}

TEST(SummaryTest, TypicalRunIsTheFirstCompleteOne) {
  // Tests the choice of the playground's typical run: the first run with the
  // complete scenario, else the first run.
  PlaySummary s;
  s.per_run.resize(4);
  EXPECT_EQ(TypicalRun(s), 0u);
  s.per_run[2].complete = true;
  s.per_run[3].complete = true;
  EXPECT_EQ(TypicalRun(s), 2u);
  EXPECT_EQ(TypicalRun(PlaySummary{}), 0u);
}

TEST(StudyTest, SettingsHaveUniqueNamesAndValidOverrides) {
  // Tests the study's list: study.json keys its entries by name, so names
  // are unique; every setting runs on some world, and its overrides give a
  // valid config on each world it runs on (no ConfigError).
  const auto settings = Settings();
  EXPECT_EQ(settings.size(), 40u);
  std::set<std::string> names;
  for (const Setting& s : settings) {
    EXPECT_TRUE(names.insert(s.name).second) << s.name;
    EXPECT_TRUE(s.toy || s.playground) << s.name;
    for (const char* world : {"toy_room", "playground"}) {
      if (world == std::string("toy_room") ? !s.toy : !s.playground) continue;
      std::vector<std::string> sets = s.sets;
      sets.push_back(std::string("world=") + world);
      EXPECT_NO_THROW(Resolve(CommonOptions{}, sets)) << s.name << " on " << world;
    }
  }
  EXPECT_EQ(settings.front().name, "paper");
  EXPECT_TRUE(names.count("theta=200 tau=100 eps=0.05 (preset toy-shift)"));
  StudyPlan plan;
  plan.only = "eps=0.6";
  EXPECT_TRUE(Selected(plan, {.group = "epsilon", .name = "eps=0.6", .sets = {}}));
  EXPECT_FALSE(Selected(plan, {.group = "epsilon", .name = "eps=0.15", .sets = {}}));
  EXPECT_TRUE(Selected(StudyPlan{}, settings.front()));
}

TEST(ToyRoomReportTest, PerRunFilesFromHandMadeData) {
  // Tests that the report is written from plain data alone (nothing runs):
  // the per-run CSV files of the two hand-made runs under one policy, and
  // results.json's header.
  ToyRoomData d;
  d.plan.runs = 2;
  d.plan.steps = 1000;
  d.plan.first_seed = 1;
  d.test_size = 500;
  d.batches.push_back({.policy = "IAC", .runs = HandMadeToyRuns(), .wall_seconds = 3.0});
  std::vector<ToySummary> sums{
      SummariseToy("IAC", d.batches[0].runs, d.plan.rules, 1.0 / 3, d.plan.eval_period)};
  const auto dir = FreshDir("iac_toy_report_test");
  const std::string md = WriteToyRoomReport(d, sums, dir);
  EXPECT_EQ(md, ReadFile(dir / "results.md"));
  EXPECT_NE(md.find("seeds 1-2, 1000 actions each; f2 test set of 500 transitions"),
            std::string::npos);
  EXPECT_EQ(ReadFile(dir / "runs.csv"),
            "policy,seed,plateau_step,plateau_mse,paper_rule_step,paper_rule_mse,final_mse,shift,"
            "sustained_shift,first_focus,f1_share\n"
            "IAC,1,0,0.004,0,0.004,0.004,1,0,2,0\n"
            "IAC,2,200,0.002,0,0.0072,0.002,0,0,0,1\n");
  const std::string gen = ReadFile(dir / "generalisation.csv");
  EXPECT_EQ(std::count(gen.begin(), gen.end(), '\n'), 1 + 12 + 12);
  EXPECT_EQ(gen.substr(0, gen.find('\n', 25) + 1), "policy,seed,step,mse\nIAC,1,0,0.004\n");
  const std::string zones = ReadFile(dir / "zone_shares.csv");
  EXPECT_NE(zones.find("IAC,1,500,0.0000,1.0000,0.0000\n"), std::string::npos);
  EXPECT_NE(zones.find("IAC,2,750,1.0000,0.0000,0.0000\n"), std::string::npos);
  // The MSE table lists each time once: t = 1000 is also the last step here.
  EXPECT_NE(md.find("| policy | t=1000 |\n|---|---|\n| IAC |"), std::string::npos) << md;
  const auto j = nlohmann::json::parse(ReadFile(dir / "results.json"));
  EXPECT_EQ(j["runs"], 2);
  EXPECT_EQ(j["policies"]["IAC"]["wall_seconds"], 3.0);
  EXPECT_EQ(j["policies"]["IAC"]["shift_share"], 0.5);
  std::filesystem::remove_all(dir);
}

TEST(ToyRoomReportTest, TheMseTableListsEachTimeOnce) {
  // Tests the times of results.md's MSE table: a --quick batch of 3000
  // steps lists t = 3000 once; those after the last step are left out.
  EXPECT_EQ(MseTableTimes(3000), (std::vector<std::uint64_t>{1000, 3000}));
  EXPECT_EQ(MseTableTimes(15000), (std::vector<std::uint64_t>{1000, 3000, 5000, 10000, 15000}));
  EXPECT_EQ(MseTableTimes(10000), (std::vector<std::uint64_t>{1000, 3000, 5000, 10000}));
  EXPECT_EQ(MseTableTimes(500), (std::vector<std::uint64_t>{500}));
}

TEST(StudyReportTest, TheMseColumnsListEachTimeOnce) {
  // Tests study.md's toy-room table for a --quick study (2000 steps): one
  // MSE column, t = 2000, in the header and in the row; a 10000-step study
  // has t = 2000, 5000, 10000.
  EXPECT_EQ(StudyMseTimes(2000), (std::vector<std::uint64_t>{2000}));
  EXPECT_EQ(StudyMseTimes(10000), (std::vector<std::uint64_t>{2000, 5000, 10000}));
  StudyPlan plan;
  plan.toy_runs = 2;
  plan.toy_steps = 2000;
  const ToySummary s = SummariseToy("IAC", HandMadeToyRuns(), plan.rules, 1.0 / 3, 100);
  StudyReport report(plan);
  report.Add({.group = "epsilon", .name = "eps=0.6", .sets = {}},
             {.toy = ToyOutcome{s, s}, .playground = std::nullopt});
  const auto dir = FreshDir("iac_study_report_test");
  const std::string md = report.WriteFinal(dir, 1.0);
  EXPECT_NE(md.find("per 2000 steps | f2 MSE t=2000: setting / RANDOM | steps to MSE"),
            std::string::npos)
      << md;
  EXPECT_EQ(md.find("t=5000"), std::string::npos) << md;
  // Both have the table's 8 columns: the header's separator and the row.
  EXPECT_NE(md.find("\n|---|---|---|---|---|---|---|---|\n| epsilon |"), std::string::npos) << md;
  std::filesystem::remove_all(dir);
}

TEST(StudyJobsTest, ResultFilesGiveBackEveryNumberExactly) {
  // Tests a job's result file (study_results.h): doubles that a rounded
  // printout would change (0.1 + 0.2, 1/3, the smallest subnormal, the
  // largest double) and every label come back bit for bit; a file of
  // another job's seeds, or a missing one, is refused naming the field.
  JobResult r;
  r.job = 3;
  r.config.steps = 4;
  r.first_seed = 7;
  r.runs = 2;
  r.eval_period = 2;
  r.evaluated = true;
  r.wall_seconds = 0.25;
  const std::vector<double> hard{0.1 + 0.2, 1.0 / 3, 4.9406564584124654e-324,
                                 1.7976931348623157e308};
  r.records.push_back({.seed = 7,
                       .seconds = 1.0 / 7,
                       .regions = 5,
                       .zone = {0, 2, 1, 1},
                       .kind = {},
                       .gaze = {},
                       .bite = {},
                       .bash = {},
                       .area = {},
                       .door = {},
                       .open_room = {},
                       .mse = hard,
                       .splits = 3,
                       .single_cuts = 1});
  r.records.push_back({.seed = 8,
                       .seconds = 0,
                       .regions = 1,
                       .zone = {},
                       .kind = {2, 0, 1, 0},
                       .gaze = {1, 1, 0, 2},
                       .bite = {0, 1, 0, 0},
                       .bash = {1, 0, 0, 0},
                       .area = {0, 1, 1, 0},
                       .door = {1, 1, 0, 0},
                       .open_room = {0, 1, 0, 0},
                       .mse = {},
                       .splits = 0,
                       .single_cuts = 0});
  const auto dir = FreshDir("iac_study_jobs_test");
  WriteJobResult(dir / "job-3.json", r);
  JobResult want = r;
  want.records.clear();
  const JobResult back = ReadJobResult(dir / "job-3.json", want);
  ASSERT_EQ(back.records.size(), 2u);
  EXPECT_EQ(back.wall_seconds, 0.25);
  for (std::size_t i = 0; i < hard.size(); ++i) EXPECT_EQ(back.records[0].mse[i], hard[i]) << i;
  EXPECT_EQ(back.records[0].seconds, 1.0 / 7);
  EXPECT_EQ(back.records[0].zone, r.records[0].zone);
  EXPECT_EQ(back.records[0].regions, 5u);
  EXPECT_TRUE(back.records[0].kind.empty());
  EXPECT_EQ(back.records[1].gaze, r.records[1].gaze);
  EXPECT_EQ(back.records[1].bash, r.records[1].bash);
  EXPECT_TRUE(back.records[1].mse.empty());
  EXPECT_EQ(back.records[0].splits, 3u);
  EXPECT_EQ(back.records[0].single_cuts, 1u);
  EXPECT_EQ(back.records[1].door, r.records[1].door);
  EXPECT_EQ(back.records[1].open_room, r.records[1].open_room);
  want.first_seed = 9;
  try {
    ReadJobResult(dir / "job-3.json", want);
    ADD_FAILURE() << "another job's seeds were read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("job-3.json: first_seed: is 7, the plan's job has 9"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ReadJobResult(dir / "job-4.json", want), std::runtime_error);
  std::filesystem::remove_all(dir);
}

TEST(StudyJobsTest, JobsCutEachBatchIntoBlocksOfSeeds) {
  // Tests the job list of eps=0.6 alone, 3 toy-room and 1 playground runs
  // from seed 5, 2 seeds a job: the setting's toy batch (seeds 5-6, 7),
  // RANDOM beside it (5-6, 7), the playground batch (5): 5 jobs; the toy
  // jobs are evaluated, the playground's not. A job's command quotes what
  // the shell would split.
  StudyOptions o;
  o.out = "/tmp/iac study out";
  o.only = "eps=0.6";
  o.toy_runs = 3;
  o.playground_runs = 1;
  o.toy_steps = o.playground_steps = 100;
  o.seed = 5;
  o.job_runs = 2;
  const JobPlan jp = PlanJobs(PlanStudy(o));
  ASSERT_EQ(jp.batches.size(), 3u);
  EXPECT_EQ(jp.batches[1].config.policy.kind, PolicyKind::kRandom);
  EXPECT_EQ(jp.batches[2].config.world, WorldKind::kPlayground);
  ASSERT_EQ(jp.jobs.size(), 5u);
  const std::vector<std::pair<std::uint64_t, std::uint32_t>> seeds{
      {5, 2}, {7, 1}, {5, 2}, {7, 1}, {5, 1}};
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(jp.jobs[i].second.job, i + 1);
    EXPECT_EQ(jp.jobs[i].first, i / 2);
    EXPECT_EQ(jp.jobs[i].second.first_seed, seeds[i].first) << i;
    EXPECT_EQ(jp.jobs[i].second.runs, seeds[i].second) << i;
    EXPECT_EQ(jp.jobs[i].second.evaluated, i < 4) << i;
  }
  const std::string line = JobCommand(o, 4);
  EXPECT_NE(line.find(" study -o '/tmp/iac study out' --seed 5 --toy-runs 3 --toy-steps 100 "
                      "--playground-runs 1 --playground-steps 100 -j 1 --job-runs 2 --only "
                      "eps=0.6 --job 4"),
            std::string::npos)
      << line;
  EXPECT_EQ(JobResultPath("/x", 4), std::filesystem::path("/x/runs/job-4.json"));
}

TEST(AnalyseTest, HandWrittenTraces) {
  // Tests `analyse` on hand-written trace.csv files: a toy-room trace of 500
  // steps of f3 then 500 of f2 shifts (shift.json); a row with a missing
  // field and a trace without label columns are refused.
  const auto dir = FreshDir("iac_analyse_test");
  {
    std::ofstream t(dir / "trace.csv");
    t << "step,error,zone\n";
    for (int i = 0; i < 1000; ++i) t << i << ",0.1," << (i < 500 ? 2 : 1) << "\n";
  }
  EXPECT_EQ(Analyse(dir), 0);
  const auto j = nlohmann::json::parse(ReadFile(dir / "shift.json"));
  EXPECT_EQ(j["steps"], 1000);
  EXPECT_EQ(j["first_focus"], 2);
  EXPECT_EQ(j["first_f3_window"], 0);
  EXPECT_EQ(j["first_f2_after_f3_window"], 1);
  EXPECT_EQ(j["shift"], true);
  {
    std::ofstream t(dir / "trace.csv");
    t << "step,error,zone\n0,0.1,2\n1,0.1\n";
  }
  EXPECT_THROW(Analyse(dir), std::runtime_error);
  {
    std::ofstream t(dir / "trace.csv");
    t << "step,error\n0,0.1\n";
  }
  EXPECT_THROW(Analyse(dir), std::runtime_error);
  std::filesystem::remove_all(dir);
  EXPECT_THROW(Analyse(dir), std::runtime_error);
}

}  // namespace
}  // namespace iac::experiments
