#include "tests/integration/stack.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <thread>

extern char** environ;

namespace iac::testing {

std::string LoopbackXml() { return IAC_LOOPBACK_XML; }

void StackTest::SetUp() {
  UseLoopback();
  dir_ = TestDir();
  domain_ = TestDomain();
  config_.world = WorldKind::kToyRoom;
  config_.seed = 11;
  config_.run_id = TestRunId();
}

void StackTest::TearDown() {
  if (HasFailure() && stack_) {
    std::fprintf(stderr, "domain %u, files in %s\n%s", domain_, dir_.c_str(),
                 stack_->Logs().c_str());
  }
  stack_.reset();
  if (!HasFailure()) std::filesystem::remove_all(dir_);  // kept for a failure's post-mortem
}

void StackTest::ExpectCleanExit(std::chrono::milliseconds timeout,
                                const std::vector<std::string>& roles) {
  ASSERT_TRUE(stack_->WaitFor(roles, timeout)) << "the run did not end in time";
  for (const std::string& role : roles) {
    EXPECT_EQ(stack_->at(role).exit_code(), 0) << role;
  }
}

void UseLoopback() {
  const std::string uri = "file://" + LoopbackXml();
  setenv("CYCLONEDDS_URI", uri.c_str(), 1);
}

namespace {
std::string TestName() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return info ? std::string(info->test_suite_name()) + "." + info->name() : "no_test";
}

}  // namespace

std::string ServiceExe(const std::string& role) {
  static const std::map<std::string, std::string> exes = {{"world_bridge", IAC_WORLD_BRIDGE_EXE},
                                                          {"predictor", IAC_PREDICTOR_EXE},
                                                          {"assessor", IAC_ASSESSOR_EXE},
                                                          {"selector", IAC_SELECTOR_EXE},
                                                          {"recorder", IAC_RECORDER_EXE}};
  return exes.at(role);
}

std::uint32_t TestDomain() {
  // Tests run in parallel (ctest -j): a hash of the name could give two of
  // them one domain. Each domain is claimed with a lock on a file of its own,
  // held until the process ends; a taken one passes to the next.
  static std::map<std::string, std::uint32_t> claimed;
  const std::string name = TestName();
  if (const auto it = claimed.find(name); it != claimed.end()) return it->second;
  const std::size_t h =
      std::hash<std::string>{}(name) ^
      (static_cast<std::size_t>(static_cast<unsigned>(getpid())) * 0x9E3779B97F4A7C15ull);
  for (std::uint32_t i = 0; i < 130; ++i) {
    const std::uint32_t d = 100 + static_cast<std::uint32_t>((h + i) % 130);
    const std::string lock =
        (std::filesystem::temp_directory_path() / ("iac-test-domain-" + std::to_string(d)))
            .string();
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd >= 0 && ::flock(fd, LOCK_EX | LOCK_NB) == 0) return claimed[name] = d;  // fd stays open
    if (fd >= 0) ::close(fd);
  }
  ADD_FAILURE() << "no free DDS domain in [100, 230) for " << name;
  return 100;
}

std::string TestRunId() {
  std::string name = TestName();
  for (char& c : name) {
    if (c == '.' || c == '/') c = '-';
  }
  return name + "-" + std::to_string(getpid());
}

