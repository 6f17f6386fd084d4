// Integration test of a selector that dies in the middle of a lockstep run
// and, started again, resumes it (docs/architecture.md): the real service executables, on a domain
// id of the test's own, and the in-process iac::Runner of the same seed that the resumed run must
// still equal, action for action and split for split.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <regex>
#include <string>
#include <thread>

#include "common/dds/convert.h"
#include "common/dds/dds.h"
#include "common/dds/topics.h"
#include "common/iac/rng.h"
#include "tests/integration/stack.h"

namespace iac::testing {
namespace {

using namespace std::chrono_literals;

TEST(RngDrawsTest, DiscardOfTheDrawCountRestoresTheGenerator) {
  // Tests that a generator counts every raw draw, whatever the distribution,
  // and that a fresh one of the same seed and stream that discards that many
  // draws continues the same sequence (how a restarted selector resumes).
  Rng a(11, 2);
  EXPECT_EQ(a.draws(), 0u);
  double x = 0, y = 0;
  for (int i = 0; i < 1000; ++i) {
    a.Uniform();
    a.UniformPair(x, y);
    a.Below(7);
    a.Below((1ull << 63) + 1);  // rejects about half its draws
    a.Normal();
    a.Bernoulli(0.3);
  }
  EXPECT_GE(a.draws(), 7000u);
  Rng b(11, 2);
  b.Discard(a.draws());
  EXPECT_EQ(b.draws(), a.draws());
  EXPECT_TRUE(a == b);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.Uniform(), b.Uniform());
}

// The stack fixture, under the name of this file's tests.
class ResumeTest : public StackTest {
 protected:
  // Kills the selector mid-run and starts it again; checks the run equals
  // the in-process run of config_.
  void KillSelectorAndResume();
};

// The lines of `log` that match `re`, with their first capture.
std::vector<std::string> Grep(const std::filesystem::path& log, const std::regex& re) {
  std::vector<std::string> out;
  std::ifstream in(log);
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_search(line, m, re)) out.push_back(m.size() > 1 ? m[1].str() : line);
  }
  return out;
}

TEST_F(ResumeTest, SelectorKilledWithSigkillAndStartedAgainResumesTheRun) {
  KillSelectorAndResume();
}

TEST_F(ResumeTest, ResumesARunWithStaleProgress) {
  // The policy's stale-progress visits travel with the command and the
  // sensor state, as its generator's draws do.
  config_.policy.stale_halflife = 150;
  KillSelectorAndResume();
}

