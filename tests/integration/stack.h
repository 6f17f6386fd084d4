// Test harness for the distributed stack: starts the real service
// executables as child processes on a domain id of the test's own, with the
// loopback Cyclone XML, reads the recorder's JSON lines back, and captures
// the in-process iac::Runner run that the distributed run must equal. Every
// wait is bounded; the children are killed when the harness goes, and by the
// kernel if the test process dies (PR_SET_PDEATHSIG).
#pragma once

#include <gtest/gtest.h>
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "common/config/config.h"
#include "common/iac/partition.h"
#include "common/runner/runner.h"

namespace iac::testing {

// The loopback Cyclone XML of the repository.
std::string LoopbackXml();
// Points this process's CYCLONEDDS_URI at the loopback XML.
void UseLoopback();
// A domain id in [100, 230) derived from the current test's name and the
// process id, so that tests running in parallel do not meet.
std::uint32_t TestDomain();
// A run id unique to the current test and process.
std::string TestRunId();
// The built executable of a service role ("world_bridge", ...).
std::string ServiceExe(const std::string& role);
// A fresh directory under the temporary directory for this test.
std::filesystem::path TestDir();

// One child process, its output in a log file. Killed (SIGKILL) on
// destruction if still running.
class ChildProcess {
 public:
  ChildProcess(const std::string& exe, const std::vector<std::string>& args,
               const std::filesystem::path& log);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  // Waits up to `timeout` for the process to end; returns whether it did.
  bool Wait(std::chrono::milliseconds timeout);
  bool running();
  // The exit code (128 + signal for a signal), once it ended.
  int exit_code() const { return code_; }
  void Signal(int sig);
  const std::filesystem::path& log() const { return log_; }

 private:
  pid_t pid_ = -1;
  bool done_ = false;
  int code_ = -1;
  std::filesystem::path log_;
};

// The five services of one run.
class Stack {
 public:
  // `config` is written to dir/config.json; every service gets it, the
  // domain, the run id and --stack with all five roles.
  Stack(const std::filesystem::path& dir, const Experiment& config, std::uint32_t domain);
  ~Stack();

  // Starts the service of `role` with extra arguments.
  void Start(const std::string& role, const std::vector<std::string>& extra = {});
  // Starts a service of `role` under the name `name` (predictor-2, ...).
  void StartAs(const std::string& name, const std::string& role,
               const std::vector<std::string>& extra = {});
  // Starts all five (recorder first, world bridge last), each with
  // --linger `linger` seconds unless `extra` gives its own.
  void StartAll(double linger, const std::map<std::string, std::vector<std::string>>& extra = {});
  ChildProcess& at(const std::string& role) { return *children_.at(role); }
  // Waits for each of `roles` to end within the overall `timeout`; returns
  // whether they all did.
  bool WaitFor(const std::vector<std::string>& roles, std::chrono::milliseconds timeout);
  // Every log, for a failure message.
  std::string Logs() const;

  const std::filesystem::path& dir() const { return dir_; }
  std::filesystem::path recording() const { return dir_ / "recording.jsonl"; }
  const Experiment& config() const { return config_; }
  std::uint32_t domain() const { return domain_; }

 private:
  std::filesystem::path dir_;
  Experiment config_;
  std::uint32_t domain_;
  std::map<std::string, std::unique_ptr<ChildProcess>> children_;
};

// The recorder's JSON lines.
struct Recording {
  // Reads `path`; lines whose "writer" is `exclude_writer` (a test's own
  // participant) are kept apart in `excluded`.
  static Recording Load(const std::filesystem::path& path, const std::string& exclude_writer = "");
  // The samples of `topic`, in recorded order.
  std::vector<nlohmann::json> Samples(const std::string& topic) const;
  // The last status of each service name.
  std::map<std::string, nlohmann::json> LastStatus() const;

  std::vector<nlohmann::json> lines;
  std::vector<nlohmann::json> excluded;
};

// The five roles of a full stack, in --stack order.
inline const std::vector<std::string> kAll = {"world_bridge", "predictor", "assessor", "selector",
                                              "recorder"};

// Waits up to `timeout` for `pred`, polling every millisecond; returns its
// last value.
template <class F>
bool WaitUntil(std::chrono::milliseconds timeout, F&& pred) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

// The fixture of the stack tests: the loopback XML, a directory, domain and
// run id of the test's own, a toy-room config with seed 11, and the stack
// the test starts; on a failure it prints every log and keeps the directory.
class StackTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;
  // Each of `roles` ends within `timeout` with exit code 0.
  void ExpectCleanExit(std::chrono::milliseconds timeout, const std::vector<std::string>& roles);

  std::filesystem::path dir_;
  std::uint32_t domain_ = 0;
  Experiment config_;
  std::unique_ptr<Stack> stack_;
};

// One step of an in-process run, copied.
struct CapturedStep {
  std::vector<float> m, s, s_next;
  RegionId region = 0;
  double error = 0.0;
  double progress = 0.0;
  bool greedy = false;
};

// The whole in-process run of `config` with its seed.
struct CapturedRun {
  std::vector<CapturedStep> steps;
  std::vector<SplitEvent> splits;
};
// Runs iac::Runner(config, config.seed) and captures every step; `runner_out`
// keeps the runner for its learner when not null.
CapturedRun RunInProcess(const Experiment& config, std::unique_ptr<Runner>* runner_out = nullptr);

// Checks (with GoogleTest expectations) that a recording shows exactly the
// run `ref`: the same actions (and greedy flags and regions), the same
// exemplars, the same prediction errors and progress, the same splits.
void ExpectSameRun(const Recording& rec, const CapturedRun& ref);

}  // namespace iac::testing
