// iac-experiment: the paper's experiments and the study, each end to end in
// one command (docs/experiments.md). The batches run in process, in parallel
// over the cores; deploy/experiment adds the stack check and the figures.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <thread>

#include "services/experiments/experiments.h"

int main(int argc, char** argv) {
  using namespace iac::experiments;
  CLI::App app{
      "iac-experiment: the toy room (§6), the playground (§7) and the study of what makes\n"
      "IAC's developmental sequence emerge (docs/experiments.md, docs/study.md)."};
  app.require_subcommand(1);
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());

  ToyRoomOptions toy;
  toy.threads = cores;
  auto* t = app.add_subcommand("toy-room",
                               "Experiment 1: IAC, MAX, RANDOM, GLOBAL_PROGRESS; stages, "
                               "generalisation on f2, plateaus");
  PlaygroundOptions play;
  play.threads = cores;
  auto* p = app.add_subcommand("playground",
                               "Experiment 2: Fig. 8 of a typical run, Table 1 over the runs");
  StudyOptions study;
  study.threads = cores;
  auto* s = app.add_subcommand("study", "the sweeps of docs/study.md");
  std::string analyse_dir;
  auto* a = app.add_subcommand("analyse", "measures of one runner-layout folder (trace.csv)");
  a->add_option("dir", analyse_dir, "folder with trace.csv")
      ->required()
      ->check(CLI::ExistingDirectory);

  for (auto [cmd, common] :
       {std::pair<CLI::App*, CommonOptions*>{t, &toy}, {p, &play}, {s, &study}}) {
    cmd->add_option("-o,--out", common->out, "output folder")->required();
    cmd->add_option("--seed", common->seed, "first seed (runs use seed, seed+1, ...)");
    cmd->add_option("-j,--threads", common->threads, "threads (default: the cores)");
    cmd->add_option("-c,--config", common->config_file,
                    "base config, e.g. a preset "
                    "(services/experiments/presets/)")
        ->check(CLI::ExistingFile);
    cmd->add_option("--set", common->sets, "config override a.b=v (repeatable)");
    cmd->add_flag("--quick", common->quick, "a small form for CI-size checks");
  }
  t->add_option("--runs", toy.runs, "runs per policy");
  t->add_option("--steps", toy.steps, "actions per run");
  t->add_option("--policies", toy.policies, "policies to compare");
  p->add_option("--runs", play.runs, "runs");
  p->add_option("--steps", play.steps, "actions per run");
  s->add_option("--toy-runs", study.toy_runs, "toy-room runs per setting");
  s->add_option("--toy-steps", study.toy_steps, "toy-room actions per run");
  s->add_option("--playground-runs", study.playground_runs, "playground runs per setting");
  s->add_option("--playground-steps", study.playground_steps, "playground actions per run");
  s->add_option("--only", study.only, "only the settings whose name contains this text");
  CLI11_PARSE(app, argc, argv);

  try {
    if (*t) {
      if (toy.quick) {
        if (!t->count("--runs")) toy.runs = 4;
        if (!t->count("--steps")) toy.steps = 3000;
      }
      return ToyRoomExperiment(toy);
    }
    if (*p) {
      if (play.quick) {
        if (!p->count("--runs")) play.runs = 8;
        if (!p->count("--steps")) play.steps = 5000;
      }
      return PlaygroundExperiment(play);
    }
    if (*s) {
      if (study.quick) {
        if (!s->count("--toy-runs")) study.toy_runs = 2;
        if (!s->count("--toy-steps")) study.toy_steps = 2000;
        if (!s->count("--playground-runs")) study.playground_runs = 2;
        if (!s->count("--playground-steps")) study.playground_steps = 3000;
      }
      return Study(study);
    }
    if (*a) return Analyse(analyse_dir);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iac-experiment: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
