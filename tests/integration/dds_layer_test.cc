// Tests of the C++ layer over Cyclone DDS (common/dds): errors, conversions
// and their validation, the QoS profiles' delivery to late joiners, the reader
// tags of the readiness handshake; and the service executables' command line.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "common/dds/convert.h"
#include "common/dds/dds.h"
#include "common/dds/json.h"
#include "common/dds/service.h"
#include "common/dds/topics.h"
#include "common/worlds/playground.h"
#include "common/worlds/toy_room.h"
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
  // Tests the late-joiner history of the profiles (DESIGN §6): every split of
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

}  // namespace
}  // namespace iac::testing
