#include "common/iac/progress.h"

#include <gtest/gtest.h>

#include <numeric>

#include "common/iac/rng.h"

namespace iac {
namespace {

// Learning progress straight from the paper's formulas over the whole list.
struct Brute {
  double mean, progress;
};
Brute FromList(const std::vector<double>& e, std::size_t theta, std::size_t tau) {
  const std::size_t n = e.size();
  Brute b{0, 0};
  if (n == 0) return b;
  const std::size_t w = std::min(n, theta + 1);
  b.mean = std::accumulate(e.end() - static_cast<long>(w), e.end(), 0.0) / static_cast<double>(w);
  if (n < theta + 1 + tau) return b;
  double now = 0, before = 0;
  for (std::size_t i = 0; i <= theta; ++i) {
    now += e[n - 1 - i];
    before += e[n - 1 - tau - i];
  }
  b.progress = (before - now) / static_cast<double>(theta + 1);
  return b;
}

TEST(ProgressTest, HandWorkedSequence) {
  // Tests LP on a hand-computed case: θ = 1, τ = 2, errors 8, 6, 4, 2.
  ErrorWindow w(1, 2);
  w.Push(8);
  w.Push(6);
  EXPECT_DOUBLE_EQ(w.mean_error(), 7.0);
  EXPECT_DOUBLE_EQ(w.progress(), 0.0);  // fewer than θ+τ+1 = 4 errors
  w.Push(4);
  EXPECT_DOUBLE_EQ(w.mean_error(), 5.0);
  EXPECT_DOUBLE_EQ(w.progress(), 0.0);
  w.Push(2);
  // <e(t+1)> = (4+2)/2 = 3; <e(t+1-τ)> = (8+6)/2 = 7; LP = 7 - 3 = 4.
  EXPECT_DOUBLE_EQ(w.mean_error(), 3.0);
  EXPECT_DOUBLE_EQ(w.progress(), 4.0);
  w.Push(10);
  // now (2+10)/2 = 6, before (6+4)/2 = 5: LP = -1 (error rising).
  EXPECT_DOUBLE_EQ(w.progress(), -1.0);
}

TEST(ProgressTest, MatchesFormulasOverLongRandomSequences) {
  // Tests the running sums against the formulas for many θ, τ over 5000
  // errors, including τ = 0 and θ = 0.
  Rng rng(3);
  const std::size_t cases[][2] = {{25, 15}, {0, 0}, {0, 3}, {4, 0}, {7, 30}, {100, 1}};
  for (const auto& c : cases) {
    ErrorWindow w(c[0], c[1]);
    std::vector<double> all;
    for (int i = 0; i < 5000; ++i) {
      const double e = rng.Uniform() * (i % 500 < 250 ? 10.0 : 0.01);
      all.push_back(e);
      w.Push(e);
      const Brute b = FromList(all, c[0], c[1]);
      ASSERT_NEAR(w.mean_error(), b.mean, 1e-9)
          << "theta " << c[0] << " tau " << c[1] << " i " << i;
      ASSERT_NEAR(w.progress(), b.progress, 1e-9)
          << "theta " << c[0] << " tau " << c[1] << " i " << i;
    }
    EXPECT_EQ(w.count(), 5000u);
  }
}

TEST(ProgressTest, ChildrenInheritTheParentsList) {
  // Tests that a split gives both children the parent's error list, so they
  // have the parent's LP at once, and that they then evolve apart.
  ProgressParams p{.smoothing = 2, .window = 1};
  ProgressAssessor a(p, 0);
  for (double e : {5.0, 4.0, 3.0, 2.0, 1.0}) a.Record(0, e);
  const double parent_lp = a.at(0).progress();
  EXPECT_DOUBLE_EQ(parent_lp, (4.0 + 3.0 + 2.0) / 3 - (3.0 + 2.0 + 1.0) / 3);
  a.Split(SplitEvent{.parent = 0, .left = 1, .right = 2});
  EXPECT_FALSE(a.Contains(0));
  EXPECT_DOUBLE_EQ(a.at(1).progress(), parent_lp);
  EXPECT_DOUBLE_EQ(a.at(2).progress(), parent_lp);
  EXPECT_EQ(a.at(1).count(), 5u);
  a.Record(1, 0.0);
  a.Record(2, 9.0);
  // left: now (2+1+0)/3 = 1, before (3+2+1)/3 = 2 -> 1; right: now (2+1+9)/3 = 4 -> -2.
  EXPECT_DOUBLE_EQ(a.at(1).progress(), 1.0);
  EXPECT_DOUBLE_EQ(a.at(2).progress(), -2.0);
  EXPECT_THROW(a.Record(0, 1.0), std::invalid_argument);
  EXPECT_THROW(a.Split(SplitEvent{.parent = 0, .left = 3, .right = 4}), std::invalid_argument);
}

// Tests that valid progress parameters pass, including the range ends, and
// that each bad field is named with the config's words.
TEST(ProgressParamsTest, InvalidNamesTheBadField) {
  EXPECT_EQ(Invalid(ProgressParams{}), std::nullopt);
  EXPECT_EQ(Invalid(ProgressParams{0, 1}), std::nullopt);
  EXPECT_EQ(Invalid(ProgressParams{kMaxSmoothing, kMaxWindow}), std::nullopt);
  auto e = Invalid(ProgressParams{kMaxSmoothing + 1, 15});
  ASSERT_TRUE(e);
  EXPECT_EQ(e->field, "smoothing");
  EXPECT_EQ(e->reason, "must be at most 100000, got 100001");
  e = Invalid(ProgressParams{25, 0});
  ASSERT_TRUE(e);
  EXPECT_EQ(e->field, "window");
  EXPECT_EQ(e->reason, "must be in [1, 100000], got 0");
  e = Invalid(ProgressParams{25, kMaxWindow + 1});
  ASSERT_TRUE(e);
  EXPECT_EQ(e->field, "window");
}

// Tests that the assessor asserts its parameters: it aborts, naming the field.
TEST(ProgressParamsTest, AssessorAbortsOnInvalidParameters) {
  EXPECT_DEATH(ProgressAssessor(ProgressParams{25, 0}),
               "invalid progress.window: must be in \\[1, 100000\\], got 0");
}

}  // namespace
}  // namespace iac
