#include "common/iac/expert.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <numeric>

#include "common/iac/rng.h"

namespace iac {
namespace {

WorldSpec Spec(std::size_t motors, std::size_t sensors) {
  WorldSpec s;
  s.name = "test";
  for (std::size_t i = 0; i < motors; ++i)
    s.motors.push_back({"m" + std::to_string(i), -1.0, 1.0 + static_cast<double>(i)});
  for (std::size_t i = 0; i < sensors; ++i)
    s.sensors.push_back({"s" + std::to_string(i), 0.0, 10.0});
  return s;
}

class ExpertTest : public ::testing::Test {
 protected:
  void SetUp() override {
    spec_ = Spec(3, 2);
    block_ = ExemplarBlock(spec_.sm_dim(), spec_.sensor_dim());
    Rng rng(11);
    std::vector<float> sm(spec_.sm_dim()), y(spec_.sensor_dim());
    for (int i = 0; i < 300; ++i) {
      for (std::size_t j = 0; j < sm.size(); ++j) {
        sm[j] = static_cast<float>(rng.Uniform(spec_.sm_lo(j), spec_.sm_hi(j)));
      }
      y[0] = static_cast<float>(rng.Uniform(0, 10));
      y[1] = static_cast<float>(i);
      block_.Append(sm, y);
    }
  }
  // Normalised squared distance computed in double, the linear-scan oracle.
  double Dist(std::span<const float> a, std::span<const float> b) const {
    double d = 0;
    for (std::size_t j = 0; j < a.size(); ++j) {
      const double r = spec_.sm_hi(j) - spec_.sm_lo(j);
      const double x = (static_cast<double>(a[j]) - b[j]) / r;
      d += x * x;
    }
    return d;
  }
  WorldSpec spec_;
  ExemplarBlock block_;
};

TEST_F(ExpertTest, NearestNeighbourMatchesLinearScan) {
  // Tests that the nearest-neighbour expert returns the S(t+1) of the row
  // nearest under the range-normalised metric, for many random queries.
  ExpertFactory f(ExpertParams{}, spec_);
  auto e = f.Make();
  Rng rng(5);
  std::vector<float> q(spec_.sm_dim()), out(2);
  for (int t = 0; t < 500; ++t) {
    for (std::size_t j = 0; j < q.size(); ++j)
      q[j] = static_cast<float>(rng.Uniform(spec_.sm_lo(j), spec_.sm_hi(j)));
    std::size_t best = 0;
    for (std::size_t i = 1; i < block_.size(); ++i) {
      if (Dist(block_.sm(i), q) < Dist(block_.sm(best), q)) best = i;
    }
    e->Predict(block_, q, out);
    EXPECT_EQ(out[1], block_.outcome(best)[1]) << "query " << t;
  }
}

TEST_F(ExpertTest, NearestRowsAreTheKClosest) {
  // Tests that NearestRows returns the k rows of smallest distance, nearest
  // first, against a full sort.
  Rng rng(6);
  std::vector<float> q(spec_.sm_dim());
  const Metric metric(spec_);
  for (int t = 0; t < 100; ++t) {
    for (std::size_t j = 0; j < q.size(); ++j)
      q[j] = static_cast<float>(rng.Uniform(spec_.sm_lo(j), spec_.sm_hi(j)));
    std::vector<std::size_t> all(block_.size());
    std::iota(all.begin(), all.end(), 0);
    std::stable_sort(all.begin(), all.end(),
                     [&](auto a, auto b) { return Dist(block_.sm(a), q) < Dist(block_.sm(b), q); });
    const auto got = NearestRows(block_, metric, q, 7);
    ASSERT_EQ(got.size(), 7u);
    for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(got[i], all[i]);
  }
}

TEST_F(ExpertTest, KnnAveragesTheKNearest) {
  // Tests that k-NN predicts the mean S(t+1) of the k nearest rows.
  ExpertParams p;
  p.kind = ExpertKind::kKnn;
  p.k = 4;
  ExpertFactory f(p, spec_);
  auto e = f.Make();
  std::vector<float> q = {0.1f, 0.2f, 0.3f, 5.0f, 5.0f}, out(2);
  const auto rows = NearestRows(block_, f.metric(), q, 4);
  double mean = 0;
  for (auto r : rows) mean += block_.outcome(r)[1];
  e->Predict(block_, q, out);
  EXPECT_NEAR(out[1], mean / 4, 1e-4);
}

TEST_F(ExpertTest, LwrRecoversAnAffineMap) {
  // Tests that LWR predicts an affine function of SM exactly (up to the tiny
  // ridge), where nearest neighbour cannot.
  ExemplarBlock b(spec_.sm_dim(), 2);
  Rng rng(9);
  auto f = [](std::span<const float> x) {
    return 1.0 + 0.5 * x[0] - 0.25 * x[1] + 0.1 * x[2] + 0.2 * x[3];
  };
  std::vector<float> sm(spec_.sm_dim()), y(2);
  for (int i = 0; i < 200; ++i) {
    for (std::size_t j = 0; j < sm.size(); ++j)
      sm[j] = static_cast<float>(rng.Uniform(spec_.sm_lo(j), spec_.sm_hi(j)));
    y[0] = static_cast<float>(f(sm));
    y[1] = 2.0f;
    b.Append(sm, y);
  }
  ExpertParams p;
  p.kind = ExpertKind::kLwr;
  p.k = 30;
  ExpertFactory fac(p, spec_);
  auto e = fac.Make();
  std::vector<float> q = {0.05f, 0.5f, 1.0f, 2.0f, 3.0f}, out(2);
  e->Predict(b, q, out);
  EXPECT_NEAR(out[0], f(q), 1e-3);
  EXPECT_NEAR(out[1], 2.0, 1e-4);
}

TEST_F(ExpertTest, EmptyRegionPredictsTheMiddleOfTheRanges) {
  // Tests that an expert with no exemplar predicts the centre of the declared
  // sensor ranges, for every kind.
  for (ExpertKind k : {ExpertKind::kNearestNeighbour, ExpertKind::kKnn, ExpertKind::kLwr}) {
    ExpertParams p;
    p.kind = k;
    ExpertFactory f(p, spec_);
    std::vector<float> q(spec_.sm_dim(), 0.0f), out(2, -1.0f);
    f.Make()->Predict(ExemplarBlock(spec_.sm_dim(), 2), q, out);
    EXPECT_EQ(out[0], 5.0f);
    EXPECT_EQ(out[1], 5.0f);
  }
}

// The field Invalid() names, or "" when it accepts.
std::string BadField(const ExpertParams& p) {
  const auto e = Invalid(p);
  return e ? e->field : "";
}

// Tests that valid expert parameters pass and that each bad field is named
// with the config's words.
TEST(ExpertParamsTest, InvalidNamesTheBadField) {
  EXPECT_EQ(Invalid(ExpertParams{}), std::nullopt);
  ExpertParams p;
  p.kind = ExpertKind::kLwr;
  p.k = 1;
  p.lwr_ridge = 0.0;
  EXPECT_EQ(Invalid(p), std::nullopt);
  p = {};
  p.kind = static_cast<ExpertKind>(9);
  EXPECT_EQ(BadField(p), "kind");
  EXPECT_EQ(Invalid(p)->reason, "unknown value 9");
  p = {};
  p.k = 0;
  EXPECT_EQ(BadField(p), "k");
  EXPECT_EQ(Invalid(p)->reason, "must be at least 1");
  p = {};
  p.lwr_ridge = -1e-9;
  EXPECT_EQ(BadField(p), "lwr_ridge");
  EXPECT_EQ(Invalid(p)->reason, "must be >= 0");
  p.lwr_ridge = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Invalid(p)->reason, "must be a finite number");
}

// Tests that the factory asserts its parameters: it aborts, naming the field.
TEST(ExpertParamsTest, FactoryAbortsOnInvalidParameters) {
  ExpertParams p;
  p.k = 0;
  const WorldSpec spec = Spec(1, 1);
  EXPECT_DEATH(ExpertFactory(p, spec), "invalid expert.k: must be at least 1");
}

}  // namespace
}  // namespace iac
