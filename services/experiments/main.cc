// iac-experiment: the paper's experiments and the study, each end to end in
// one command (docs/experiments.md). The batches run in process, in parallel
// over the cores; deploy/experiment adds the stack check and the figures.
// Exits 0 on success or --help, 1 on a runtime failure, 2 on a usage or
// configuration error.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <thread>

#include "common/cli/cli.h"
#include "services/experiments/experiments.h"

namespace {

using namespace iac::experiments;

// The options every experiment command has.
void AddCommonOptions(CLI::App* cmd, CommonOptions& common) {
  cmd->add_option("-o,--out", common.out, "output folder")->required();
  cmd->add_option("--seed", common.seed, "first seed (runs use seed, seed+1, ...)");
  cmd->add_option("-j,--threads", common.threads, "threads (default: the cores)");
  cmd->add_option("-c,--config", common.config_file,
                  "base config, e.g. a preset "
                  "(services/experiments/presets/)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--set", common.sets, "config override a.b=v (repeatable)");
  cmd->add_flag("--quick", common.quick, "a small form for CI-size checks");
}

// The study on many machines (docs/experiments.md): --jobs, --job, --collect.
void AddJobOptions(CLI::App* s, StudyOptions& o) {
  auto* jobs = s->add_option("--jobs", o.jobs_file,
                             "write the study as a job file, one command a line (each writes "
                             "OUT/runs/job-N.json), and run nothing");
  auto* job = s->add_option("--job", o.job, "run line N of the job file (from 1)")
                  ->check(CLI::PositiveNumber);
  auto* collect = s->add_flag("--collect", o.collect,
                              "merge OUT/runs/job-*.json into study.md and study.json (the "
                              "options the job file was written with)");
  s->add_option("--job-runs", o.job_runs, "seeds per job (default 1)")->check(CLI::PositiveNumber);
  jobs->excludes(job)->excludes(collect);
  job->excludes(collect);
}

// The command line: each command's options, filled in by parsing.
struct Commands {
  ToyRoomOptions toy;
  PlaygroundOptions play;
  StudyOptions study;
  DoorOptions door;
  std::string analyse_dir;
  CLI::App *t = nullptr, *p = nullptr, *s = nullptr, *d = nullptr, *a = nullptr;
};

void AddCommands(CLI::App& app, Commands& c) {
  c.t = app.add_subcommand("toy-room",
                           "Experiment 1: IAC, MAX, RANDOM, GLOBAL_PROGRESS; stages, "
                           "generalisation on f2, plateaus");
  c.p = app.add_subcommand("playground",
                           "Experiment 2: Fig. 8 of a typical run, Table 1 over the runs");
  c.s = app.add_subcommand("study", "the sweeps of docs/study.md");
  c.d = app.add_subcommand("door",
                           "the door room: IAC, Q_LEARNING and RANDOM in a world with memory");
  c.a = app.add_subcommand("analyse", "measures of one runner-layout folder (trace.csv)");
  c.a->add_option("dir", c.analyse_dir, "folder with trace.csv")
      ->required()
      ->check(CLI::ExistingDirectory);
  AddCommonOptions(c.t, c.toy);
  AddCommonOptions(c.p, c.play);
  AddCommonOptions(c.s, c.study);
  AddCommonOptions(c.d, c.door);
  c.d->add_option("--runs", c.door.runs, "runs per policy and setting");
  c.d->add_option("--steps", c.door.steps, "actions per run");
  c.d->add_option("--policies", c.door.policies, "policies to compare");
  c.d->add_option("--only", c.door.only, "only the settings whose name contains this text");
  c.t->add_option("--runs", c.toy.runs, "runs per policy");
  c.t->add_option("--steps", c.toy.steps, "actions per run");
  c.t->add_option("--policies", c.toy.policies, "policies to compare");
  c.p->add_option("--runs", c.play.runs, "runs");
  c.p->add_option("--steps", c.play.steps, "actions per run");
  c.s->add_option("--toy-runs", c.study.toy_runs, "toy-room runs per setting");
  c.s->add_option("--toy-steps", c.study.toy_steps, "toy-room actions per run");
  c.s->add_option("--playground-runs", c.study.playground_runs, "playground runs per setting");
  c.s->add_option("--playground-steps", c.study.playground_steps, "playground actions per run");
  c.s->add_option("--only", c.study.only, "only the settings whose name contains this text");
  AddJobOptions(c.s, c.study);
}

// Sets `value` to `quick` when --quick is given and `flag` is not.
template <typename T>
void QuickDefault(const CLI::App* cmd, bool quick, const char* flag, T& value, T small) {
  if (quick && !cmd->count(flag)) value = small;
}

// The small forms of --quick, for the sizes not given on the command line.
void ApplyQuick(Commands& c) {
  QuickDefault(c.t, c.toy.quick, "--runs", c.toy.runs, 4u);
  QuickDefault<std::uint64_t>(c.t, c.toy.quick, "--steps", c.toy.steps, 3000);
  QuickDefault(c.p, c.play.quick, "--runs", c.play.runs, 8u);
  QuickDefault<std::uint64_t>(c.p, c.play.quick, "--steps", c.play.steps, 5000);
  QuickDefault(c.d, c.door.quick, "--runs", c.door.runs, 2u);
  QuickDefault<std::uint64_t>(c.d, c.door.quick, "--steps", c.door.steps, 1000);
  QuickDefault(c.s, c.study.quick, "--toy-runs", c.study.toy_runs, 2u);
  QuickDefault<std::uint64_t>(c.s, c.study.quick, "--toy-steps", c.study.toy_steps, 2000);
  QuickDefault(c.s, c.study.quick, "--playground-runs", c.study.playground_runs, 2u);
  QuickDefault<std::uint64_t>(c.s, c.study.quick, "--playground-steps", c.study.playground_steps,
                              3000);
}

int RunCommand(const Commands& c) {
  if (*c.t) return ToyRoomExperiment(c.toy);
  if (*c.p) return PlaygroundExperiment(c.play);
  if (*c.s) return Study(c.study);
  if (*c.d) return DoorExperiment(c.door);
  if (*c.a) return Analyse(c.analyse_dir);
  return iac::cli::kOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "iac-experiment: the toy room (§6), the playground (§7) and the study of what makes\n"
      "IAC's developmental sequence emerge (docs/experiments.md, docs/study.md)."};
  app.require_subcommand(1);
  Commands c;
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  c.toy.threads = c.play.threads = c.study.threads = c.door.threads = cores;
  AddCommands(app, c);
  if (const auto code = iac::cli::Parse(app, argc, argv)) return *code;
  ApplyQuick(c);
  try {
    return RunCommand(c);
  } catch (const iac::ConfigError& e) {
    std::fprintf(stderr, "iac-experiment: error: %s\n", e.what());
    return iac::cli::kUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iac-experiment: error: %s\n", e.what());
    return iac::cli::kFailure;
  }
}
