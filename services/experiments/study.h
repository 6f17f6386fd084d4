// The study (docs/study.md): a list of settings, each a set of config
// overrides run as a toy-room batch (beside RANDOM with the same expert,
// regions and world) and/or a playground batch; the report is study_report.h.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/analysis/analysis.h"
#include "services/experiments/batch.h"
#include "services/experiments/experiments.h"
#include "services/experiments/summary.h"

namespace iac::experiments {

// One setting of the study.
struct Setting {
  std::string group, name;
  std::vector<std::string> sets;  // config overrides
  bool toy = true, playground = true;
};

// The settings, declared up front (docs/study.md), in the study's order.
std::vector<Setting> Settings();

// Everything the study runs; every option is read here once.
struct StudyPlan {
  CommonOptions common;  // the base config and its overrides
  std::uint32_t toy_runs = 0, playground_runs = 0;
  std::uint64_t toy_steps = 0, playground_steps = 0;
  std::uint64_t first_seed = 1;
  unsigned threads = 1;
  std::string only;                 // run only settings whose name contains this
  std::uint32_t job_runs = 1;       // seeds per job of the job file (study_jobs.h)
  std::uint64_t eval_period = 100;  // actions between two f2 evaluations
  ToyRules rules;
};
StudyPlan PlanStudy(const StudyOptions& o);

// Whether the plan runs `s` (its name contains plan.only).
bool Selected(const StudyPlan& plan, const Setting& s);

// What one setting gave.
struct ToyOutcome {
  ToySummary setting, random;  // the setting, and RANDOM with its expert, regions and world
};
struct PlayOutcome {
  PlaySummary summary;
  double regions = 0;  // mean over the runs
};
struct SettingResult {
  std::optional<ToyOutcome> toy;
  std::optional<PlayOutcome> playground;
};

// Where the study's batches come from: run in process (InProcessBatches), or
// listed as jobs and read back from their result files (study_jobs.h). Every
// batch the study needs is asked for here, in the study's order.
class BatchSource {
 public:
  virtual ~BatchSource() = default;
  // The records of seeds b.first_seed .. + b.runs - 1 of `config`, in seed
  // order (toy room: evaluated on *b.test every b.eval_period actions).
  virtual std::vector<RunRecord> Batch(const Experiment& config, const BatchOptions& b) = 0;
};

// RunBatch, in this process.
class InProcessBatches final : public BatchSource {
 public:
  std::vector<RunRecord> Batch(const Experiment& config, const BatchOptions& b) override {
    return RunBatch(config, b);
  }
};

// Runs settings, sharing the f2 test sets and the RANDOM batches between the
// settings that have the same world (and expert and regions).
class StudyRunner {
 public:
  StudyRunner(const StudyPlan& plan, BatchSource& source) : plan_(plan), source_(source) {}
  SettingResult Run(const Setting& s);

 private:
  ToyOutcome RunToy(const Setting& s);
  PlayOutcome RunPlayground(const Setting& s);
  const analysis::TestSet& TestSetFor(const ToyRoomParams& world);

  const StudyPlan& plan_;
  BatchSource& source_;
  std::map<std::string, analysis::TestSet> tests_;  // by world
  std::map<std::string, ToySummary> randoms_;       // by the RANDOM config
};

// Runs every setting the plan selects, in the study's order, and calls
// `done` with each one's result (the progress on stderr).
void ForEachSetting(const StudyPlan& plan, StudyRunner& runner,
                    const std::function<void(const Setting&, const SettingResult&)>& done);

}  // namespace iac::experiments