void ResumeTest::KillSelectorAndResume() {
  // Tests that a selector killed with SIGKILL in the middle of a lockstep
  // run, and started again with the same flags 2.5 s later, resumes the run
  // where the world waits, and that the whole run still equals the
  // in-process run of the seed: the same actions, exemplars, errors,
  // progress and splits. The world, the predictor and the assessor keep
  // waiting meanwhile; nothing is refused.
  config_.steps = 2000;
  const CapturedRun ref = RunInProcess(config_);
  ASSERT_FALSE(ref.splits.empty());
  // A random but seeded point around step 700, anywhere within a step.
  Rng pick(config_.seed, 99);
  const std::uint64_t kill_at = 650 + pick.Below(101);
  const auto kill_delay = std::chrono::microseconds(pick.Below(500));
  std::uint64_t splits_before = 0;
  for (const SplitEvent& s : ref.splits) splits_before += s.step < kill_at;
  ASSERT_GE(splits_before, 1u) << "the resume should rebuild a partition that has split";

  stack_ = std::make_unique<Stack>(dir_, config_, domain_);
  stack_->StartAll(0.3);

  // Follows the run on the commands, as the world sees them.
  dds::Participant watcher(static_cast<dds_domainid_t>(domain_));
  auto command_topic = dds::MakeTopic<iac_msgs_MotorCommand>(watcher);
  auto commands = dds::MakeReader(watcher, command_topic, "");
  std::uint64_t last_command = 0;
  bool any = false;
  auto take = [&] {
    commands.TakeAll([&](const iac_msgs_MotorCommand& m, const dds_sample_info_t&) {
      if (dds::View(m.run_id) != config_.run_id) return;
      any = true;
      last_command = std::max<std::uint64_t>(last_command, m.step);
    });
  };
  ASSERT_TRUE(WaitUntil(40s,
                        [&] {
                          take();
                          return any && last_command >= kill_at;
                        }))
      << "the run did not reach step " << kill_at << " (at " << last_command << ")";
  std::this_thread::sleep_for(kill_delay);
  const pid_t old_pid = stack_->at("selector").pid();
  stack_->at("selector").Signal(SIGKILL);
  ASSERT_TRUE(stack_->at("selector").Wait(5s));
  EXPECT_EQ(stack_->at("selector").exit_code(), 128 + SIGKILL);

  // Gone for 2.5 s: the others keep waiting. (Until the old selector's
  // lease has run out, 2 s on the loopback XML, the others would refuse a
  // new one as a second selector: docs/topics.md, "Writer tags and pinning".)
  std::this_thread::sleep_for(2500ms);
  take();
  const std::uint64_t killed_after = last_command;
  for (const char* role : {"world_bridge", "predictor", "assessor", "recorder"}) {
    ASSERT_TRUE(stack_->at(role).running()) << role << " did not wait for the selector";
  }

  // Started again, with the same flags.
  stack_->Start("selector", {"--linger", "0.3"});
  ASSERT_TRUE(stack_->WaitFor(kAll, 60s)) << "the resumed run did not end in time";
  for (const std::string& role : kAll) EXPECT_EQ(stack_->at(role).exit_code(), 0) << role;
  const pid_t new_pid = stack_->at("selector").pid();

  // The new selector resumed where the world waited: at the step after the
  // last command the world got, or at that step if its command never
  // reached the world.
  const auto resumed =
      Grep(stack_->at("selector").log(), std::regex(R"(resuming the run at step (\d+):)"));
  ASSERT_EQ(resumed.size(), 1u) << "the restarted selector did not resume";
  const std::uint64_t resumed_at = std::stoull(resumed[0]);
  // (The last command of the old selector may have reached the world and not
  // this test's reader.)
  EXPECT_GE(resumed_at, killed_after);
  EXPECT_LE(resumed_at, killed_after + 2);
  EXPECT_GE(resumed_at, kill_at);
  // The world saw the selector come back, waiting for that very step.
  const auto waited =
      Grep(stack_->at("world_bridge").log(),
           std::regex(R"(selector 'selector' is a new process.*the world waits for )"
                      R"(the command of step (\d+))"));
  ASSERT_EQ(waited.size(), 1u);
  EXPECT_EQ(std::stoull(waited[0]), resumed_at);

  Recording rec = Recording::Load(stack_->recording());
  // Both selectors' commands are recorded. A command the old one sent and
  // the new one sent again (it never reached the world) is the same.
  std::map<std::uint64_t, nlohmann::json> command_of;
  std::size_t duplicates = 0;
  std::vector<nlohmann::json> lines;
  for (const auto& line : rec.lines) {
    if (line.at("topic") == "iac/motor_command") {
      const auto& c = line.at("sample");
      const auto [it, fresh] = command_of.emplace(c.at("step").get<std::uint64_t>(), c);
      if (!fresh) {
        ++duplicates;
        EXPECT_EQ(it->second, c) << "two different commands for one step";
        continue;
      }
    }
    lines.push_back(line);
  }
  EXPECT_LE(duplicates, 1u);
  // The last command of the old selector may have reached the world but not
  // the recorder (a writer that is dead resends nothing). The world's
  // transition of that step shows the action it executed; ExpectSameRun
  // checks it against the in-process run.
  std::size_t lost = 0;
  if (!command_of.count(resumed_at - 1)) {
    ++lost;
    const std::uint64_t t = resumed_at - 1;
    const auto transitions = rec.Samples("iac/transition");
    ASSERT_GT(transitions.size(), t);
    ASSERT_EQ(transitions[t].at("step"), t);
    nlohmann::json c = {{"run_id", config_.run_id}, {"step", t}};
    const auto& sm = transitions[t].at("sm");
    const auto motors = static_cast<std::ptrdiff_t>(ref.steps[t].m.size());
    c["values"] = nlohmann::json(std::vector<nlohmann::json>(sm.begin(), sm.begin() + motors));
    c["greedy"] = ref.steps[t].greedy;  // not recorded: the transition is what counts
    c["region"] = ref.steps[t].region;
    command_of.emplace(t, c);
    // In step order, for ExpectSameRun.
    const auto at = std::find_if(lines.begin(), lines.end(), [&](const nlohmann::json& l) {
      return l.at("topic") == "iac/motor_command" && l.at("sample").at("step") > t;
    });
    lines.insert(at, nlohmann::json{{"topic", "iac/motor_command"}, {"sample", c}});
  }
  rec.lines = std::move(lines);
  ExpectSameRun(rec, ref);
  // One sensor state per step (the world did not publish again for the new
  // selector: it got the latest from the TRANSIENT_LOCAL history), each
  // echoing the generator count of the command before it.
  const auto sensors = rec.Samples("iac/sensor_state");
  ASSERT_EQ(sensors.size(), config_.steps + 1);
  for (std::uint64_t t = 1; t <= config_.steps; ++t) {
    ASSERT_EQ(sensors[t].at("step"), t);
    if (!command_of.at(t - 1).contains("policy_draws")) continue;  // the lost one
    ASSERT_EQ(sensors[t].at("policy_draws"), command_of.at(t - 1).at("policy_draws")) << t;
  }
  EXPECT_LE(lost + duplicates, 1u);
  std::printf(
      "killed %lld us after command %llu was seen (the last seen: %llu), resumed at "
      "step %llu; commands lost %zu, repeated %zu\n",
      static_cast<long long>(kill_delay.count()), static_cast<unsigned long long>(kill_at),
      static_cast<unsigned long long>(killed_after), static_cast<unsigned long long>(resumed_at),
      lost, duplicates);

  // Nothing refused: no history the resumed selector could not place, no
  // command executed twice. The old selector's statuses are its own
  // (another pid).
  std::map<std::string, nlohmann::json> last;
  for (const auto& s : rec.Samples("iac/service_status")) {
    if (s.at("run_id") != config_.run_id) continue;
    std::string name = s.at("service");
    if (name == "selector") name += s.at("pid") == old_pid ? "-old" : "-new";
    if (!last.count(name) || last[name].at("heartbeat") < s.at("heartbeat")) last[name] = s;
  }
  // Only if the old selector's last command reached the world after the new
  // one sent the same command again would the world refuse it (once).
  const auto second = Grep(stack_->at("world_bridge").log(),
                           std::regex(R"(refused iac/motor_command step \d+: a second command)"));
  EXPECT_LE(second.size(), 1u);
  for (const char* name : {"world_bridge", "predictor", "assessor", "selector-new", "recorder"}) {
    ASSERT_TRUE(last.count(name)) << name;
    const std::uint64_t expected = name == std::string("world_bridge") ? second.size() : 0;
    EXPECT_EQ(last.at(name).at("refused"), expected) << name << ": " << last.at(name).dump();
  }
  EXPECT_EQ(last.at("selector-new").at("pid"), new_pid);
  EXPECT_EQ(last.at("selector-new").at("state"), "done");
  EXPECT_EQ(last.at("selector-new").at("step"), config_.steps);
  EXPECT_EQ(last.at("world_bridge").at("step"), config_.steps);
}

}  // namespace
}  // namespace iac::testing
