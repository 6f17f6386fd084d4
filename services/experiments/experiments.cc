// The commands: each plans, runs, measures and reports, in that order.
#include "services/experiments/experiments.h"

#include <chrono>
#include <cstdio>

#include "services/experiments/format.h"
#include "services/experiments/playground.h"
#include "services/experiments/playground_report.h"
#include "services/experiments/study.h"
#include "services/experiments/study_jobs.h"
#include "services/experiments/study_report.h"
#include "services/experiments/toy_room.h"
#include "services/experiments/toy_room_report.h"

namespace iac::experiments {

Experiment Resolve(const CommonOptions& o, const std::vector<std::string>& more) {
  std::vector<std::string> sets = o.sets;
  sets.insert(sets.end(), more.begin(), more.end());
  return LoadExperiment(
      o.config_file.empty() ? std::nullopt : std::optional<std::filesystem::path>(o.config_file),
      sets);
}

int ToyRoomExperiment(const ToyRoomOptions& o) {
  const ToyRoomPlan plan = PlanToyRoom(o);
  std::filesystem::create_directories(o.out);
  const ToyRoomData data = RunToyRoom(plan, o.out);
  std::vector<ToySummary> sums;
  for (const PolicyBatch& b : data.batches) {
    sums.push_back(SummariseToy(b.policy, b.runs, plan.rules, plan.base.toy_room.unlearnable_share,
                                plan.eval_period));
  }
  const std::string md = WriteToyRoomReport(data, sums, o.out);
  std::fprintf(stdout, "%s", md.c_str());
  Log("toy-room", "tables in " + (o.out / "results.md").string() +
                      ", results.json, runs.csv, "
                      "generalisation.csv, zone_shares.csv; typical runs in typical_<POLICY>/");
  return 0;
}

int PlaygroundExperiment(const PlaygroundOptions& o) {
  const PlaygroundPlan plan = PlanPlayground(o);
  std::filesystem::create_directories(o.out);
  const PlaygroundData data = RunPlayground(plan, o.out);
  const std::string md = WritePlaygroundReport(data, o.out);
  std::fprintf(stdout, "%s", md.c_str());
  std::fprintf(stderr, "[playground] %s", TimingLine(data).c_str());
  return 0;
}

int Study(const StudyOptions& o) {
  if (!o.jobs_file.empty()) return WriteStudyJobs(o);
  if (o.job) return RunStudyJob(o);
  if (o.collect) return CollectStudy(o);
  const StudyPlan plan = PlanStudy(o);
  std::filesystem::create_directories(o.out);
  InProcessBatches source;
  StudyRunner runner(plan, source);
  StudyReport report(plan);
  const auto t0 = std::chrono::steady_clock::now();
  ForEachSetting(plan, runner, [&](const Setting& s, const SettingResult& r) {
    report.Add(s, r);
    report.WritePartial(o.out);  // a partial study keeps what it has done
  });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stdout, "%s", report.WriteFinal(o.out, wall).c_str());
  return 0;
}

}  // namespace iac::experiments
