#include "common/iac/learner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/iac/rng.h"

namespace iac {
namespace {

WorldSpec ToySpec() {
  WorldSpec s;
  s.name = "toy";
  s.motors = {{"a", 0.0, 1.0}, {"b", -1.0, 1.0}};
  s.sensors = {{"d", 0.0, 1.0}};
  return s;
}

class LearnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    regions_.split_threshold = 20;
    learner_ = std::make_unique<Learner>(ToySpec(), ExpertParams{}, regions_, ProgressParams{});
  }
  // y = 0.9 when a > 0.5, else 0.1: the first split must fall on a near 0.5.
  void Feed(int n, Rng& rng) {
    for (int i = 0; i < n; ++i) {
      const float sm[] = {static_cast<float>(rng.Uniform()), static_cast<float>(rng.Uniform(-1, 1)),
                          static_cast<float>(rng.Uniform())};
      const float y[] = {sm[0] > 0.5f ? 0.9f : 0.1f};
      learner_->Learn(sm, y, step_++);
    }
  }
  RegionParams regions_;
  std::unique_ptr<Learner> learner_;
  std::uint64_t step_ = 0;
};

TEST_F(LearnerTest, SplitsWhenARegionHoldsMoreThanT) {
  // Tests criterion C1: no split while the root holds T exemplars, a split
  // at the (T+1)-th, on the dimension that explains S(t+1).
  Rng rng(1);
  Feed(20, rng);
  EXPECT_EQ(learner_->partition().leaf_count(), 1u);
  Feed(1, rng);
  ASSERT_EQ(learner_->partition().splits().size(), 1u);
  const SplitEvent& s = learner_->partition().splits()[0];
  EXPECT_EQ(s.step, 20u);
  EXPECT_EQ(s.dim, 0u);
  EXPECT_NEAR(s.cut, 0.5, 0.2);
  EXPECT_EQ(s.left_count + s.right_count, 21u);
  EXPECT_EQ(learner_->exemplars(s.left).size(), s.left_count);
  for (std::size_t i = 0; i < learner_->exemplars(s.left).size(); ++i) {
    EXPECT_LT(learner_->exemplars(s.left).sm(i)[0], s.cut);
  }
  for (std::size_t i = 0; i < learner_->exemplars(s.right).size(); ++i) {
    EXPECT_GT(learner_->exemplars(s.right).sm(i)[0], s.cut);
  }
}

TEST_F(LearnerTest, EveryExemplarLivesInTheLeafThatCoversIt) {
  // Tests, after many splits, that the leaves partition the exemplars and
  // that each exemplar is found again by a walk from the root; no leaf holds
  // more than T.
  Rng rng(2);
  Feed(2000, rng);
  std::size_t total = 0;
  std::size_t leaves = 0;
  for (RegionId id = 0; id < learner_->partition().region_count(); ++id) {
    if (!learner_->partition().IsLeaf(id)) {
      EXPECT_EQ(learner_->exemplars(id).size(), 0u);
      continue;
    }
    ++leaves;
    const ExemplarBlock& b = learner_->exemplars(id);
    EXPECT_LE(b.size(), regions_.split_threshold);
    total += b.size();
    for (std::size_t i = 0; i < b.size(); ++i) EXPECT_EQ(learner_->partition().Locate(b.sm(i)), id);
  }
  EXPECT_EQ(total, 2000u);
  EXPECT_EQ(learner_->exemplar_count(), 2000u);
  EXPECT_EQ(leaves, learner_->partition().leaf_count());
}

TEST_F(LearnerTest, ErrorIsMeasuredBeforeLearning) {
  // Tests that e(t+1) is the squared error of the prediction made before the
  // exemplar is stored: the same exemplar twice gives its error, then 0.
  const float sm[] = {0.2f, 0.0f, 0.5f};
  const float y[] = {0.8f};
  const LearnResult first = learner_->Learn(sm, y, 0);
  // An empty region predicts the middle of the range, 0.5.
  EXPECT_NEAR(first.error, (0.8 - 0.5) * (0.8 - 0.5), 1e-7);
  const LearnResult second = learner_->Learn(sm, y, 1);
  EXPECT_EQ(second.error, 0.0);
  EXPECT_EQ(learner_->assessor().at(0).count(), 2u);
}

