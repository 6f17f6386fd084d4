// Q-learning over learning progress (docs/algorithm.md, "Q-learning over
// learning progress"): the update on a hand-worked chain, the inheritance of
// Q at a split, and a delayed reward that IAC's greedy choice cannot see.
#include <gtest/gtest.h>

#include <map>
#include <vector>

#include "common/iac/decider.h"
#include "common/iac/policy.h"

namespace iac {
namespace {

// One motor a and one sensor s in [0, 1]. The partition cuts s at 0.5 into
// the states A (s < 0.5) and B, then each on a at 0.5 into the actions
// left and right: regions 3 (A, left), 4 (A, right), 5 (B, left), 6 (B, right).
class QLearningTest : public ::testing::Test {
 protected:
  static constexpr float kA = 0.2f, kB = 0.8f;

  void SetUp() override {
    spec_.name = "chain";
    spec_.motors = {{"a", 0.0, 1.0}};
    spec_.sensors = {{"s", 0.0, 1.0}};
    partition_.Apply(SplitEvent{.parent = 0, .left = 1, .right = 2, .dim = 1, .cut = 0.5});
    partition_.Apply(SplitEvent{.parent = 1, .left = 3, .right = 4, .dim = 0, .cut = 0.5});
    partition_.Apply(SplitEvent{.parent = 2, .left = 5, .right = 6, .dim = 0, .cut = 0.5});
  }
  void SetRewards(const std::map<RegionId, double>& lp) {
    for (const auto& [id, v] : lp) table_.Mutable(id).progress = v;
  }
  static PolicyParams Q(double epsilon, double discount, double rate) {
    PolicyParams p;
    p.kind = PolicyKind::kQLearning;
    p.epsilon = epsilon;
    p.discount = discount;
    p.learning_rate = rate;
    return p;
  }
  RegionId Step(Policy& policy, float s) {
    const float ctx[] = {s};
    policy.Choose(partition_, table_, ctx, d_);
    EXPECT_EQ(d_.region, partition_.Locate(std::vector<float>{d_.action[0], s}));
    return d_.region;
  }

  // Drives the chain's dynamics: in A, left leads to B and right stays in A;
  // from B every action leads back to A. Returns the share of decisions in
  // A over the last `tail` of `steps` steps that went left.
  double ShareLeftInA(Policy& policy, int steps, int tail) {
    float s = kA;
    int in_a = 0, left = 0;
    for (int i = 0; i < steps; ++i) {
      const RegionId r = Step(policy, s);
      if (i >= steps - tail && s == kA) {
        ++in_a;
        left += r == 3 ? 1 : 0;
      }
      s = s == kA && r == 3 ? kB : kA;
    }
    return static_cast<double>(left) / in_a;
  }

