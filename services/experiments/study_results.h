// The result file of one study job (docs/experiments.md, "The study on many
// machines"): the records of its runs, exactly (every double as JSON's
// shortest round-trip form, every label per step), with what the job ran
// (config, seeds, evaluation) so the collect step can check it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/config/config.h"
#include "services/experiments/batch.h"

namespace iac::experiments {

// What a job ran and what it gave.
struct JobResult {
  std::size_t job = 0;  // its line in the job file, from 1
  Experiment config;
  std::uint64_t first_seed = 0;
  std::uint32_t runs = 0;
  std::uint64_t eval_period = 0;
  bool evaluated = false;  // toy room: evaluated on the f2 test set
  double wall_seconds = 0;
  std::vector<RunRecord> records;  // in seed order
};

// Writes `r` to `file` (through a temporary file renamed into place, so a
// killed job leaves no result). Throws std::runtime_error naming the file.
void WriteJobResult(const std::filesystem::path& file, const JobResult& r);

// Reads `file` and checks it against `want` (every field but wall_seconds
// and records): the runs' records and wall time. Throws std::runtime_error
// naming the file and the field that is missing, malformed or different.
JobResult ReadJobResult(const std::filesystem::path& file, const JobResult& want);

}  // namespace iac::experiments
