// The study on many machines (docs/experiments.md): the study's batches cut
// into jobs of a few seeds each, written as a job file of shell commands
// (`iac-experiment study ... --jobs FILE`), one job run by its line
// (`--job N`, writing OUT/runs/job-N.json, study_results.h), and the collect
// step (`--collect`) that reads the result files back into the same
// study.md and study.json as the built-in runner.
//
// The jobs are whatever batches StudyRunner asks its BatchSource for, in the
// study's order: the listing runs the study with a source that records each
// request, so any setting, policy or world the study's plan holds is covered.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "services/experiments/study.h"
#include "services/experiments/study_results.h"

namespace iac::experiments {

// A batch the study asks for, as it asked.
struct PlannedBatch {
  Experiment config;
  BatchOptions options;                   // its options.test is not kept: see `test`
  std::optional<analysis::TestSet> test;  // the toy room's f2 test set, if evaluated
};

// The study's batches, and its jobs: each batch's seeds in blocks of
// plan.job_runs, batch after batch. Job N (from 1) is jobs[N - 1].
struct JobPlan {
  std::vector<PlannedBatch> batches;
  std::vector<std::pair<std::size_t, JobResult>> jobs;  // batch index, what the job runs
};
JobPlan PlanJobs(const StudyPlan& plan);

// OUT/runs/job-N.json.
std::filesystem::path JobResultPath(const std::filesystem::path& out, std::size_t job);

// One job's command line: this executable, the study's options as given
// (shell-quoted), -j 1 and --job N.
std::string JobCommand(const StudyOptions& o, std::size_t job);

// Reads the job results back, batch after batch, checking each against the
// plan; sums the jobs' wall time.
class CollectedBatches final : public BatchSource {
 public:
  CollectedBatches(const JobPlan& plan, std::filesystem::path out)
      : plan_(plan), out_(std::move(out)) {}
  std::vector<RunRecord> Batch(const Experiment& config, const BatchOptions& b) override;
  double wall_seconds() const { return wall_; }

 private:
  const JobPlan& plan_;
  std::filesystem::path out_;
  std::size_t next_ = 0;
  double wall_ = 0;
};

// The three job commands (iac-experiment study --jobs, --job, --collect).
int WriteStudyJobs(const StudyOptions& o);
int RunStudyJob(const StudyOptions& o);
int CollectStudy(const StudyOptions& o);

}  // namespace iac::experiments
