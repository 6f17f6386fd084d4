#include "common/iac/policy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace iac {
namespace {

// One motor in [0, 1], one sensor; the partition cuts the motor at 0.5 into
// region 1 (below) and region 2 (above).
class PolicyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    spec_.name = "line";
    spec_.motors = {{"m", 0.0, 1.0}};
    spec_.sensors = {{"s", 0.0, 1.0}};
    partition_.Apply(SplitEvent{.parent = 0, .left = 1, .right = 2, .dim = 0, .cut = 0.5});
  }
  void SetRegion(RegionId id, double progress, double mean_error) {
    RegionValue& v = table_.Mutable(id);
    v.progress = progress;
    v.mean_error = mean_error;
    v.mean_outcome = {static_cast<float>(id) / 10.0f};
  }
  // Share of greedy choices that fall in region 2, over n steps.
  double ShareRight(PolicyParams p, int n, int* greedy = nullptr) {
    Policy policy(p, ProgressParams{}, spec_, 42);
    Decision d;
    const float s[] = {0.5f};
    int right = 0, g = 0;
    for (int i = 0; i < n; ++i) {
      policy.Choose(partition_, table_, s, d);
      EXPECT_EQ(d.region, partition_.Locate(std::vector<float>{d.action[0], 0.5f}));
      right += d.action[0] >= 0.5f;
      g += d.greedy;
    }
    if (greedy) *greedy = g;
    return static_cast<double>(right) / n;
  }
  WorldSpec spec_;
  Partition partition_;
  ProgressTable table_;
};

TEST_F(PolicyTest, IacTakesTheRegionOfHighestProgress) {
  // Tests that with ε = 0, IAC always picks a candidate in the region whose
  // learning progress is highest (eq. 4), whichever side that is.
  PolicyParams p;
  p.epsilon = 0;
  SetRegion(1, 0.3, 0.0);
  SetRegion(2, -0.1, 5.0);
  EXPECT_EQ(ShareRight(p, 200), 0.0);
  SetRegion(2, 0.4, 5.0);
  EXPECT_EQ(ShareRight(p, 200), 1.0);
}

TEST_F(PolicyTest, MaxTakesTheRegionOfHighestMeanError) {
  // Tests that MAX (§6.5) follows the mean error, not the progress.
  PolicyParams p;
  p.kind = PolicyKind::kMax;
  p.epsilon = 0;
  SetRegion(1, 0.3, 0.1);
  SetRegion(2, -0.1, 5.0);
  EXPECT_EQ(ShareRight(p, 200), 1.0);
}

TEST_F(PolicyTest, AbsoluteProgressFollowsTheLargestChange) {
  // Tests the |LP| option: a region of strongly negative progress wins.
  PolicyParams p;
  p.epsilon = 0;
  p.absolute_progress = true;
  SetRegion(1, 0.3, 0.0);
  SetRegion(2, -0.5, 0.0);
  EXPECT_EQ(ShareRight(p, 200), 1.0);
}

TEST_F(PolicyTest, ExtrinsicWeightsAddToProgress) {
  // Tests footnote 4's weighted sum: a reward on the mean outcome outweighs a
  // small progress difference (region 2's mean outcome is 0.2, region 1's 0.1).
  PolicyParams p;
  p.epsilon = 0;
  p.sensor_weights = {10.0};
  SetRegion(1, 0.3, 0.0);
  SetRegion(2, 0.0, 0.0);
  EXPECT_EQ(ShareRight(p, 200), 1.0);
  p.sensor_weights = {1.0};  // 0.3 + 0.1 > 0 + 0.2
  EXPECT_EQ(ShareRight(p, 200), 0.0);
}

TEST_F(PolicyTest, TiesAreBrokenAtRandom) {
  // Tests that equal values give each side about half the choices, instead
  // of the first candidate always winning.
  PolicyParams p;
  p.epsilon = 0;
  const double share = ShareRight(p, 4000);
  EXPECT_NEAR(share, 0.5, 0.03);
}

TEST_F(PolicyTest, EpsilonGivesRandomActions) {
  // Tests that ε = 0.35 makes about 35 % of the actions random, spread over
  // both regions, and that RANDOM is never greedy.
  PolicyParams p;
  p.epsilon = 0.35;
  SetRegion(1, 1.0, 0.0);
  int greedy = 0;
  const double share = ShareRight(p, 4000, &greedy);
  EXPECT_NEAR(1.0 - greedy / 4000.0, 0.35, 0.03);
  EXPECT_NEAR(share, 0.35 / 2, 0.03);
  p.kind = PolicyKind::kRandom;
  ShareRight(p, 500, &greedy);
  EXPECT_EQ(greedy, 0);
}