TEST_F(LearnerTest, RefusesBadInputAndKeepsWhatWasLearnt) {
  // Tests that NaN, a wrong size and out-of-range values are refused with a
  // message naming the channel, and that nothing learnt changes.
  Rng rng(4);
  Feed(30, rng);
  const auto count = learner_->exemplar_count();
  const auto regions = learner_->partition().region_count();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float good_sm[] = {0.5f, 0.0f, 0.5f};
  const float good_y[] = {0.5f};
  auto expect_refused = [&](std::span<const float> sm, std::span<const float> y, const char* word) {
    try {
      learner_->Learn(sm, y, 99);
      ADD_FAILURE() << "accepted bad input (" << word << ")";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  const float nan_sm[] = {nan, 0.0f, 0.5f};
  expect_refused(nan_sm, good_y, "'a'");
  const float short_sm[] = {0.5f, 0.0f};
  expect_refused(short_sm, good_y, "SM(t)");
  const float far_sm[] = {0.5f, 3.0f, 0.5f};
  expect_refused(far_sm, good_y, "'b'");
  const float bad_y[] = {1.5f};
  expect_refused(good_sm, bad_y, "'d'");
  const float nan_y[] = {nan};
  expect_refused(good_sm, nan_y, "'d'");
  const float two_y[] = {0.5f, 0.5f};
  expect_refused(good_sm, two_y, "S(t+1)");
  EXPECT_EQ(learner_->exemplar_count(), count);
  EXPECT_EQ(learner_->partition().region_count(), regions);
}

TEST_F(LearnerTest, IdenticalExemplarsNeverSplitAndAreRetriedLater) {
  // Tests that a region whose SM values are all equal keeps its exemplars
  // (no empty child) and splits once a distinct value arrives after the
  // retry point.
  const float sm[] = {0.5f, 0.5f, 0.5f};
  for (int i = 0; i < 30; ++i) {
    const float y[] = {static_cast<float>(i % 2)};
    learner_->Learn(sm, y, static_cast<std::uint64_t>(i));
  }
  EXPECT_EQ(learner_->partition().leaf_count(), 1u);
  const float other[] = {0.9f, 0.5f, 0.5f};
  const float y[] = {1.0f};
  for (int i = 0; i < 20; ++i) learner_->Learn(other, y, 100);
  EXPECT_EQ(learner_->partition().leaf_count(), 2u);
}

TEST(LearnerMonolithicTest, OneExpertSeesEveryExemplar) {
  // Tests footnote 2's variant: after a split, a prediction may use an
  // exemplar of another region, while errors still go to regional lists.
  RegionParams rp;
  rp.split_threshold = 4;
  ExpertParams ep;
  ep.monolithic = true;
  Learner mono(ToySpec(), ep, rp, ProgressParams{});
  Learner regional(ToySpec(), ExpertParams{}, rp, ProgressParams{});
  const float rows[5][4] = {
      {0.1f, 1, 0, 0}, {0.1f, 1, 0, 0}, {0.48f, 1, 0, 0}, {0.52f, -1, 0, 1}, {0.9f, -1, 0, 1}};
  for (int i = 0; i < 5; ++i) {
    mono.Learn(std::span(rows[i], 3), std::span(rows[i] + 3, 1), static_cast<std::uint64_t>(i));
    regional.Learn(std::span(rows[i], 3), std::span(rows[i] + 3, 1), static_cast<std::uint64_t>(i));
  }
  ASSERT_EQ(mono.partition().leaf_count(), 2u);
  ASSERT_EQ(mono.partition().splits()[0].dim, 0u);  // a and b tie: the lower dimension
  // Right of the cut on a, but nearest overall to the left exemplar (0.48, 1).
  const float q[] = {0.51f, 1.0f, 0.0f};
  float a[1], b[1];
  mono.Predict(q, a);
  regional.Predict(q, b);
  EXPECT_EQ(b[0], 1.0f);  // the right region's expert knows only y = 1
  EXPECT_EQ(a[0], 0.0f);  // the monolithic expert finds (0.48, 1) -> 0
  EXPECT_TRUE(mono.assessor().Contains(mono.partition().Locate(q)));
}

}  // namespace
}  // namespace iac

namespace iac {
namespace {

TEST(LearnerOptions, ABadRegionParameterIsInvalidAndTheConstructorAsserts) {
  // Validated once where the config becomes options (Invalid); the
  // constructor only asserts, naming the field.
  RegionParams r;
  r.split_threshold = 1;
  const auto bad = Invalid(r);
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->field, "split_threshold");
  EXPECT_DEATH(Learner(ToySpec(), ExpertParams{}, r, ProgressParams{}), "split_threshold");
}

}  // namespace
}  // namespace iac