  WorldSpec spec_;
  Partition partition_;
  ProgressTable table_;
  Decision d_;
};

TEST_F(QLearningTest, UpdatesTheLastRegionWithItsProgressAndTheBestNextValue) {
  // Tests Q(R) += α (LP(R) + γ max Q(next candidates) − Q(R)) on the chain
  // A → B → A → B with α = γ = 0.5, worked by hand below. With 100
  // candidates both actions of a state are among them (but for 2^-99).
  const std::map<RegionId, double> r{{3, 0.2}, {4, 0.4}, {5, 0.0}, {6, 1.0}};
  SetRewards(r);
  Policy policy(Q(0.0, 0.5, 0.5), ProgressParams{}, spec_, 7);
  const RegionId d0 = Step(policy, kA);  // every Q is 0: a tie, either action
  ASSERT_TRUE(d0 == 3 || d0 == 4);
  EXPECT_EQ(policy.q_values().at(3), 0.0);

  const RegionId d1 = Step(policy, kB);  // Q(d0) = 0.5 (r(d0) + 0.5 · 0)
  const double q_d0 = 0.5 * r.at(d0);
  EXPECT_EQ(policy.q_values().at(d0), q_d0);
  EXPECT_EQ(policy.q_values().at(7 - d0), 0.0);
  ASSERT_TRUE(d1 == 5 || d1 == 6);  // Q(5) = Q(6) = 0: a tie again

  // Q(d1) = 0.5 (r(d1) + 0.5 Q(d0)); in A the greedy action is d0 now.
  EXPECT_EQ(Step(policy, kA), d0);
  const double q_d1 = 0.5 * (r.at(d1) + 0.5 * q_d0);
  EXPECT_DOUBLE_EQ(policy.q_values().at(d1), q_d1);
  EXPECT_DOUBLE_EQ(d_.expected_reward, q_d0);
  EXPECT_TRUE(d_.greedy);

  // Q(d0) += 0.5 (r(d0) + 0.5 Q(d1) − Q(d0)); in B the greedy action is d1.
  EXPECT_EQ(Step(policy, kB), d1);
  EXPECT_DOUBLE_EQ(policy.q_values().at(d0), q_d0 + 0.5 * (r.at(d0) + 0.5 * q_d1 - q_d0));
  EXPECT_DOUBLE_EQ(policy.q_values().at(d1), q_d1);
  EXPECT_EQ(policy.q_values().at(7 - d0), 0.0);
  EXPECT_EQ(policy.q_values().at(11 - d1), 0.0);
}

TEST_F(QLearningTest, ChildrenOfASplitStartWithTheParentsValue) {
  // Tests that both children of a split region start with the parent's Q,
  // as they start with its error list, and that the next target reads them.
  SetRewards({{3, 0.2}, {4, 0.2}, {5, 0.0}, {6, 0.0}});
  Policy policy(Q(0.0, 0.5, 0.5), ProgressParams{}, spec_, 3);
  const RegionId a = Step(policy, kA);
  const RegionId b = Step(policy, kB);  // Q(a) = 0.1
  ASSERT_EQ(policy.q_values().at(a), 0.1);
  partition_.Apply(SplitEvent{
      .step = 2, .parent = a, .left = 7, .right = 8, .dim = 0, .cut = a == 3 ? 0.25 : 0.75});
  Step(policy, kA);  // Q(b) = 0.5 (0 + 0.5 · max(Q(7), Q(8), Q(other)))
  EXPECT_EQ(policy.q_values().at(7), 0.1);
  EXPECT_EQ(policy.q_values().at(8), 0.1);
  EXPECT_DOUBLE_EQ(policy.q_values().at(b), 0.5 * 0.5 * 0.1);
}

TEST_F(QLearningTest, LearnsADelayedRewardThatIacCannotSee) {
  // Tests the point of §4.6's extension. In A, left gives no progress but
  // leads to B, where every action gives LP 1; right gives LP 0.1 and stays
  // in A. IAC takes right whenever greedy; Q-learning (γ = 0.9) goes left,
  // and its values reach Q*: V(A) = γ (1 + γ V(A)) = 0.9 / 0.19, Q(A, right)
  // = 0.1 + γ V(A), Q(B, ·) = 1 + γ V(A).
  SetRewards({{3, 0.0}, {4, 0.1}, {5, 1.0}, {6, 1.0}});
  PolicyParams iac;
  iac.epsilon = 0.2;
  Policy greedy(iac, ProgressParams{}, spec_, 5);
  EXPECT_LT(ShareLeftInA(greedy, 3000, 1000), 0.15);  // ≈ ε / 2 = 0.1

  Policy q(Q(0.2, 0.9, 0.1), ProgressParams{}, spec_, 5);
  EXPECT_GT(ShareLeftInA(q, 3000, 1000), 0.85);  // ≈ 1 − ε / 2 = 0.9
  const double v_a = 0.9 / 0.19;
  EXPECT_NEAR(q.q_values().at(3), v_a, 0.05 * v_a);
  EXPECT_NEAR(q.q_values().at(4), 0.1 + 0.9 * v_a, 0.05 * v_a);
  EXPECT_NEAR(q.q_values().at(5), 1.0 + 0.9 * v_a, 0.05 * v_a);
  EXPECT_NEAR(q.q_values().at(6), 1.0 + 0.9 * v_a, 0.05 * v_a);
}

TEST_F(QLearningTest, ARestartedSelectorCannotResumeIt) {
  // Tests that Decider::Resume refuses Q_LEARNING, whose values are on no
  // topic, naming the policy, rather than continue a different run.
  Decider decider(Q(0.35, 0.9, 0.1), ProgressParams{}, spec_, 1);
  ResumePoint at;
  at.step = 5;
  try {
    decider.Resume(at);
    FAIL() << "a Q_LEARNING run was resumed";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("Q_LEARNING"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace iac
