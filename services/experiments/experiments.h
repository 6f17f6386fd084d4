// iac-experiment's commands: the paper's two experiments (§6, §7) and the
// study, each a batch of in-process runs (common/runner) in parallel over the
// cores, measured with common/analysis, and the measures of one run folder.
// Each command plans its runs from its options, runs them, then writes its
// report from the plain data they gave (toy_room.h, playground.h, study.h and
// their *_report.h). docs/experiments.md says what each writes and how each
// measure is defined.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/config/config.h"

namespace iac::experiments {

struct CommonOptions {
  std::filesystem::path out;
  std::uint64_t seed = 1;
  unsigned threads = 2;
  std::vector<std::string> sets;  // config overrides (algorithm only), in order
  std::string config_file;        // optional base config (a preset)
  bool quick = false;
};

// The config of `o` (its base config file, then its overrides) with `more`
// overrides after them. Throws ConfigError naming a bad field.
Experiment Resolve(const CommonOptions& o, const std::vector<std::string>& more);

struct ToyRoomOptions : CommonOptions {
  std::uint32_t runs = 100;
  std::uint64_t steps = 15000;
  std::vector<std::string> policies{"IAC", "MAX", "RANDOM", "GLOBAL_PROGRESS"};
};
int ToyRoomExperiment(const ToyRoomOptions& o);

struct PlaygroundOptions : CommonOptions {
  std::uint32_t runs = 200;
  std::uint64_t steps = 15000;
};
int PlaygroundExperiment(const PlaygroundOptions& o);

struct StudyOptions : CommonOptions {
  std::uint32_t toy_runs = 50, playground_runs = 50;
  std::uint64_t toy_steps = 10000, playground_steps = 15000;
  std::string only;  // run only settings whose name contains this
  // The study on many machines (study_jobs.h): write the job file, run one
  // job (from 1), or collect the jobs' results; job_runs seeds per job.
  std::filesystem::path jobs_file;
  std::size_t job = 0;
  bool collect = false;
  std::uint32_t job_runs = 1;
};
int Study(const StudyOptions& o);

struct DoorOptions : CommonOptions {
  std::uint32_t runs = 30;
  std::uint64_t steps = 5000;
  std::vector<std::string> policies{"IAC", "Q_LEARNING", "RANDOM"};
  std::string only;  // run only settings whose name contains this
};
// The door room (docs/study.md): door.md, runs.csv, curves.csv.
int DoorExperiment(const DoorOptions& o);

// Reads trace.csv of a runner-layout folder (iac-run, or iac-tool export
// --runner-layout) and writes the observer's measures beside it: zone shares
// and shift (toy room), or curves' peaks.csv and table1.json (playground).
int Analyse(const std::filesystem::path& dir);

}  // namespace iac::experiments
