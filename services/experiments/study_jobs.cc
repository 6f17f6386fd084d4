#include "services/experiments/study_jobs.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "services/experiments/format.h"
#include "services/experiments/study_report.h"

namespace iac::experiments {
namespace {

namespace fs = std::filesystem;

// Records each batch the study asks for, and runs nothing.
class ListedBatches final : public BatchSource {
 public:
  std::vector<RunRecord> Batch(const Experiment& config, const BatchOptions& b) override {
    PlannedBatch p{config, b, std::nullopt};
    if (b.test) p.test = *b.test;
    p.options.test = nullptr;
    batches.push_back(std::move(p));
    return {};
  }
  std::vector<PlannedBatch> batches;
};

// `s` for a POSIX shell: as it is when it has only safe characters, else in
// single quotes.
std::string ShellQuote(const std::string& s) {
  const std::string safe =
      "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_./=:,+-@%";
  if (!s.empty() && s.find_first_not_of(safe) == std::string::npos) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The result files the plan's jobs have not written yet.
std::vector<fs::path> MissingResults(const JobPlan& jp, const fs::path& out) {
  std::vector<fs::path> missing;
  for (std::size_t n = 1; n <= jp.jobs.size(); ++n) {
    if (!fs::exists(JobResultPath(out, n))) missing.push_back(JobResultPath(out, n));
  }
  return missing;
}

}  // namespace

JobPlan PlanJobs(const StudyPlan& plan) {
  ListedBatches listed;
  StudyRunner runner(plan, listed);
  for (const Setting& s : Settings()) {
    if (Selected(plan, s)) runner.Run(s);
  }
  JobPlan jp;
  jp.batches = std::move(listed.batches);
  const std::uint32_t per = std::max<std::uint32_t>(1, plan.job_runs);
  for (std::size_t i = 0; i < jp.batches.size(); ++i) {
    const PlannedBatch& b = jp.batches[i];
    for (std::uint32_t k = 0; k < b.options.runs; k += per) {
      JobResult j;
      j.job = jp.jobs.size() + 1;
      j.config = b.config;
      j.first_seed = b.options.first_seed + k;
      j.runs = std::min(per, b.options.runs - k);
      j.eval_period = b.options.eval_period;
      j.evaluated = b.test.has_value();
      jp.jobs.emplace_back(i, std::move(j));
    }
  }
  return jp;
}

fs::path JobResultPath(const fs::path& out, std::size_t job) {
  return out / "runs" / ("job-" + std::to_string(job) + ".json");
}

std::string JobCommand(const StudyOptions& o, std::size_t job) {
  std::vector<std::string> a{fs::read_symlink("/proc/self/exe").string(), "study", "-o",
                             fs::absolute(o.out).lexically_normal().string()};
  const auto opt = [&a](const char* name, std::uint64_t v) {
    a.insert(a.end(), {name, std::to_string(v)});
  };
  opt("--seed", o.seed);
  opt("--toy-runs", o.toy_runs);
  opt("--toy-steps", o.toy_steps);
  opt("--playground-runs", o.playground_runs);
  opt("--playground-steps", o.playground_steps);
  opt("-j", 1);
  opt("--job-runs", o.job_runs);
  if (!o.config_file.empty()) a.insert(a.end(), {"-c", fs::absolute(o.config_file).string()});
  for (const std::string& s : o.sets) a.insert(a.end(), {"--set", s});
  if (!o.only.empty()) a.insert(a.end(), {"--only", o.only});
  a.insert(a.end(), {"--job", std::to_string(job)});
  std::string line;
  for (const std::string& x : a) line += (line.empty() ? "" : " ") + ShellQuote(x);
  return line;
}

std::vector<RunRecord> CollectedBatches::Batch(const Experiment& config, const BatchOptions& b) {
  if (next_ >= plan_.batches.size() || ToJson(config) != ToJson(plan_.batches[next_].config) ||
      b.first_seed != plan_.batches[next_].options.first_seed ||
      b.runs != plan_.batches[next_].options.runs) {
    throw std::logic_error("the study asked for batch " + std::to_string(next_ + 1) +
                           " other than it listed");
  }
  std::vector<RunRecord> recs;
  for (const auto& [batch, want] : plan_.jobs) {
    if (batch != next_) continue;
    JobResult r = ReadJobResult(JobResultPath(out_, want.job), want);
    wall_ += r.wall_seconds;
    for (RunRecord& rec : r.records) recs.push_back(std::move(rec));
  }
  ++next_;
  return recs;
}

int WriteStudyJobs(const StudyOptions& o) {
  const JobPlan jp = PlanJobs(PlanStudy(o));
  std::string text;
  for (std::size_t n = 1; n <= jp.jobs.size(); ++n) text += JobCommand(o, n) + "\n";
  WriteText(o.jobs_file, text);
  fs::create_directories(o.out / "runs");
  Log("study", std::to_string(jp.jobs.size()) + " jobs (" + std::to_string(jp.batches.size()) +
                   " batches) in " + o.jobs_file.string() + "; line N writes " +
                   JobResultPath(o.out, 0).parent_path().string() +
                   "/job-N.json; then collect with the same options and --collect");
  return 0;
}

int RunStudyJob(const StudyOptions& o) {
  const StudyPlan plan = PlanStudy(o);
  const JobPlan jp = PlanJobs(plan);
  if (o.job > jp.jobs.size()) {
    throw ConfigError("--job", "is " + std::to_string(o.job) + "; the study has " +
                                   std::to_string(jp.jobs.size()) + " jobs");
  }
  const auto& [batch, want] = jp.jobs[o.job - 1];
  const PlannedBatch& p = jp.batches[batch];
  BatchOptions b = p.options;
  b.first_seed = want.first_seed;
  b.runs = want.runs;
  b.test = p.test ? &*p.test : nullptr;
  b.threads = plan.threads;
  b.progress = false;
  const auto t0 = std::chrono::steady_clock::now();
  JobResult r = want;
  r.records = RunBatch(p.config, b);
  r.wall_seconds = Since(t0);
  fs::create_directories(o.out / "runs");
  WriteJobResult(JobResultPath(o.out, o.job), r);
  Log("study", "job " + std::to_string(o.job) + "/" + std::to_string(jp.jobs.size()) + " (" +
                   p.options.label + ", seeds " + std::to_string(want.first_seed) + "-" +
                   std::to_string(want.first_seed + want.runs - 1) + ") done");
  return 0;
}

int CollectStudy(const StudyOptions& o) {
  const StudyPlan plan = PlanStudy(o);
  const JobPlan jp = PlanJobs(plan);
  const std::vector<fs::path> missing = MissingResults(jp, o.out);
  if (!missing.empty()) {
    std::string list;
    for (std::size_t i = 0; i < missing.size() && i < 5; ++i) list += " " + missing[i].string();
    throw std::runtime_error(std::to_string(missing.size()) + " of " +
                             std::to_string(jp.jobs.size()) + " job results are missing:" + list +
                             (missing.size() > 5 ? " ..." : ""));
  }
  CollectedBatches source(jp, o.out);
  StudyRunner runner(plan, source);
  StudyReport report(plan);
  ForEachSetting(plan, runner, [&](const Setting& s, const SettingResult& r) { report.Add(s, r); });
  std::fprintf(stdout, "%s", report.WriteFinal(o.out, source.wall_seconds()).c_str());
  return 0;
}

}  // namespace iac::experiments
