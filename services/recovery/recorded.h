// What a recording holds of one run, for a service that restarts in the
// middle of it (docs/distribution.md, "Restart from the recording"): the
// transitions, errors, splits and commands already recorded, decoded and
// copied, each once by step (repeats of a step, e.g. from a replica or a
// service that was restarted before, must be equal).
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/iac/partition.h"
#include "common/iac/shard.h"

namespace iac::svc {

struct RecordedTransition {
  std::vector<float> sm, s_next;
  bool operator==(const RecordedTransition&) const = default;
};
struct RecordedError {
  RegionId region = 0;
  double error = 0, progress = 0, mean_error = 0;
  bool caused_split = false;
  bool operator==(const RecordedError&) const = default;
};
struct RecordedCommand {
  std::vector<float> values;
  std::uint64_t policy_draws = 0;
  std::vector<std::uint64_t> policy_visits;
  bool operator==(const RecordedCommand&) const = default;
};

struct RecordedRun {
  std::map<std::uint64_t, RecordedTransition> transitions;  // by step
  std::map<std::uint64_t, RecordedError> errors;
  std::map<std::uint64_t, RecordedCommand> commands;
  std::map<std::uint64_t, SplitEvent> splits;  // by step (at most one a step)
  // The owners each split gave its children (empty with one predictor).
  std::map<std::uint64_t, std::pair<Owners, Owners>> split_owners;
  // The run's RegionHandover samples as recorded (CDR), in log order,
  // replicas' copies included: decoding one needs the world spec.
  std::vector<std::vector<std::uint8_t>> handovers;
  // The run's PredictorMembership samples as recorded (CDR), in log order.
  std::vector<std::vector<std::uint8_t>> membership;
  // LearningProgress values, by (step, region).
  std::map<std::pair<std::uint64_t, RegionId>, double> progress;
  std::uint64_t messages = 0;  // of the run, read
  std::string scan_end;        // how the scan ended (a file still being written ends cut)

  // The steps 0, 1, ... that `m` holds without a gap: the first one missing.
  template <class M>
  static std::uint64_t Contiguous(const M& m) {
    std::uint64_t n = 0;
    while (m.count(n)) ++n;
    return n;
  }
  // The same, but throws std::runtime_error naming `path` and the step when
  // `m` (the recorded `what` samples) has a gap: a recovery cannot skip one.
  template <class M>
  static std::uint64_t RequireContiguous(const M& m, const char* what, const std::string& path) {
    const std::uint64_t n = Contiguous(m);
    if (n != m.size()) {
      throw std::runtime_error(path + " lacks the " + what + " of step " + std::to_string(n) +
                               " (the recorder missed it): cannot recover");
    }
    return n;
  }
};

// Reads the run `run_id` from the recording `path` (MCAP, possibly still
// being written: everything up to its last complete chunk). Throws
// std::runtime_error naming the file for an unreadable one, and naming the
// step for two different samples of one step.
RecordedRun ReadRecordedRun(const std::filesystem::path& path, const std::string& run_id);

// What a restarting service reads: ReadSettledRun with a settle of 1.5 s
// (the recorder's flush period and a heartbeat) and a deadline of 30 s.
RecordedRun ReadRunToRecover(const std::filesystem::path& path, const std::string& run_id);

// Reads it again every `settle` until two reads agree on what they hold (the
// recorder flushes once a second while heartbeats come in), for at most
// `deadline`. Throws std::runtime_error if it never settles.
RecordedRun ReadSettledRun(const std::filesystem::path& path, const std::string& run_id,
                           std::chrono::milliseconds settle, std::chrono::milliseconds deadline);

}  // namespace iac::svc