TEST_F(PolicyTest, GlobalProgressPrefersWhereErrorsWereLow) {
  // Tests the group-2 drive (§3.2): with one global error curve, the reward
  // of a candidate is the recent mean error minus its expected error, so it
  // is drawn to where errors were smallest.
  PolicyParams p;
  p.kind = PolicyKind::kGlobalProgress;
  p.epsilon = 0;
  Policy policy(p, ProgressParams{}, spec_, 1);
  for (int i = 0; i < 100; ++i) {
    const float m = static_cast<float>(i) / 100.0f;
    const float sm[] = {m, 0.5f};
    policy.Observe(sm, m < 0.5f ? 1.0 : 0.01);
  }
  Decision d;
  const float s[] = {0.5f};
  int right = 0;
  for (int i = 0; i < 200; ++i) {
    policy.Choose(partition_, table_, s, d);
    // Every candidate whose nearest remembered SM lies at m >= 0.5.
    right += d.action[0] >= 0.495f;
  }
  EXPECT_EQ(right, 200);
}

// The field Invalid() names, or "" when it accepts; `reason` gets its words.
std::string BadField(const PolicyParams& p, std::string* reason = nullptr) {
  const auto e = Invalid(p);
  if (e && reason) *reason = e->reason;
  return e ? e->field : "";
}

// Tests that valid policy parameters pass, at the range ends too, and that
// each bad field is named with the config's words.
TEST(PolicyParamsTest, InvalidNamesTheBadField) {
  EXPECT_EQ(BadField(PolicyParams{}), "");
  PolicyParams p;
  p.epsilon = 1.0;
  p.candidates = kMaxCandidates;
  p.stale_halflife = kMaxStaleHalflife;
  p.sensor_weights = {-1.0, 2.0};
  EXPECT_EQ(BadField(p), "");
  p.epsilon = 0.0;
  p.candidates = 1;
  p.global_memory = 1;
  EXPECT_EQ(BadField(p), "");
  static constexpr double inf = std::numeric_limits<double>::infinity();
  struct Case {
    void (*set)(PolicyParams&);
    const char* field;
    const char* reason;
  };
  const Case cases[] = {
      {[](PolicyParams& q) { q.kind = static_cast<PolicyKind>(7); }, "kind", "unknown value 7"},
      {[](PolicyParams& q) { q.selection = static_cast<SelectionRule>(5); }, "selection",
       "unknown value 5"},
      {[](PolicyParams& q) { q.epsilon = 1.5; }, "epsilon", "must be in [0, 1], got 1.5"},
      {[](PolicyParams& q) { q.epsilon = -0.01; }, "epsilon", "must be in [0, 1], got -0.01"},
      {[](PolicyParams& q) { q.epsilon = std::nan(""); }, "epsilon", "must be a finite number"},
      {[](PolicyParams& q) { q.progress_weight = -inf; }, "progress_weight",
       "must be a finite number"},
      {[](PolicyParams& q) {
         q.sensor_weights = {0.0, std::nan("")};
       },
       "sensor_weights[1]", "must be a finite number"},
      {[](PolicyParams& q) { q.candidates = 0; }, "candidates", "must be in [1, 1000000], got 0"},
      {[](PolicyParams& q) { q.candidates = kMaxCandidates + 1; }, "candidates",
       "must be in [1, 1000000], got 1000001"},
      {[](PolicyParams& q) { q.global_memory = 0; }, "global_memory", "must be at least 1"},
      {[](PolicyParams& q) { q.temperature = 0.0; }, "temperature", "must be > 0, got 0"},
      {[](PolicyParams& q) { q.temperature = inf; }, "temperature", "must be a finite number"},
      {[](PolicyParams& q) { q.stale_halflife = kMaxStaleHalflife + 1; }, "stale_halflife",
       "must be at most 100000000, got 100000001"},
  };
  for (const Case& c : cases) {
    PolicyParams q;
    c.set(q);
    std::string reason;
    EXPECT_EQ(BadField(q, &reason), c.field);
    EXPECT_EQ(reason, c.reason) << c.field;
  }
}

// Tests that sensor_weights must be empty or hold one weight per sensor.
TEST_F(PolicyTest, InvalidForChecksTheSensorWeightsAgainstTheWorld) {
  PolicyParams p;
  EXPECT_EQ(InvalidFor(p, spec_), std::nullopt);
  p.sensor_weights = {0.5};
  EXPECT_EQ(InvalidFor(p, spec_), std::nullopt);
  p.sensor_weights = {1, 2};
  const auto e = InvalidFor(p, spec_);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->field, "sensor_weights");
  EXPECT_EQ(e->reason, "must be empty or hold one weight per sensor of line (1), got 2");
}

// Tests that the constructor asserts its parameters (it aborts naming the
// field) and throws for sensor weights that do not fit the world, which may
// arrive from a robot at run time.
TEST_F(PolicyTest, RefusesBadParameters) {
  PolicyParams p;
  p.epsilon = 1.5;
  EXPECT_DEATH(Policy(p, ProgressParams{}, spec_, 1), "invalid policy.epsilon: must be in");
  p = PolicyParams{};
  p.candidates = 0;
  EXPECT_DEATH(Policy(p, ProgressParams{}, spec_, 1), "invalid policy.candidates");
  EXPECT_DEATH(Policy(PolicyParams{}, ProgressParams{25, 0}, spec_, 1), "invalid progress.window");
  p = PolicyParams{};
  p.sensor_weights = {1, 2};
  try {
    Policy(p, ProgressParams{}, spec_, 1);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "policy.sensor_weights: must be empty or hold one weight per sensor of line (1), "
                 "got 2");
  }
}

}  // namespace
}  // namespace iac
