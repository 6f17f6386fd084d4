// Tests of the C++ layer over Cyclone DDS (common/dds): errors, conversions
// and their validation, the QoS profiles' delivery to late joiners, the reader
// tags of the readiness handshake, the service states and roles; the service
// executables' command line; and iac-tool status.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include "common/dds/convert.h"
#include "common/dds/dds.h"
#include "common/dds/json.h"
#include "common/dds/service.h"
#include "common/dds/status.h"
#include "common/dds/topics.h"
#include "common/worlds/playground.h"
#include "common/worlds/toy_room.h"
#include "services/tools/status.h"
#include "tests/integration/stack.h"

namespace iac::testing {
namespace {

using namespace std::chrono_literals;

void ExpectSameSpec(const WorldSpec& a, const WorldSpec& b) {
  EXPECT_EQ(a.name, b.name);
  ASSERT_EQ(a.motors.size(), b.motors.size());
  ASSERT_EQ(a.sensors.size(), b.sensors.size());
  for (std::size_t i = 0; i < a.motors.size(); ++i) {
    EXPECT_EQ(a.motors[i].name, b.motors[i].name);
    EXPECT_EQ(a.motors[i].lo, b.motors[i].lo);
    EXPECT_EQ(a.motors[i].hi, b.motors[i].hi);
  }
  for (std::size_t i = 0; i < a.sensors.size(); ++i) {
    EXPECT_EQ(a.sensors[i].name, b.sensors[i].name);
    EXPECT_EQ(a.sensors[i].lo, b.sensors[i].lo);
    EXPECT_EQ(a.sensors[i].hi, b.sensors[i].hi);
  }
  ASSERT_EQ(a.primitives.size(), b.primitives.size());
  for (std::size_t i = 0; i < a.primitives.size(); ++i) {
    EXPECT_EQ(a.primitives[i].name, b.primitives[i].name);
    EXPECT_EQ(a.primitives[i].motor_dims, b.primitives[i].motor_dims);
    EXPECT_EQ(a.primitives[i].off_value, b.primitives[i].off_value);
  }
  EXPECT_EQ(a.exclusive_primitives, b.exclusive_primitives);
}

TEST(DdsLayerTest, CheckThrowsDdsErrorNamingTheCall) {
  // Tests that a failed return code becomes a DdsError naming the call.
  EXPECT_EQ(dds::Check(7, "dds_take"), 7);
  try {
    dds::Check(DDS_RETCODE_BAD_PARAMETER, "dds_write");
    FAIL() << "no exception";
  } catch (const dds::DdsError& e) {
    EXPECT_EQ(e.call(), "dds_write");
    EXPECT_EQ(e.code(), DDS_RETCODE_BAD_PARAMETER);
    EXPECT_EQ(std::string(e.what()),
              std::string("dds_write: ") + dds_strretcode(DDS_RETCODE_BAD_PARAMETER));
  }
}

TEST(DdsLayerTest, WorldSpecSurvivesTheSampleRoundTrip) {
  // Tests that both worlds' specs, primitives included, convert to a sample
  // and back unchanged.
  for (const WorldSpec& spec : {ToyRoom().spec(), Playground().spec()}) {
    const dds::WorldSpecSample sample(spec, "r", 10);
    EXPECT_EQ(dds::View(sample.get().run_id), "r");
    EXPECT_EQ(sample.get().steps, 10u);
    ExpectSameSpec(dds::ToWorldSpec(sample.get()), spec);
  }
}

TEST(DdsLayerTest, MalformedSamplesThrowSampleError) {
  // Tests that conversions refuse inconsistent specs, splits and transitions
  // with a reason.
  WorldSpec bad = ToyRoom().spec();
  bad.motors[0].lo = 2.0;
  EXPECT_THROW(dds::ToWorldSpec(dds::WorldSpecSample(bad, "r", 1).get()), dds::SampleError);

  const WorldSpec spec = ToyRoom().spec();
  SplitEvent good{.step = 3,
                  .parent = 0,
                  .left = 1,
                  .right = 2,
                  .dim = 2,
                  .cut = 0.5,
                  .left_count = 100,
                  .right_count = 151};
  EXPECT_EQ(dds::ToSplitEvent(dds::ToSample(good, "r")), good);
  EXPECT_NO_THROW(dds::CheckSplitFits(good, spec));
  SplitEvent s = good;
  s.cut = std::nan("");
  EXPECT_THROW(dds::ToSplitEvent(dds::ToSample(s, "r")), dds::SampleError);
  s = good;
  s.right = s.left;
  EXPECT_THROW(dds::ToSplitEvent(dds::ToSample(s, "r")), dds::SampleError);
  s = good;
  s.dim = 4;
  EXPECT_THROW(dds::CheckSplitFits(s, spec), dds::SampleError);
  s = good;
  s.cut = 7.0;
  EXPECT_THROW(dds::CheckSplitFits(s, spec), dds::SampleError);

  std::vector<float> sm = {0.1f, 0.2f, 0.5f, 0.3f}, next = {0.4f};
  iac_msgs_Transition t{};
  t.sm = dds::FloatSeq(sm);
  t.s_next = dds::FloatSeq(next);
  EXPECT_NO_THROW(dds::CheckTransition(t, spec));
  std::vector<float> short_sm = {0.1f, 0.2f};
  t.sm = dds::FloatSeq(short_sm);
  EXPECT_THROW(dds::CheckTransition(t, spec), dds::SampleError);
  sm[0] = std::numeric_limits<float>::quiet_NaN();
  t.sm = dds::FloatSeq(sm);
  EXPECT_THROW(dds::CheckTransition(t, spec), dds::SampleError);
  sm[0] = 0.1f;
  next[0] = 3.0f;  // outside the distance sensor's range
  EXPECT_THROW(dds::CheckTransition(t, spec), dds::SampleError);
  EXPECT_THROW(dds::CheckRun("other", "mine"), dds::SampleError);
  EXPECT_NO_THROW(dds::CheckRun("mine", "mine"));
}

class DdsLoopbackTest : public ::testing::Test {
 protected:
  void SetUp() override {
    UseLoopback();
    domain_ = static_cast<dds_domainid_t>(TestDomain());
  }
  dds_domainid_t domain_ = 0;
};

TEST_F(DdsLoopbackTest, StreamDeliversEverySampleInOrderAndReaderTagsAreSeen) {
  // Tests that the stream profile delivers every sample in order, and that
  // a writer sees the tag its reader declares.
  dds::Participant a(domain_), b(domain_);
  auto ta = dds::MakeTopic<iac_msgs_SensorState>(a);
  auto tb = dds::MakeTopic<iac_msgs_SensorState>(b);
  auto reader = dds::MakeReader(b, tb, dds::ReaderTag("selector", "r1"));
  auto writer = dds::MakeWriter(a, ta);
  ASSERT_TRUE(WaitUntil(10s, [&] {
    const auto tags = writer.MatchedReaderUserData();
    return tags.size() == 1 && tags[0] == dds::ReaderTag("selector", "r1");
  }));
  const std::string run = "r1";
  std::vector<float> v(1);
  for (std::uint64_t i = 0; i < 500; ++i) {
    v[0] = static_cast<float>(i);
    iac_msgs_SensorState m{};
    m.run_id = dds::Str(run);
    m.step = i;
    m.values = dds::FloatSeq(v);
    writer.Write(m);
  }
  std::vector<std::uint64_t> got;
  ASSERT_TRUE(WaitUntil(10s, [&] {
    reader.TakeAll([&](const iac_msgs_SensorState& m, const dds_sample_info_t&) {
      EXPECT_EQ(dds::Values(m.values)[0], static_cast<float>(m.step));
      got.push_back(m.step);
    });
    return got.size() >= 500;
  }));
  for (std::uint64_t i = 0; i < got.size(); ++i) ASSERT_EQ(got[i], i);
}

TEST_F(DdsLoopbackTest, LatchedSplitsReachALateJoinerInFullStateOnlyTheLatest) {
  // Tests the late-joiner history of the profiles (docs/topics.md): every split of
  // the latched profile, only the latest value per region of the state one.
  dds::Participant a(domain_);
  auto splits_t = dds::MakeTopic<iac_msgs_RegionSplit>(a);
  auto splits_w = dds::MakeWriter(a, splits_t);
  auto lp_t = dds::MakeTopic<iac_msgs_LearningProgress>(a);
  auto lp_w = dds::MakeWriter(a, lp_t);
  const std::string run = "r";
  for (RegionId r = 0; r < 40; ++r) {
    const SplitEvent s{.step = r,
                       .parent = r,
                       .left = 2 * r + 1,
                       .right = 2 * r + 2,
                       .dim = 0,
                       .cut = 0.5,
                       .left_count = 1,
                       .right_count = 1};
    splits_w.Write(dds::ToSample(s, run));
  }
  for (int k = 0; k < 3; ++k) {
    for (RegionId r = 0; r < 2; ++r) {
      iac_msgs_LearningProgress m{};
      m.region = r;
      m.run_id = dds::Str(run);
      m.step = static_cast<std::uint64_t>(k);
      m.progress = k;
      lp_w.Write(m);
    }
  }

  dds::Participant late(domain_);
  auto splits_lt = dds::MakeTopic<iac_msgs_RegionSplit>(late);
  auto splits_r = dds::MakeReader(late, splits_lt, "");
  auto lp_lt = dds::MakeTopic<iac_msgs_LearningProgress>(late);
  auto lp_r = dds::MakeReader(late, lp_lt, "");
  std::set<RegionId> parents;
  std::map<RegionId, std::vector<std::uint64_t>> lp;
  ASSERT_TRUE(
      WaitUntil(10s,
                [&] {
                  splits_r.TakeAll([&](const iac_msgs_RegionSplit& m, const dds_sample_info_t&) {
                    parents.insert(m.region);
                  });
                  lp_r.TakeAll([&](const iac_msgs_LearningProgress& m, const dds_sample_info_t&) {
                    lp[m.region].push_back(m.step);
                  });
                  return parents.size() == 40 && lp.size() == 2;
                }))
      << parents.size() << " splits, " << lp.size() << " regions' progress";
  std::this_thread::sleep_for(100ms);
  lp_r.TakeAll([&](const iac_msgs_LearningProgress& m, const dds_sample_info_t&) {
    lp[m.region].push_back(m.step);
  });
  EXPECT_EQ(lp[0], std::vector<std::uint64_t>{2});
  EXPECT_EQ(lp[1], std::vector<std::uint64_t>{2});
}

TEST(DdsLayerTest, ConfigureCycloneKeepsAnOperatorsSettingUnlessForced) {
  // Tests that CYCLONEDDS_URI is set from the flag when forced or unset, that
  // the dispatch's own settings are appended once to whatever it names, and
  // that a missing XML is refused.
  const char* saved = std::getenv("CYCLONEDDS_URI");
  const std::string keep = saved ? saved : "";
  const std::string extra = "," + dds::DispatchDdsConfig();
  setenv("CYCLONEDDS_URI", "file:///somewhere.xml", 1);
  dds::ConfigureCyclone(LoopbackXml(), false);
  EXPECT_EQ(std::string(std::getenv("CYCLONEDDS_URI")), "file:///somewhere.xml" + extra);
  dds::ConfigureCyclone(LoopbackXml(), false);  // appended once only
  EXPECT_EQ(std::string(std::getenv("CYCLONEDDS_URI")), "file:///somewhere.xml" + extra);
  dds::ConfigureCyclone(LoopbackXml(), true);
  EXPECT_EQ(std::string(std::getenv("CYCLONEDDS_URI")), "file://" + LoopbackXml() + extra);
  unsetenv("CYCLONEDDS_URI");
  dds::ConfigureCyclone(dds::DefaultDdsConfig(), false);
  EXPECT_EQ(std::string(std::getenv("CYCLONEDDS_URI")),
            "file://" + dds::DefaultDdsConfig() + extra);
  EXPECT_NE(dds::DispatchDdsConfig().find("<WhcAdaptive>false</WhcAdaptive>"), std::string::npos);
  EXPECT_THROW(dds::ConfigureCyclone("/nonexistent/cyclone.xml", true), std::runtime_error);
  if (saved) {
    setenv("CYCLONEDDS_URI", keep.c_str(), 1);
  } else {
    unsetenv("CYCLONEDDS_URI");
  }
}

TEST(DdsLayerTest, ConfigureCycloneTakesAListOfFilesInOrder) {
  // Tests that a comma-separated --dds-config (the loopback XML, then a
  // security fragment: docs/security.md) becomes one file:// URI per file, in
  // order, and that a missing file of the list is refused by its name.
  const char* saved = std::getenv("CYCLONEDDS_URI");
  const std::string keep = saved ? saved : "";
  const std::filesystem::path second = std::filesystem::temp_directory_path() /
                                       ("iac-fragment-" + std::to_string(getpid()) + ".xml");
  std::ofstream(second) << "<CycloneDDS/>\n";
  dds::ConfigureCyclone(LoopbackXml() + "," + second.string(), true);
  EXPECT_EQ(
      std::string(std::getenv("CYCLONEDDS_URI")),
      "file://" + LoopbackXml() + ",file://" + second.string() + "," + dds::DispatchDdsConfig());
  try {
    dds::ConfigureCyclone(LoopbackXml() + ",/nonexistent/security.xml", true);
    ADD_FAILURE() << "a missing file of the list was taken";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'/nonexistent/security.xml'"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(dds::ConfigureCyclone(LoopbackXml() + ",", true), std::runtime_error);
  std::filesystem::remove(second);
  if (saved) {
    setenv("CYCLONEDDS_URI", keep.c_str(), 1);
  } else {
    unsetenv("CYCLONEDDS_URI");
  }
}

std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(ServiceCliTest, EveryServiceHasHelpAndRefusesABadConfigNamingTheField) {
  // Tests that each executable answers --help with exit code 0, and exits
  // with code 2 and a message naming the field on a bad config.
  UseLoopback();
  const auto dir = TestDir();
  for (const std::string role : {"world_bridge", "predictor", "assessor", "selector", "recorder"}) {
    {
      ChildProcess p(ServiceExe(role), {"--help"}, dir / (role + ".help"));
      ASSERT_TRUE(p.Wait(10s));
      EXPECT_EQ(p.exit_code(), 0) << role;
      EXPECT_NE(ReadFile(p.log()).find("--config"), std::string::npos) << role;
    }
    {
      ChildProcess p(ServiceExe(role), {"--set", "policy.epsilon=2", "--domain", "0"},
                     dir / (role + ".bad"));
      ASSERT_TRUE(p.Wait(10s));
      EXPECT_EQ(p.exit_code(), 2) << role;
      EXPECT_NE(ReadFile(p.log()).find("policy.epsilon"), std::string::npos)
          << role << ": " << ReadFile(p.log());
    }
    {
      ChildProcess p(ServiceExe(role), {"--no-such-flag"}, dir / (role + ".flag"));
      ASSERT_TRUE(p.Wait(10s));
      EXPECT_EQ(p.exit_code(), 2) << role;
    }
  }
  if (!HasFailure()) std::filesystem::remove_all(dir);
}

TEST_F(DdsLoopbackTest, ALateProgressReaderGetsTheLatestSampleOfEachRegionOnly) {
  // Tests what a monitor that joins late receives from iac/learning_progress
  // (the state profile: TRANSIENT_LOCAL, durability-service KEEP_LAST 1, keyed
  // by region), on a hand-worked history: region 0 at steps 0-3, its split at
  // step 4 (three samples: 0, then children 1 and 2), region 1 again at
  // steps 5 and 6. The late reader gets exactly one sample per region ever
  // published, the latest: 0 at step 4 (a region that is no leaf any more),
  // 1 at step 6, 2 at step 4; none of the earlier ones. A second late reader
  // after one more sample of region 2 gets that one instead.
  dds::Participant a(domain_);
  auto lp_t = dds::MakeTopic<iac_msgs_LearningProgress>(a);
  auto lp_w = dds::MakeWriter(a, lp_t);
  const std::string run = "r";
  auto write = [&](RegionId region, std::uint64_t step, std::uint32_t step_samples) {
    iac_msgs_LearningProgress m{};
    m.region = region;
    m.run_id = dds::Str(run);
    m.step = step;
    m.progress = static_cast<double>(10 * step + region);
    m.step_samples = step_samples;
    lp_w.Write(m);
  };
  for (std::uint64_t step = 0; step < 4; ++step) write(0, step, 1);
  for (RegionId r : {0u, 1u, 2u}) write(r, 4, 3);
  write(1, 5, 1);
  write(1, 6, 1);

  // Reads what a new participant's reader gets within 10 s and 300 ms more.
  auto late_read = [&](std::size_t regions) {
    dds::Participant late(domain_);
    auto lt = dds::MakeTopic<iac_msgs_LearningProgress>(late);
    auto r = dds::MakeReader(late, lt, "");
    std::map<RegionId, std::vector<std::pair<std::uint64_t, double>>> got;
    auto take = [&] {
      r.TakeAll([&](const iac_msgs_LearningProgress& m, const dds_sample_info_t&) {
        got[m.region].push_back({m.step, m.progress});
      });
    };
    EXPECT_TRUE(WaitUntil(10s, [&] {
      take();
      return got.size() >= regions;
    }));
    std::this_thread::sleep_for(300ms);
    take();
    return got;
  };
  using Samples = std::vector<std::pair<std::uint64_t, double>>;
  auto first = late_read(3);
  EXPECT_EQ(first.size(), 3u);
  EXPECT_EQ(first[0], (Samples{{4, 40.0}}));
  EXPECT_EQ(first[1], (Samples{{6, 61.0}}));
  EXPECT_EQ(first[2], (Samples{{4, 42.0}}));

  write(2, 7, 1);
  auto second = late_read(3);
  EXPECT_EQ(second.size(), 3u);
  EXPECT_EQ(second[0], (Samples{{4, 40.0}}));
  EXPECT_EQ(second[1], (Samples{{6, 61.0}}));
  EXPECT_EQ(second[2], (Samples{{7, 72.0}}));
}

TEST(ServiceStatusTest, StatesAndRolesAreEnumsWithOneNameEach) {
  // Tests the text form of the IDL enums: each value's name, the inverse,
  // the refusal of other text, the role names of the topic table, and the
  // JSON of a ServiceStatus sample (what iac-tool echo and export print).
  const std::vector<std::pair<dds::State, std::string>> states = {
      {dds::State::kStarting, "starting"}, {dds::State::kReady, "ready"},
      {dds::State::kRunning, "running"},   {dds::State::kDone, "done"},
      {dds::State::kStopping, "stopping"}, {dds::State::kFailed, "failed"}};
  for (const auto& [s, name] : states) {
    EXPECT_EQ(dds::ToString(s), name);
    EXPECT_EQ(dds::StateFromString(name), s);
  }
  EXPECT_EQ(static_cast<int>(dds::ToWire(dds::State::kFailed)), 5);
  const std::vector<std::pair<dds::Role, std::string_view>> roles = {
      {dds::Role::kWorldBridge, dds::kWorldBridge}, {dds::Role::kPredictor, dds::kPredictor},
      {dds::Role::kAssessor, dds::kAssessor},       {dds::Role::kSelector, dds::kSelector},
      {dds::Role::kRecorder, dds::kRecorder},       {dds::Role::kTool, "tool"}};
  for (const auto& [r, name] : roles) {
    EXPECT_EQ(dds::ToString(r), name);
    EXPECT_EQ(dds::RoleFromString(name), r);
  }
  EXPECT_EQ(dds::ToString(dds::Role::kWorldBridge), "world_bridge");
  EXPECT_EQ(dds::StateFromString("Ready"), std::nullopt);
  EXPECT_EQ(dds::StateFromString(""), std::nullopt);
  EXPECT_EQ(dds::RoleFromString("world-bridge"), std::nullopt);
  EXPECT_EQ(dds::ToString(static_cast<dds::State>(42)), "unknown");
  EXPECT_EQ(dds::ToString(static_cast<dds::Role>(-1)), "unknown");

  iac_msgs_ServiceStatus m{};
  const std::string name = "sel-1", run = "r", empty;
  m.service = dds::Str(name);
  m.role = dds::ToWire(dds::Role::kSelector);
  m.run_id = dds::Str(run);
  m.state = dds::ToWire(dds::State::kDone);
  m.message = dds::Str(empty);
  m.step = 17;
  const nlohmann::json j = dds::ToJson(m);
  EXPECT_EQ(j.at("role"), "selector");
  EXPECT_EQ(j.at("state"), "done");
  EXPECT_EQ(j.at("step"), 17);
}

// A ServiceStatus sample; the strings must outlive it.
iac_msgs_ServiceStatus StatusSample(const std::string& service, dds::Role role,
                                    const std::string& run, dds::State state, std::uint64_t step,
                                    std::uint64_t heartbeat, const std::string& message) {
  iac_msgs_ServiceStatus m{};
  m.service = dds::Str(service);
  m.role = dds::ToWire(role);
  m.run_id = dds::Str(run);
  m.state = dds::ToWire(state);
  m.step = step;
  m.heartbeat = heartbeat;
  m.pid = 100;
  m.message = dds::Str(message);
  return m;
}

TEST(StatusBoardTest, KeepsTheLatestStatusOfEachServiceOfItsRun) {
  // Tests the board behind iac-tool status on hand-made samples: the run
  // filter, the latest sample winning (a restarted service's heartbeat
  // starts again at 1), Heard, Missing, AllIn, and the text and JSON forms.
  using dds::Role;
  using dds::State;
  const std::string wb = "world_bridge", sel = "selector", rec = "recorder", r = "r", o = "o", none,
                    why = "refused x";
  tools::StatusBoard board(r);
  EXPECT_FALSE(board.Heard({}));
  EXPECT_FALSE(board.AllIn({}, {State::kReady}));
  board.Add(StatusSample(wb, Role::kWorldBridge, r, State::kReady, 0, 5, none));
  board.Add(StatusSample(sel, Role::kSelector, r, State::kStarting, 0, 9, none));
  board.Add(StatusSample(rec, Role::kRecorder, o, State::kRunning, 3, 1, none));  // another run
  EXPECT_EQ(board.rows().size(), 2u);
  EXPECT_TRUE(board.Heard({}));
  EXPECT_TRUE(board.Heard({wb, sel}));
  EXPECT_FALSE(board.Heard({wb, rec}));
  EXPECT_EQ(board.Missing({rec, wb, "x"}), (std::vector<std::string>{rec, "x"}));
  const std::vector<State> up = {State::kReady, State::kRunning, State::kDone};
  EXPECT_TRUE(board.AllIn({wb}, up));
  EXPECT_FALSE(board.AllIn({wb, sel}, up));
  EXPECT_FALSE(board.AllIn({}, up));
  EXPECT_FALSE(board.AllIn({wb, rec}, up));  // rec not heard (of another run)
  board.Add(StatusSample(sel, Role::kSelector, r, State::kRunning, 12, 1, why));  // restarted
  EXPECT_TRUE(board.AllIn({wb, sel}, up));
  EXPECT_TRUE(board.AllIn({}, up));
  EXPECT_FALSE(board.AllIn({}, {State::kRunning}));
  EXPECT_EQ(board.rows().at(sel).step, 12u);
  EXPECT_EQ(board.rows().at(sel).heartbeat, 1u);

  EXPECT_EQ(board.Text(),
            "SERVICE          ROLE          STATE           STEP      PID MESSAGE\n"
            "selector         selector      running           12      100 refused x\n"
            "world_bridge     world_bridge  ready              0      100 -\n");
  const nlohmann::json j = board.Json();
  ASSERT_EQ(j.at("services").size(), 2u);
  EXPECT_EQ(j["services"][0].at("service"), "selector");
  EXPECT_EQ(j["services"][0].at("state"), "running");
  EXPECT_EQ(j["services"][0].at("message"), "refused x");
  EXPECT_EQ(j["services"][1].at("role"), "world_bridge");
  EXPECT_EQ(j["services"][1].at("run_id"), "r");

  tools::StatusBoard all("");
  all.Add(StatusSample(rec, Role::kRecorder, o, State::kRunning, 3, 1, none));
  EXPECT_EQ(all.rows().size(), 1u);
  std::string bad;
  EXPECT_EQ(tools::ParseStates({"ready", "done"}, &bad),
            (std::vector<State>{State::kReady, State::kDone}));
  EXPECT_EQ(tools::ParseStates({"ready", "up"}, &bad), std::nullopt);
  EXPECT_EQ(bad, "up");
}

// The JSON object iac-tool status printed (its first line starting with '{').
nlohmann::json StatusJson(const std::filesystem::path& log) {
  std::ifstream in(log);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] == '{') return nlohmann::json::parse(line);
  }
  return nullptr;
}

