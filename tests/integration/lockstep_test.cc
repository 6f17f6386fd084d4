// Integration tests of the distributed stack (docs/architecture.md): the five
// real service executables, on a domain id of each test's own over the
// loopback Cyclone XML, against the in-process iac::Runner of the same seed.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <thread>

#include "common/dds/convert.h"
#include "common/dds/dds.h"
#include "common/dds/topics.h"
#include "common/iac/rng.h"
#include "common/iac/spec.h"
#include "tests/integration/stack.h"

namespace iac::testing {
namespace {

using namespace std::chrono_literals;

TEST_F(StackTest, LockstepRunEqualsInProcessRun) {
  // Tests that a 2000-step toy-room run over DDS makes the same actions,
  // exemplars, errors, progress and splits as the in-process run of the seed.
  config_.steps = 2000;
  const CapturedRun ref = RunInProcess(config_);
  ASSERT_FALSE(ref.splits.empty()) << "the reference run should split regions";

  stack_ = std::make_unique<Stack>(dir_, config_, domain_);
  stack_->StartAll(0.3);
  ExpectCleanExit(40s, kAll);
  const Recording rec = Recording::Load(stack_->recording());
  ExpectSameRun(rec, ref);
  ASSERT_EQ(rec.Samples("iac/world_spec").size(), 1u);
  EXPECT_EQ(rec.Samples("iac/world_spec")[0].at("world"), "toy_room");
  EXPECT_EQ(rec.Samples("iac/sensor_state").size(), config_.steps + 1);
  for (const auto& [name, status] : rec.LastStatus()) {
    EXPECT_EQ(status.at("refused"), 0u) << name << ": " << status.dump();
  }
}

TEST_F(StackTest, PlaygroundAndDoorRoomLockstepRunsEqualInProcessRuns) {
  // Tests that the playground, with its motor primitives switched off at -1,
  // runs over DDS exactly as in process, k-NN experts included; and then the
  // door room under Q_LEARNING, whose action values the selector's policy
  // learns from the step results alone.
  config_.world = WorldKind::kPlayground;
  config_.steps = 1000;
  config_.expert.kind = ExpertKind::kKnn;
  config_.regions.split_threshold = 100;
  Experiment door = config_;
  door.world = WorldKind::kDoorRoom;
  door.steps = 800;
  door.expert.kind = ExpertKind::kNearestNeighbour;
  door.policy.kind = PolicyKind::kQLearning;
  door.run_id = config_.run_id + "-door";
  for (const Experiment& config : {config_, door}) {
    SCOPED_TRACE(std::string(ToString(config.world)));
    const CapturedRun ref = RunInProcess(config);
    ASSERT_FALSE(ref.splits.empty());
    const auto dir = dir_ / std::string(ToString(config.world));
    std::filesystem::create_directories(dir);
    stack_ = std::make_unique<Stack>(dir, config, domain_);
    stack_->StartAll(0.3);
    ExpectCleanExit(40s, kAll);
    ExpectSameRun(Recording::Load(stack_->recording()), ref);
    if (HasFailure()) return;  // TearDown prints this stack's logs
    stack_.reset();
  }
}

TEST_F(StackTest, LateMonitorRebuildsPartitionFromTransientLocalSplits) {
  // Tests that a monitor joining after the run rebuilds the learner's region
  // partition from the TRANSIENT_LOCAL RegionSplit topic alone.
  config_.steps = 1200;
  std::unique_ptr<Runner> runner;
  const CapturedRun ref = RunInProcess(config_, &runner);
  ASSERT_GE(ref.splits.size(), 3u);

  stack_ = std::make_unique<Stack>(dir_, config_, domain_);
  // The writers of the splits and of the world spec stay up, so that their
  // TRANSIENT_LOCAL history lives.
  stack_->StartAll(0.3, {{"predictor", {"--linger", "60"}}, {"world_bridge", {"--linger", "60"}}});
  ExpectCleanExit(40s, {"assessor", "selector", "recorder"});
  ASSERT_TRUE(stack_->at("predictor").running());
  ASSERT_TRUE(stack_->at("world_bridge").running());

  dds::Participant monitor(static_cast<dds_domainid_t>(domain_));
  auto split_topic = dds::MakeTopic<iac_msgs_RegionSplit>(monitor);
  auto splits = dds::MakeReader(monitor, split_topic, "");
  auto spec_topic = dds::MakeTopic<iac_msgs_WorldSpec>(monitor);
  auto specs = dds::MakeReader(monitor, spec_topic, "");
  std::vector<SplitEvent> got;
  ASSERT_TRUE(WaitUntil(10s,
                        [&] {
                          splits.TakeAll(
                              [&](const iac_msgs_RegionSplit& m, const dds_sample_info_t&) {
                                if (dds::View(m.run_id) == config_.run_id)
                                  got.push_back(dds::ToSplitEvent(m));
                              });
                          return got.size() >= ref.splits.size();
                        }))
      << "got " << got.size() << " of " << ref.splits.size() << " splits";
  std::this_thread::sleep_for(200ms);  // nothing more may come
  splits.TakeAll([&](const iac_msgs_RegionSplit& m, const dds_sample_info_t&) {
    if (dds::View(m.run_id) == config_.run_id) got.push_back(dds::ToSplitEvent(m));
  });
  ASSERT_EQ(got.size(), ref.splits.size());

  // Each split is its own instance: apply them parents first.
  std::sort(got.begin(), got.end(), [](const auto& a, const auto& b) { return a.step < b.step; });
  Partition replica;
  for (const SplitEvent& s : got) replica.Apply(s);
  EXPECT_EQ(replica.splits(), runner->learner().partition().splits());

  // The late joiner also gets the world spec, and the replica locates every
  // SM as the learner does.
  std::optional<WorldSpec> spec;
  ASSERT_TRUE(WaitUntil(5s, [&] {
    specs.TakeAll(
        [&](const iac_msgs_WorldSpec& m, const dds_sample_info_t&) { spec = dds::ToWorldSpec(m); });
    return spec.has_value();
  }));
  Rng rng(5);
  std::vector<float> sm(spec->sm_dim());
  for (int i = 0; i < 5000; ++i) {
    for (std::size_t j = 0; j < sm.size(); ++j) {
      sm[j] = static_cast<float>(rng.Uniform(spec->sm_lo(j), spec->sm_hi(j)));
    }
    ASSERT_EQ(replica.Locate(sm), runner->learner().partition().Locate(sm)) << "point " << i;
  }

  // SIGTERM stops the lingering services cleanly.
  for (const char* role : {"predictor", "world_bridge"}) {
    stack_->at(role).Signal(SIGTERM);
    ASSERT_TRUE(stack_->at(role).Wait(5s)) << role;
    EXPECT_EQ(stack_->at(role).exit_code(), 0) << role;
  }
}

// Checks a free-running run of `steps` steps in `rec`: every command,
// transition and error in order, none lost, progress ages within bounds;
// returns the largest age.
std::uint64_t ExpectWholeFreeRun(const Recording& rec, std::uint64_t steps) {
  const auto commands = rec.Samples("iac/motor_command");
  const auto transitions = rec.Samples("iac/transition");
  const auto errors = rec.Samples("iac/prediction_error");
  EXPECT_EQ(commands.size(), steps);
  EXPECT_EQ(transitions.size(), steps);
  EXPECT_EQ(errors.size(), steps);
  if (commands.size() != steps || transitions.size() != steps || errors.size() != steps) return 0;
  std::uint64_t max_age = 0;
  for (std::size_t t = 0; t < steps; ++t) {
    EXPECT_EQ(commands[t].at("step"), t);
    EXPECT_EQ(transitions[t].at("step"), t);
    EXPECT_EQ(errors[t].at("step"), t);
    max_age = std::max<std::uint64_t>(max_age, commands[t].at("progress_age"));
    EXPECT_LE(commands[t].at("progress_age").get<std::uint64_t>(), t);
    if (t > 0) {
      // S(t) of step t's exemplar is S(t+1) of step t-1's: no step lost.
      EXPECT_EQ(transitions[t].at("sm").back(), transitions[t - 1].at("s_next").back()) << t;
    }
  }
  const auto status = rec.LastStatus();
  EXPECT_TRUE(status.count("predictor"));
  if (!status.count("predictor")) return max_age;
  EXPECT_EQ(status.at("predictor").at("step"), steps);
  EXPECT_EQ(status.at("predictor").at("refused"), 0u);
  EXPECT_EQ(status.at("assessor").at("refused"), 0u);
  EXPECT_EQ(status.at("selector").at("refused"), 0u);
  return max_age;
}

TEST_F(StackTest, FreeRunningRunLearnsEveryTransitionAndReportsProgressAge) {
  // Tests that a free-running selector acts on the latest progress it has,
  // says how old it was, and that the predictor learns every step the world
  // made.
  config_.steps = 3000;
  stack_ = std::make_unique<Stack>(dir_, config_, domain_);
  stack_->StartAll(0.3, {{"selector", {"--mode", "free"}}});
  ExpectCleanExit(40s, kAll);
  const std::uint64_t max_age =
      ExpectWholeFreeRun(Recording::Load(stack_->recording()), config_.steps);
  // Without waiting, the selector decides before the last step's progress.
  EXPECT_GE(max_age, 1u);
}

TEST_F(StackTest, FreeRunningRunWithBatchesLearnsEveryTransition) {
  // Tests that with --batch-ms (the off-critical-path streams sent many
  // samples a packet, every 5 ms here) no transition, error or progress is
  // lost or reordered, the last batch included, and the selector's decisions
  // see older progress.
  config_.steps = 3000;
  stack_ = std::make_unique<Stack>(dir_, config_, domain_);
  const std::vector<std::string> batch = {"--batch-ms", "5"};
  stack_->StartAll(0.3, {{"selector", {"--mode", "free"}},
                         {"world_bridge", batch},
                         {"predictor", batch},
                         {"assessor", batch}});
  ExpectCleanExit(40s, kAll);
  const std::uint64_t max_age =
      ExpectWholeFreeRun(Recording::Load(stack_->recording()), config_.steps);
  // Two hops of 5 ms batches: the selector runs ahead of the progress by
  // more than a few steps.
  EXPECT_GE(max_age, 2u);
}

// A test's own writer of T, once the readers of `roles` have matched it.
template <class T>
dds::Writer<T> InjectorFor(const dds::Participant& p, const dds::Topic<T>& topic,
                           const std::string& run_id, const std::vector<std::string>& roles) {
  dds::Writer<T> w = dds::MakeWriter(p, topic);
  const bool matched = WaitUntil(10s, [&] {
    const auto tags = w.MatchedReaderUserData();
    for (const std::string& r : roles) {
      if (std::find(tags.begin(), tags.end(), dds::ReaderTag(r, run_id)) == tags.end())
        return false;
    }
    return true;
  });
  EXPECT_TRUE(matched) << "no reader matched the injector of " << topic.name();
  return w;
}

TEST_F(StackTest, MalformedSamplesAreRefusedCountedAndChangeNothing) {
  // Tests that malformed, out-of-range and foreign samples on every input
  // topic are refused and counted, and that the run still equals the
  // in-process run of the seed.
  config_.steps = 1500;
  const CapturedRun ref = RunInProcess(config_);
  const std::string& run = config_.run_id;

  stack_ = std::make_unique<Stack>(dir_, config_, domain_);
  // Without pinning, so that the validators behind it see the samples (the
  // pinning itself: hostile_test).
  const std::vector<std::string> open = {"--no-pinning"};
  stack_->StartAll(0.3, {{"world_bridge", open},
                         {"predictor", open},
                         {"assessor", open},
                         {"selector", open},
                         {"recorder", open}});

  dds::Participant injector(static_cast<dds_domainid_t>(domain_));
  auto command_topic = dds::MakeTopic<iac_msgs_MotorCommand>(injector);
  auto commands = dds::MakeReader(injector, command_topic, "");
  auto commands_w = InjectorFor(injector, command_topic, run, {"world_bridge", "recorder"});
  auto transition_topic = dds::MakeTopic<iac_msgs_Transition>(injector);
  auto transitions_w = InjectorFor(injector, transition_topic, run, {"predictor", "recorder"});
  auto error_topic = dds::MakeTopic<iac_msgs_PredictionError>(injector);
  auto errors_w = InjectorFor(injector, error_topic, run, {"assessor", "recorder"});
  auto split_topic = dds::MakeTopic<iac_msgs_RegionSplit>(injector);
  auto splits_w = InjectorFor(injector, split_topic, run, {"assessor", "selector", "recorder"});
  auto progress_topic = dds::MakeTopic<iac_msgs_LearningProgress>(injector);
  auto progress_w = InjectorFor(injector, progress_topic, run, {"selector", "recorder"});
  auto stats_topic = dds::MakeTopic<iac_msgs_RegionStats>(injector);
  auto stats_w = InjectorFor(injector, stats_topic, run, {"selector", "recorder"});
  auto sensor_topic = dds::MakeTopic<iac_msgs_SensorState>(injector);
  auto sensors_w = InjectorFor(injector, sensor_topic, run, {"selector", "recorder"});
  auto spec_topic = dds::MakeTopic<iac_msgs_WorldSpec>(injector);
  auto specs_w = InjectorFor(injector, spec_topic, run, {"predictor", "selector", "recorder"});
  ASSERT_FALSE(HasFailure());

  // Inject in the middle of the run.
  std::uint64_t step = 0;
  ASSERT_TRUE(WaitUntil(30s, [&] {
    commands.TakeAll([&](const iac_msgs_MotorCommand& m, const dds_sample_info_t&) {
      step = std::max<std::uint64_t>(step, m.step);
    });
    return step >= 300;
  }));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> nan3 = {nan, nan, nan}, two = {0.1f, 0.2f}, nan1 = {nan},
                           five = {0, 0, 0, 0, 0};
  {  // world bridge: a NaN action, and a command of another run
    iac_msgs_MotorCommand m{};
    m.run_id = dds::Str(run);
    m.step = step + 1;
    m.values = dds::FloatSeq(nan3);
    commands_w.Write(m);
    const std::string other = "another-run";
    m.run_id = dds::Str(other);
    m.values = dds::FloatSeq(two);
    commands_w.Write(m);
  }
  {  // predictor: SM of the wrong size
    iac_msgs_Transition m{};
    m.run_id = dds::Str(run);
    m.step = step + 1;
    m.sm = dds::FloatSeq(two);
    m.s_next = dds::FloatSeq(nan1);
    transitions_w.Write(m);
  }
  {  // assessor: a NaN error
    iac_msgs_PredictionError m{};
    m.run_id = dds::Str(run);
    m.step = step + 1;
    m.error = std::nan("");
    errors_w.Write(m);
  }
  {  // assessor and selector: a split whose children are one region
    iac_msgs_RegionSplit m{};
    m.region = 9999;
    m.run_id = dds::Str(run);
    m.step = step + 1;
    m.left = m.right = 10000;
    m.left_count = m.right_count = 1;
    splits_w.Write(m);
  }
  {  // selector: NaN progress, statistics of the wrong size, a NaN sensor
    iac_msgs_LearningProgress p{};
    p.region = 0;
    p.run_id = dds::Str(run);
    p.step = step + 1;
    p.progress = std::nan("");
    p.step_samples = 1;
    progress_w.Write(p);
    iac_msgs_RegionStats s{};
    s.region = 0;
    s.run_id = dds::Str(run);
    s.step = step + 1;
    s.mean_outcome = dds::FloatSeq(five);
    s.step_samples = 1;
    stats_w.Write(s);
    iac_msgs_SensorState ss{};
    ss.run_id = dds::Str(run);
    ss.step = step + 1;
    ss.values = dds::FloatSeq(nan1);
    sensors_w.Write(ss);
  }
  {  // predictor and selector: a world spec without motors for this run
    WorldSpec bad;
    bad.name = "broken";
    bad.sensors = {Channel{"d", 0.0, 1.0}};
    const dds::WorldSpecSample m(bad, run, config_.steps);
    specs_w.Write(m.get());
  }

  ExpectCleanExit(40s, kAll);
  const Recording rec = Recording::Load(stack_->recording(), injector.guid());
  EXPECT_EQ(rec.excluded.size(), 9u) << "the recorder records the injected samples apart";
  ExpectSameRun(rec, ref);
  const auto status = rec.LastStatus();
  const std::map<std::string, std::uint64_t> expected = {
      {"world_bridge", 2}, {"predictor", 2}, {"assessor", 2}, {"selector", 5}, {"recorder", 0}};
  for (const auto& [name, n] : expected) {
    ASSERT_TRUE(status.count(name)) << name;
    EXPECT_EQ(status.at(name).at("refused"), n) << name << ": " << status.at(name).dump();
    // Each refusal is logged with its reason.
    std::ifstream log(stack_->at(name).log());
    std::size_t logged = 0;
    for (std::string line; std::getline(log, line);) {
      if (line.find("[warning] refused iac/") != std::string::npos) ++logged;
    }
    EXPECT_EQ(logged, n) << name;
  }
  EXPECT_NE(status.at("selector").at("message").get<std::string>().find("refused"),
            std::string::npos);
}

}  // namespace
}  // namespace iac::testing
