#include "common/iac/spec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/iac/rng.h"

namespace iac {
namespace {

WorldSpec PlaygroundLike() {
  WorldSpec s;
  s.name = "pg";
  s.motors = {{"pan", 0, 1}, {"tilt", 0, 1}, {"strength", 0, 1}, {"angle", 0, 1}, {"depth", 0, 1}};
  s.sensors = {{"seen", 0, 1}};
  s.primitives = {{"bash", {2, 3}, -1.0}, {"bite", {4}, -1.0}};
  return s;
}

TEST(SpecTest, SampledActionsRespectRangesAndPrimitives) {
  // Tests that sampled actions pass CheckAction, and that with exclusive
  // primitives none, bash and bite each come about a third of the time.
  const WorldSpec s = PlaygroundLike();
  s.Validate();
  Rng rng(1);
  std::vector<float> m(5);
  int kinds[3] = {0, 0, 0};
  for (int i = 0; i < 3000; ++i) {
    SampleAction(s, rng, m);
    s.CheckAction(m);
    const bool bash = m[2] != -1.0f, bite = m[4] != -1.0f;
    ASSERT_FALSE(bash && bite);
    ++kinds[bash ? 1 : bite ? 2 : 0];
  }
  for (int k : kinds) EXPECT_NEAR(k / 3000.0, 1.0 / 3, 0.03);
  EXPECT_EQ(s.sm_lo(2), -1.0);
  EXPECT_EQ(s.sm_hi(2), 1.0);
  EXPECT_EQ(s.sm_lo(5), 0.0);
}

TEST(SpecTest, RefusesBadActionsNamingTheChannel) {
  // Tests that a NaN, an out-of-range value, a wrong size and a half
  // switched-off primitive are refused with the channel's name.
  const WorldSpec s = PlaygroundLike();
  auto refused = [&](std::vector<float> m, const char* word) {
    try {
      s.CheckAction(m);
      ADD_FAILURE() << "accepted " << word;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  refused({std::numeric_limits<float>::quiet_NaN(), 0, -1, -1, -1}, "pan");
  refused({0, 1.5f, -1, -1, -1}, "tilt");
  refused({0, 0, 0.5f, -1, -1}, "bash");
  refused({0, 0, -1, -1, -0.5f}, "depth");
  refused({0, 0, -1, -1}, "4 values");
  s.CheckAction(std::vector<float>{0, 0, 0.5f, 0.5f, -1});
}

TEST(SpecTest, RefusesInconsistentSpecs) {
  // Tests that an empty range, a primitive naming a missing motor and an off
  // value inside the range are refused.
  WorldSpec s = PlaygroundLike();
  s.motors[0].hi = 0;
  EXPECT_THROW(s.Validate(), std::invalid_argument);
  s = PlaygroundLike();
  s.primitives[0].motor_dims = {7};
  EXPECT_THROW(s.Validate(), std::invalid_argument);
  s = PlaygroundLike();
  s.primitives[0].off_value = 0.5;
  EXPECT_THROW(s.Validate(), std::invalid_argument);
}

TEST(RngTest, SameSeedSameStreamAndStreamsDiffer) {
  // Tests that a seed and stream fix the sequence, and that a saved state
  // restores it.
  Rng a(5, 1), b(5, 1), c(5, 2);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.Uniform(), b.Uniform());
  EXPECT_NE(a.Uniform(), c.Uniform());
  const std::string saved = a.Save();
  const double next = a.Uniform();
  b.Restore(saved);
  EXPECT_EQ(b.Uniform(), next);
  EXPECT_THROW(b.Restore("not a state"), std::invalid_argument);
  for (int i = 0; i < 1000; ++i) EXPECT_LT(a.Below(7), 7u);
}

}  // namespace
}  // namespace iac
