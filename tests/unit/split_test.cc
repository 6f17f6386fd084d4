#include "common/iac/split.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <set>

#include "common/iac/params.h"
#include "common/iac/rng.h"

namespace iac {
namespace {

// Every cut of every dimension, scored by direct two-pass sums.
struct Oracle {
  double cost = std::numeric_limits<double>::infinity();
  double second = std::numeric_limits<double>::infinity();
  std::uint32_t dim = 0;
  double cut = 0;
  bool found = false;
};

Oracle BruteForce(const ExemplarBlock& b, std::size_t min_child) {
  Oracle o;
  for (std::uint32_t j = 0; j < b.sm_dim(); ++j) {
    std::set<float> values;
    for (std::size_t i = 0; i < b.size(); ++i) values.insert(b.sm(i)[j]);
    std::vector<float> v(values.begin(), values.end());
    for (std::size_t c = 0; c + 1 < v.size(); ++c) {
      const double cut = 0.5 * (static_cast<double>(v[c]) + static_cast<double>(v[c + 1]));
      std::vector<std::size_t> l, r;
      for (std::size_t i = 0; i < b.size(); ++i) {
        (static_cast<double>(b.sm(i)[j]) < cut ? l : r).push_back(i);
      }
      if (l.size() < min_child || r.size() < min_child) continue;
      const double cost = SumSquaredDeviation(b, l) + SumSquaredDeviation(b, r);
      if (cost < o.cost) {
        o.second = o.cost;
        o.cost = cost;
        o.dim = j;
        o.cut = cut;
        o.found = true;
      } else if (cost < o.second) {
        o.second = cost;
      }
    }
  }
  return o;
}

ExemplarBlock RandomBlock(Rng& rng, std::size_t n, std::size_t sm_dim, std::size_t s_dim,
                          int levels) {
  ExemplarBlock b(sm_dim, s_dim);
  std::vector<float> sm(sm_dim), y(s_dim);
  for (std::size_t i = 0; i < n; ++i) {
    for (auto& x : sm) {
      // A few discrete levels make ties and repeated values common.
      x = levels > 0 ? static_cast<float>(rng.Below(static_cast<std::uint64_t>(levels)))
                     : static_cast<float>(rng.Uniform(-1, 1));
    }
    for (std::size_t k = 0; k < s_dim; ++k) {
      y[k] = static_cast<float>((sm[0] > 0.3f ? 2.0 : 0.0) + 0.5 * sm[sm_dim - 1] * sm[sm_dim - 1] +
                                0.3 * rng.Normal() + static_cast<double>(k));
    }
    b.Append(sm, y);
  }
  return b;
}

TEST(SplitTest, MatchesBruteForceOnRandomBlocks) {
  // Tests that C2 finds the cost-minimising cut that an exhaustive search of
  // every dimension and cut finds, over many seeded random blocks.
  Rng rng(7);
  SplitScratch scratch;
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t n = 2 + rng.Below(120);
    const std::size_t sm_dim = 1 + rng.Below(5);
    const std::size_t s_dim = 1 + rng.Below(3);
    const int levels = trial % 3 == 0 ? 4 : 0;
    const std::size_t min_child = 1 + rng.Below(4);
    const ExemplarBlock b = RandomBlock(rng, n, sm_dim, s_dim, levels);
    const CutChoice got = FindBestCut(b, min_child, scratch);
    const Oracle want = BruteForce(b, min_child);
    ASSERT_EQ(got.found, want.found) << "trial " << trial;
    if (!want.found) continue;
    EXPECT_NEAR(got.cost, want.cost, 1e-9 * (1 + want.cost)) << "trial " << trial;
    if (want.second - want.cost > 1e-6 * (1 + want.cost)) {
      EXPECT_EQ(got.dim, want.dim) << "trial " << trial;
      EXPECT_DOUBLE_EQ(got.cut, want.cut) << "trial " << trial;
    }
    std::size_t left = 0;
    for (std::size_t i = 0; i < b.size(); ++i)
      left += static_cast<double>(b.sm(i)[got.dim]) < got.cut;
    EXPECT_EQ(got.left_count, left);
    EXPECT_GE(left, min_child);
    EXPECT_GE(b.size() - left, min_child);
  }
}

TEST(SplitTest, HandWorkedStepFunction) {
  // Tests that a step in S(t+1) along dimension 1 is cut at the midpoint of
  // the two values around the step, with zero remaining variance.
  ExemplarBlock b(2, 1);
  const float xs[] = {0.1f, 0.2f, 0.3f, 0.6f, 0.7f, 0.8f};
  for (int i = 0; i < 6; ++i) {
    const float sm[] = {static_cast<float>(i % 2), xs[i]};
    const float y[] = {xs[i] < 0.5f ? 0.0f : 1.0f};
    b.Append(sm, y);
  }
  SplitScratch scratch;
  const CutChoice c = FindBestCut(b, 1, scratch);
  ASSERT_TRUE(c.found);
  EXPECT_EQ(c.dim, 1u);
  EXPECT_DOUBLE_EQ(c.cut, 0.5 * (static_cast<double>(0.3f) + static_cast<double>(0.6f)));
  EXPECT_NEAR(c.cost, 0.0, 1e-12);
  EXPECT_EQ(c.left_count, 3u);
}

TEST(SplitTest, TiesGoToLowestDimensionThenLowestCut) {
  // Tests that when two dimensions carry the same information, the lower one
  // is cut, and that among equal cuts the lowest value wins.
  ExemplarBlock b(2, 1);
  for (int i = 0; i < 4; ++i) {
    const float sm[] = {static_cast<float>(i), static_cast<float>(i)};
    const float y[] = {0.0f};
    b.Append(sm, y);
  }
  SplitScratch scratch;
  const CutChoice c = FindBestCut(b, 1, scratch);
  ASSERT_TRUE(c.found);
  EXPECT_EQ(c.dim, 0u);
  EXPECT_DOUBLE_EQ(c.cut, 0.5);  // all cuts cost 0: the first is kept
}

TEST(SplitTest, BalancedTiesCutConstantOutputsInTheMiddle) {
  // Tests the binary-output option: on outputs all equal, every cut costs 0;
  // the paper's rule cuts off one exemplar, balanced_ties the middle. On
  // dimension 0 the values are 0..6 (7 rows): the largest smaller side is 3,
  // first reached at the cut 2.5 (3 left, 4 right). A cheaper cut still wins.
  ExemplarBlock b(2, 1);
  for (int i = 0; i < 7; ++i) {
    const float sm[] = {static_cast<float>(i), static_cast<float>(6 - i)};
    const float y[] = {1.0f};
    b.Append(sm, y);
  }
  SplitScratch scratch;
  const CutChoice paper = FindBestCut(b, 1, scratch);
  EXPECT_EQ(paper.dim, 0u);
  EXPECT_EQ(paper.left_count, 1u);
  const CutChoice balanced = FindBestCut(b, 1, scratch, true);
  EXPECT_EQ(balanced.dim, 0u);
  EXPECT_DOUBLE_EQ(balanced.cut, 2.5);
  EXPECT_EQ(balanced.left_count, 3u);
  EXPECT_EQ(balanced.cost, 0.0);

  ExemplarBlock one(1, 1);  // a single 1 among 0s at the top: cutting it off is cheapest
  for (int i = 0; i < 6; ++i) {
    const float sm[] = {static_cast<float>(i)};
    const float y[] = {i == 5 ? 1.0f : 0.0f};
    one.Append(sm, y);
  }
  const CutChoice c = FindBestCut(one, 1, scratch, true);
  EXPECT_DOUBLE_EQ(c.cut, 4.5);
  EXPECT_EQ(c.left_count, 5u);
}

TEST(SplitTest, NoCutWhenValuesAreEqualOrChildrenTooSmall) {
  // Tests that identical SM vectors, or a min_child_size that no cut meets,
  // give no cut rather than an empty child.
  ExemplarBlock same(2, 1);
  for (int i = 0; i < 10; ++i) {
    const float sm[] = {0.5f, 0.5f};
    const float y[] = {static_cast<float>(i)};
    same.Append(sm, y);
  }
  SplitScratch scratch;
  EXPECT_FALSE(FindBestCut(same, 1, scratch).found);

  ExemplarBlock lopsided(1, 1);
  for (int i = 0; i < 10; ++i) {
    const float sm[] = {i == 0 ? 0.0f : 1.0f};
    const float y[] = {static_cast<float>(i)};
    lopsided.Append(sm, y);
  }
  EXPECT_TRUE(FindBestCut(lopsided, 1, scratch).found);
  EXPECT_FALSE(FindBestCut(lopsided, 2, scratch).found);
}

// Tests that valid region parameters pass, at the bounds of min_child_size
// too, and that each bad field is named with the config's words.
TEST(RegionParamsTest, InvalidNamesTheBadField) {
  EXPECT_EQ(Invalid(RegionParams{}), std::nullopt);
  // T = 250: a splitting region holds 251, so each side can keep up to 125.
  EXPECT_EQ(Invalid(RegionParams{250, 125}), std::nullopt);
  EXPECT_EQ(Invalid(RegionParams{2, 1}), std::nullopt);
  EXPECT_EQ(Invalid(RegionParams{3, 2}), std::nullopt);
  auto e = Invalid(RegionParams{1, 1});
  ASSERT_TRUE(e);
  EXPECT_EQ(e->field, "split_threshold");
  EXPECT_EQ(e->reason, "must be at least 2, got 1");
  e = Invalid(RegionParams{250, 0});
  ASSERT_TRUE(e);
  EXPECT_EQ(e->field, "min_child_size");
  EXPECT_EQ(e->reason, "must be at least 1");
  e = Invalid(RegionParams{250, 126});
  ASSERT_TRUE(e);
  EXPECT_EQ(e->field, "min_child_size");
  EXPECT_EQ(e->reason, "must be at most (split_threshold + 1) / 2 = 125, got 126");
  e = Invalid(RegionParams{2, 2});
  ASSERT_TRUE(e);
  EXPECT_EQ(e->field, "min_child_size");
  // No overflow at the largest values.
  const std::size_t big = std::numeric_limits<std::size_t>::max();
  e = Invalid(RegionParams{big, big});
  ASSERT_TRUE(e);
  EXPECT_EQ(e->field, "min_child_size");
  EXPECT_EQ(Invalid(RegionParams{big, big / 2 + 1}), std::nullopt);
}

}  // namespace
}  // namespace iac