TEST_F(DdsLoopbackTest, StatusToolReadsTheServicesStatesAndWaitsForOne) {
  // Tests iac-tool status against heartbeats written here every 100 ms (a
  // world bridge running at step 42, a selector ready, and a service of
  // another run): the JSON lists this run's two, the domain defaults to
  // IAC_DOMAIN, --wait-for returns 0 once the world bridge reports done and
  // 1 at its timeout, a service never heard from exits 1, a bad state 2.
  dds::Participant p(domain_);
  auto topic = dds::MakeTopic<iac_msgs_ServiceStatus>(p);
  auto writer = dds::MakeWriter(p, topic);
  std::atomic<bool> quit{false}, done{false};
  std::thread beat([&] {
    const std::string wb = "world_bridge", sel = "selector", other = "predictor", run = "t",
                      foreign = "u", none;
    for (std::uint64_t hb = 1; !quit.load(); ++hb) {
      const dds::State s = done.load() ? dds::State::kDone : dds::State::kRunning;
      writer.Write(StatusSample(wb, dds::Role::kWorldBridge, run, s, 42, hb, none));
      writer.Write(StatusSample(sel, dds::Role::kSelector, run, dds::State::kReady, 0, hb, none));
      writer.Write(
          StatusSample(other, dds::Role::kPredictor, foreign, dds::State::kReady, 0, hb, none));
      std::this_thread::sleep_for(100ms);
    }
  });
  const auto dir = TestDir();
  const std::string d = std::to_string(domain_);
  auto run = [&](const std::string& name, const std::vector<std::string>& args) {
    auto c = std::make_unique<ChildProcess>(IAC_TOOL_EXE, args, dir / name);
    EXPECT_TRUE(c->Wait(20s)) << name;
    return c;
  };
  {
    setenv("IAC_DOMAIN", d.c_str(), 1);
    auto c = run("json", {"status", "--run-id", "t", "--service", "world_bridge,selector", "--json",
                          "--dds-config", LoopbackXml()});
    unsetenv("IAC_DOMAIN");
    EXPECT_EQ(c->exit_code(), 0) << ReadFile(c->log());
    const nlohmann::json j = StatusJson(c->log());
    ASSERT_TRUE(j.is_object()) << ReadFile(c->log());
    ASSERT_EQ(j.at("services").size(), 2u) << j.dump();
    EXPECT_EQ(j["services"][0].at("service"), "selector");
    EXPECT_EQ(j["services"][0].at("state"), "ready");
    EXPECT_EQ(j["services"][1].at("role"), "world_bridge");
    EXPECT_EQ(j["services"][1].at("state"), "running");
    EXPECT_EQ(j["services"][1].at("step"), 42);
  }
  {
    auto c = run("timeout", {"status", "--domain", d, "--run-id", "t", "--service", "world_bridge",
                             "--wait-for", "done", "--timeout", "1"});
    EXPECT_EQ(c->exit_code(), 1) << ReadFile(c->log());
    EXPECT_NE(ReadFile(c->log()).find("world_bridge (running)"), std::string::npos);
  }
  {
    std::thread later([&] {
      std::this_thread::sleep_for(1s);
      done.store(true);
    });
    auto c = run("wait", {"status", "--domain", d, "--run-id", "t", "--service", "world_bridge",
                          "--wait-for", "done,failed", "--timeout", "15"});
    later.join();
    EXPECT_EQ(c->exit_code(), 0) << ReadFile(c->log());
    EXPECT_NE(ReadFile(c->log()).find("world_bridge     world_bridge  done"), std::string::npos)
        << ReadFile(c->log());
  }
  {
    auto c = run("missing", {"status", "--domain", d, "--run-id", "t", "--service",
                             "selector,assessor", "--listen", "1"});
    EXPECT_EQ(c->exit_code(), 1);
    EXPECT_NE(ReadFile(c->log()).find("not heard from: assessor"), std::string::npos);
  }
  EXPECT_EQ(run("bad", {"status", "--domain", d, "--wait-for", "up"})->exit_code(), 2);
  EXPECT_EQ(run("help", {"status", "--help"})->exit_code(), 0);
  quit.store(true);
  beat.join();
  if (!HasFailure()) std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace iac::testing