std::filesystem::path TestDir() {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("iac-itest-" + TestRunId());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

ChildProcess::ChildProcess(const std::string& exe, const std::vector<std::string>& args,
                           const std::filesystem::path& log)
    : log_(log) {
  // Everything the child needs is built before fork(): after it, only
  // async-signal-safe calls.
  std::vector<std::string> argv_s = {exe};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string log_s = log.string();
  const pid_t parent = getpid();
  pid_ = fork();
  if (pid_ < 0) throw std::runtime_error("fork failed");
  if (pid_ == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    const int fd = open(log_s.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
      close(fd);
    }
    // The children must not inherit a blocked signal mask.
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    execve(argv[0], argv.data(), environ);
    _exit(127);
  }
}

ChildProcess::~ChildProcess() {
  if (!done_ && pid_ > 0) {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
}

bool ChildProcess::running() {
  if (done_) return false;
  int status = 0;
  const pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    done_ = true;
    code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return false;
  }
  return true;
}

bool ChildProcess::Wait(std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (running()) {
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

void ChildProcess::Signal(int sig) {
  if (!done_) kill(pid_, sig);
}

Stack::Stack(const std::filesystem::path& dir, const Experiment& config, std::uint32_t domain)
    : dir_(dir), config_(config), domain_(domain) {
  std::ofstream(dir_ / "config.json") << ToJson(config_) << "\n";
}

Stack::~Stack() {
  // SIGTERM first, for a clean stop; SIGKILL for whatever does not stop.
  for (auto& [role, child] : children_) child->Signal(SIGTERM);
  for (auto& [role, child] : children_) child->Wait(std::chrono::seconds(3));
  children_.clear();
}

void Stack::Start(const std::string& role, const std::vector<std::string>& extra) {
  StartAs(role, role, extra);
}

void Stack::StartAs(const std::string& name, const std::string& role,
                    const std::vector<std::string>& extra) {
  std::vector<std::string> args = {
      "--config",     (dir_ / "config.json").string(),
      "--domain",     std::to_string(domain_),
      "--dds-config", LoopbackXml(),
      "--stack",      "world_bridge,predictor,assessor,selector,recorder",
      "--log-level",  "info"};
  if (role == "recorder") {
    args.push_back("--out");
    args.push_back(recording().string());
  }
  args.insert(args.end(), extra.begin(), extra.end());
  children_[name] = std::make_unique<ChildProcess>(ServiceExe(role), args, dir_ / (name + ".log"));
}

void Stack::StartAll(double linger, const std::map<std::string, std::vector<std::string>>& extra) {
  for (const char* role : {"recorder", "predictor", "assessor", "selector", "world_bridge"}) {
    std::vector<std::string> args;
    const auto it = extra.find(role);
    if (it != extra.end()) args = it->second;
    if (std::find(args.begin(), args.end(), "--linger") == args.end()) {
      args.push_back("--linger");
      args.push_back(std::to_string(linger));
    }
    Start(role, args);
  }
}

bool Stack::WaitFor(const std::vector<std::string>& roles, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  for (const std::string& role : roles) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        end - std::chrono::steady_clock::now());
    if (!children_.at(role)->Wait(std::max(left, std::chrono::milliseconds(0)))) return false;
  }
  return true;
}

std::string Stack::Logs() const {
  std::ostringstream out;
  for (const auto& [role, child] : children_) {
    std::ifstream in(child->log());
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    out << "==== " << role << " (" << child->log().string() << ")\n";
    const std::size_t from = lines.size() > 40 ? lines.size() - 40 : 0;
    for (std::size_t i = from; i < lines.size(); ++i) out << lines[i] << "\n";
  }
  return out.str();
}

Recording Recording::Load(const std::filesystem::path& path, const std::string& exclude_writer) {
  Recording r;
  std::ifstream in(path);
  for (std::string l; std::getline(in, l);) {
    if (l.empty()) continue;
    nlohmann::json j = nlohmann::json::parse(l);
    if (!exclude_writer.empty() && j.value("writer", "") == exclude_writer) {
      r.excluded.push_back(std::move(j));
    } else {
      r.lines.push_back(std::move(j));
    }
  }
  return r;
}

std::vector<nlohmann::json> Recording::Samples(const std::string& topic) const {
  std::vector<nlohmann::json> out;
  for (const auto& j : lines) {
    if (j.at("topic") == topic) out.push_back(j.at("sample"));
  }
  return out;
}

std::map<std::string, nlohmann::json> Recording::LastStatus() const {
  std::map<std::string, nlohmann::json> out;
  for (const auto& s : Samples("iac/service_status")) {
    const std::string name = s.at("service");
    if (!out.count(name) || out[name].at("heartbeat") < s.at("heartbeat")) out[name] = s;
  }
  return out;
}

namespace {

class CapturingSink final : public TraceSink {
 public:
  explicit CapturingSink(CapturedRun& run) : run_(run) {}
  void OnStep(const StepRow& row) override {
    CapturedStep s;
    s.m.assign(row.m.begin(), row.m.end());
    s.s.assign(row.s.begin(), row.s.end());
    s.s_next.assign(row.s_next.begin(), row.s_next.end());
    s.region = row.region;
    s.error = row.error;
    s.progress = row.progress;
    s.greedy = row.greedy;
    run_.steps.push_back(std::move(s));
  }
  void OnSplit(const SplitEvent& split) override { run_.splits.push_back(split); }

 private:
  CapturedRun& run_;
};

std::vector<float> Floats(const nlohmann::json& a) {
  std::vector<float> out;
  for (const auto& v : a) out.push_back(static_cast<float>(v.get<double>()));
  return out;
}

}  // namespace

CapturedRun RunInProcess(const Experiment& config, std::unique_ptr<Runner>* runner_out) {
  CapturedRun run;
  auto runner = std::make_unique<Runner>(config, config.seed);
  CapturingSink sink(run);
  runner->Run(&sink);
  if (runner_out) *runner_out = std::move(runner);
  return run;
}

void ExpectSameRun(const Recording& rec, const CapturedRun& ref) {
  const std::size_t n = ref.steps.size();
  const auto commands = rec.Samples("iac/motor_command");
  const auto transitions = rec.Samples("iac/transition");
  // With predictor shards errors come in any step order, and with replicas
  // each owner's copy (docs/distribution.md): the first of each step counts.
  std::map<std::uint64_t, nlohmann::json> errors;
  for (const auto& e : rec.Samples("iac/prediction_error"))
    errors.emplace(e.at("step").get<std::uint64_t>(), e);
  std::vector<nlohmann::json> splits;
  std::set<std::uint64_t> parents;
  for (const auto& s : rec.Samples("iac/region_split")) {
    if (parents.insert(s.at("region").get<std::uint64_t>()).second) splits.push_back(s);
  }
  // A keyed topic: a reader may hand out several instances in any order.
  std::stable_sort(splits.begin(), splits.end(), [](const auto& a, const auto& b) {
    return a.at("step").template get<std::uint64_t>() < b.at("step").template get<std::uint64_t>();
  });
  ASSERT_EQ(commands.size(), n) << "motor commands";
  ASSERT_EQ(transitions.size(), n) << "transitions";
  ASSERT_EQ(errors.size(), n) << "prediction errors";
  // The learning progress of the region of each step (the first sample of
  // the step; a split adds the children's).
  std::map<std::uint64_t, nlohmann::json> progress;
  for (const auto& p : rec.Samples("iac/learning_progress")) {
    if (p.at("region") == p.at("step_region"))
      progress.emplace(p.at("step").get<std::uint64_t>(), p);
  }
  ASSERT_EQ(progress.size(), n) << "learning progress";
  std::size_t first_bad = n;
  for (std::size_t t = 0; t < n && first_bad == n; ++t) {
    const CapturedStep& s = ref.steps[t];
    const auto& c = commands[t];
    const auto& tr = transitions[t];
    const auto& e = errors.at(t);
    const auto& p = progress.at(t);
    std::vector<float> sm = s.m;
    sm.insert(sm.end(), s.s.begin(), s.s.end());
    const bool same =
        c.at("step") == t && Floats(c.at("values")) == s.m && c.at("greedy") == s.greedy &&
        c.at("region") == s.region && tr.at("step") == t && Floats(tr.at("sm")) == sm &&
        Floats(tr.at("s_next")) == s.s_next && e.at("step") == t && e.at("region") == s.region &&
        e.at("error").get<double>() == s.error && e.at("progress").get<double>() == s.progress &&
        p.at("progress").get<double>() == s.progress && p.at("step_error").get<double>() == s.error;
    if (!same) {
      first_bad = t;
      ADD_FAILURE() << "step " << t << " differs from the in-process run:\n  command " << c.dump()
                    << "\n  transition " << tr.dump() << "\n  error " << e.dump() << "\n  progress "
                    << p.dump() << "\n  in process: region " << s.region << " error " << s.error
                    << " progress " << s.progress << " greedy " << s.greedy;
    }
  }
  ASSERT_EQ(splits.size(), ref.splits.size()) << "region splits";
  for (std::size_t i = 0; i < splits.size(); ++i) {
    const auto& j = splits[i];
    SplitEvent got;
    got.step = j.at("step");
    got.parent = j.at("region");
    got.left = j.at("left");
    got.right = j.at("right");
    got.dim = j.at("dim");
    got.cut = j.at("cut");
    got.left_count = j.at("left_count");
    got.right_count = j.at("right_count");
    EXPECT_EQ(got, ref.splits[i]) << "split " << i << ": " << j.dump();
  }
}

}  // namespace iac::testing
