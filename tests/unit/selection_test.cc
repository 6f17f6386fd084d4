// The study's selection rules (proportional, softmax) and the stale-progress
// decay, against exact distributions computed by brute force, fixed seeds.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/iac/policy.h"

namespace iac {
namespace {

// Frequencies of DrawIndex over n draws, each within 5 standard deviations
// of the exact probability.
void ExpectDistribution(const std::vector<double>& values, SelectionRule rule, double temperature,
                        const std::vector<double>& exact) {
  Rng rng(7, 9);
  const int n = 200000;
  std::vector<int> count(values.size(), 0);
  for (int i = 0; i < n; ++i) ++count[Policy::DrawIndex(values, rule, temperature, rng)];
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double p = exact[i];
    const double sd = std::sqrt(p * (1 - p) / n);
    EXPECT_NEAR(static_cast<double>(count[i]) / n, p, 5 * sd + 1e-12) << "index " << i;
    if (p == 0.0) {
      EXPECT_EQ(count[i], 0) << "index " << i;
    }
  }
}

TEST(SelectionTest, ProportionalDrawsInProportionToPositiveValues) {
  // Tests that a value v is drawn with probability max(v, 0) / Σ max(v, 0).
  ExpectDistribution({0.1, 0.3, -0.2, 0.6, 0.0}, SelectionRule::kProportional, 1.0,
                     {0.1, 0.3, 0.0, 0.6, 0.0});
}

TEST(SelectionTest, ProportionalIsUniformWhenNoValueIsPositive) {
  ExpectDistribution({-0.1, 0.0, -3.0, -0.2}, SelectionRule::kProportional, 1.0,
                     {0.25, 0.25, 0.25, 0.25});
}

TEST(SelectionTest, SoftmaxDrawsInProportionToExpOfValueOverTemperature) {
  const std::vector<double> v{0.1, 0.3, -0.2, 0.6};
  for (double temp : {0.05, 0.2, 5.0}) {
    std::vector<double> p;
    double z = 0;
    for (double x : v) z += std::exp(x / temp);
    for (double x : v) p.push_back(std::exp(x / temp) / z);
    ExpectDistribution(v, SelectionRule::kSoftmax, temp, p);
  }
}

TEST(SelectionTest, SoftmaxDoesNotOverflowOnLargeValues) {
  Rng rng(1, 1);
  const std::vector<double> v{1e6, 1e6 + 1, 0};
  for (int i = 0; i < 100; ++i)
    EXPECT_EQ(Policy::DrawIndex(v, SelectionRule::kSoftmax, 1e-3, rng), 1u);
}

// One motor in [0, 1] cut at 0.5: region 1 below, region 2 above.
class RuleOnPartition : public ::testing::Test {
 protected:
  void SetUp() override {
    spec_.name = "line";
    spec_.motors = {{"m", 0.0, 1.0}};
    spec_.sensors = {{"s", 0.0, 1.0}};
    partition_.Apply(SplitEvent{.parent = 0, .left = 1, .right = 2, .dim = 0, .cut = 0.5});
  }
  double ShareRight(const PolicyParams& p, int n) {
    Policy policy(p, ProgressParams{}, spec_, 42);
    Decision d;
    const float s[] = {0.5f};
    int right = 0;
    for (int i = 0; i < n; ++i) {
      policy.Choose(partition_, table_, s, d);
      right += d.region == 2;
    }
    return static_cast<double>(right) / n;
  }
  WorldSpec spec_;
  Partition partition_;
  ProgressTable table_;
};

TEST_F(RuleOnPartition, ProportionalOverCandidatesMatchesTheBruteForceMixture) {
  // Tests Choose end to end: K candidates fall right with probability 1/2
  // each; with k of them right, the right region is taken with probability
  // k·b / (k·b + (K−k)·a). The exact mixture over k is the brute-force oracle.
  const double a = 0.1, b = 0.4;
  table_.Mutable(1).progress = a;
  table_.Mutable(2).progress = b;
  for (std::size_t K : {1u, 3u, 8u}) {
    PolicyParams p;
    p.epsilon = 0;
    p.candidates = K;
    p.selection = SelectionRule::kProportional;
    double exact = 0;
    for (std::size_t k = 0; k <= K; ++k) {
      double binom = 1;
      for (std::size_t i = 0; i < k; ++i)
        binom = binom * static_cast<double>(K - i) / static_cast<double>(i + 1);
      const double pk = binom / std::pow(2.0, static_cast<double>(K));
      const double kb = static_cast<double>(k) * b, ka = static_cast<double>(K - k) * a;
      exact += pk * (kb + ka > 0 ? kb / (kb + ka) : 0.5);
    }
    const int n = 40000;
    EXPECT_NEAR(ShareRight(p, n), exact, 5 * std::sqrt(exact * (1 - exact) / n)) << "K=" << K;
  }
}

TEST_F(RuleOnPartition, ArgmaxIsUnchangedByTheNewFields) {
  // Tests that the paper's rule still takes the best region every time.
  table_.Mutable(1).progress = 0.1;
  table_.Mutable(2).progress = 0.4;
  PolicyParams p;
  p.epsilon = 0;
  EXPECT_EQ(ShareRight(p, 500), 1.0);
}

TEST_F(RuleOnPartition, StaleDecayBringsAnUnvisitedNegativeRegionBack) {
  // Both regions have negative progress; argmax stays on the less negative
  // one forever. With a half-life of 2 steps, the other's value decays to 0
  // while it is not visited, so it is chosen again within a few steps.
  table_.Mutable(1).progress = -0.2;
  table_.Mutable(2).progress = -0.5;
  PolicyParams p;
  p.epsilon = 0;
  EXPECT_EQ(ShareRight(p, 300), 0.0);
  p.stale_halflife = 2;
  Policy policy(p, ProgressParams{}, spec_, 42);
  Decision d;
  const float s[] = {0.5f};
  int first_right = -1;
  for (int i = 0; i < 50 && first_right < 0; ++i) {
    policy.Choose(partition_, table_, s, d);
    if (d.region == 2) first_right = i;
  }
  // -0.5 · 2^(-age/2) > -0.2 once age > 2·log2(2.5) ≈ 2.64: the 4th step or so,
  // and only if a candidate fell right (all 100 did not fall left).
  EXPECT_GE(first_right, 2);
  EXPECT_LE(first_right, 6);
}

TEST(SelectionTest, ANonPositiveTemperatureIsInvalidAndThePolicyAsserts) {
  // Validated once where the config becomes options; the constructor only
  // asserts (aborting, with the field named).
  WorldSpec spec;
  spec.name = "line";
  spec.motors = {{"m", 0.0, 1.0}};
  spec.sensors = {{"s", 0.0, 1.0}};
  PolicyParams p;
  p.temperature = 0;
  const auto bad = Invalid(p);
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->field, "temperature");
  EXPECT_DEATH(Policy(p, ProgressParams{}, spec, 1), "temperature");
}

}  // namespace
}  // namespace iac
