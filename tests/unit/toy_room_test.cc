// Behaviour of the toy room (paper §6): the three sound zones, the f2 arc
// geometry, clamping, seeding, and input and parameter validation.
#include "common/worlds/toy_room.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace iac {
namespace {

constexpr float kF2 = 0.5f;  // a frequency inside f2 with the default share
constexpr float kF3 = 0.9f;  // inside f3

float Step(ToyRoom& w, float l, float r, float f) {
  const std::array<float, 3> m{l, r, f};
  w.Act(m);
  return w.sensors()[0];
}

ToyRoomParams Noiseless() {
  ToyRoomParams p;
  p.sensor_noise = 0.0;
  return p;
}

// Puts a noiseless default room at true distance `quarters` * 0.25 by making
// the toy jump (f3) and then backing straight away from it in f2.
void GoTo(ToyRoom& w, int quarters) {
  Step(w, 0.0f, 0.0f, kF3);
  for (int i = 0; i < quarters; ++i) Step(w, -1.0f, -1.0f, kF2);
}

// Mean, variance and the lag-one correlation of a series.
struct Stats {
  double mean = 0.0, var = 0.0, lag1 = 0.0;
};
Stats Describe(const std::vector<double>& x) {
  Stats s;
  const auto n = static_cast<double>(x.size());
  for (double v : x) s.mean += v;
  s.mean /= n;
  for (double v : x) s.var += (v - s.mean) * (v - s.mean);
  s.var /= n;
  double c = 0.0;
  for (std::size_t i = 1; i < x.size(); ++i) c += (x[i - 1] - s.mean) * (x[i] - s.mean);
  s.lag1 = c / (n - 1.0) / s.var;
  return s;
}

double Correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const auto n = static_cast<double>(a.size());
  double ma = 0.0, mb = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= n;
  mb /= n;
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// Tests that the spec declares (left, right, frequency) -> (distance) with the paper's ranges.
TEST(ToyRoomTest, SpecDeclaresChannelsAndRanges) {
  ToyRoomParams p;
  p.max_distance = 2.0;
  const ToyRoom w(p);
  const WorldSpec& s = w.spec();
  EXPECT_EQ(s.name, "toy_room");
  ASSERT_EQ(s.motor_dim(), 3u);
  ASSERT_EQ(s.sensor_dim(), 1u);
  EXPECT_EQ(s.motors[0].name, "left");
  EXPECT_EQ(s.motors[1].name, "right");
  EXPECT_EQ(s.motors[2].name, "frequency");
  EXPECT_EQ(s.sensors[0].name, "distance");
  EXPECT_EQ(s.motors[0].lo, -1.0);
  EXPECT_EQ(s.motors[0].hi, 1.0);
  EXPECT_EQ(s.motors[1].lo, -1.0);
  EXPECT_EQ(s.motors[1].hi, 1.0);
  EXPECT_EQ(s.motors[2].lo, 0.0);
  EXPECT_EQ(s.motors[2].hi, 1.0);
  EXPECT_EQ(s.sensors[0].lo, 0.0);
  EXPECT_EQ(s.sensors[0].hi, 2.0);
  EXPECT_TRUE(s.primitives.empty());
  EXPECT_NO_THROW(s.Validate());
  EXPECT_EQ(w.LabelNames(), std::vector<std::string>{"zone"});
  EXPECT_EQ(w.sensors().size(), 1u);
}

// Tests that the same seed and actions give the same sensor sequence, and another seed does not.
TEST(ToyRoomTest, SameSeedSameSequence) {
  ToyRoom a, b, c;
  a.Reset(42);
  b.Reset(42);
  c.Reset(43);
  Rng actions(7);
  int differ = 0;
  for (int t = 0; t < 500; ++t) {
    const auto l = static_cast<float>(actions.Uniform(-1.0, 1.0));
    const auto r = static_cast<float>(actions.Uniform(-1.0, 1.0));
    const auto f = static_cast<float>(actions.Uniform());
    const float da = Step(a, l, r, f);
    const float db = Step(b, l, r, f);
    const float dc = Step(c, l, r, f);
    ASSERT_EQ(da, db) << "step " << t;
    differ += (da != dc) ? 1 : 0;
  }
  EXPECT_GT(differ, 250);
}

// Tests that Reset with a seed restores the initial state and stream after steps were taken.
TEST(ToyRoomTest, ResetRestoresInitialState) {
  ToyRoom w;
  w.Reset(5);
  const float d0 = w.sensors()[0];
  const float d1 = Step(w, 0.2f, -0.3f, 0.1f);
  for (int t = 0; t < 20; ++t) Step(w, 0.5f, 0.5f, 0.5f);
  w.Reset(5);
  EXPECT_EQ(w.sensors()[0], d0);
  EXPECT_EQ(Step(w, 0.2f, -0.3f, 0.1f), d1);
}

// Tests that the initial distance over many seeds is spread uniformly over [0, max_distance].
TEST(ToyRoomTest, InitialDistanceUniformOverSeeds) {
  ToyRoomParams p;
  p.max_distance = 2.0;
  ToyRoom w(p);
  std::vector<double> d;
  for (std::uint64_t seed = 0; seed < 4000; ++seed) {
    w.Reset(seed);
    const float v = w.sensors()[0];
    ASSERT_GE(v, 0.0f);
    ASSERT_LE(v, 2.0f);
    d.push_back(v);
  }
  const Stats s = Describe(d);
  EXPECT_NEAR(s.mean, 1.0, 0.05);
  EXPECT_NEAR(s.var, 4.0 / 12.0, 0.03);
}

// Tests that in f3 the sensed distance is 0 plus clamped noise: never negative, within a few sigma,
// about half exactly 0.
TEST(ToyRoomTest, F3DistanceIsZeroWithinNoise) {
  ToyRoom w;  // sensor_noise 0.01
  w.Reset(3);
  Rng actions(11);
  int zeros = 0;
  double sum = 0.0;
  const int n = 5000;
  for (int t = 0; t < n; ++t) {
    const float d = Step(w, static_cast<float>(actions.Uniform(-1.0, 1.0)),
                         static_cast<float>(actions.Uniform(-1.0, 1.0)),
                         static_cast<float>(actions.Uniform(0.67, 1.0)));
    ASSERT_GE(d, 0.0f);
    ASSERT_LE(d, 0.05f);  // 5 sigma
    zeros += (d == 0.0f) ? 1 : 0;
    sum += d;
  }
  EXPECT_NEAR(static_cast<double>(zeros) / n, 0.5, 0.03);
  // E[max(0, N(0, s))] = s / sqrt(2 pi).
  EXPECT_NEAR(sum / n, 0.01 / std::sqrt(2.0 * M_PI), 0.0005);
}

// Tests that in f3 without noise the distance is exactly 0 from anywhere.
TEST(ToyRoomTest, F3NoiselessIsExactlyZero) {
  ToyRoom w(Noiseless());
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    w.Reset(seed);
    EXPECT_EQ(Step(w, 1.0f, -0.5f, 1.0f), 0.0f);
  }
}

// Tests that in f1 the next distance is uniform and independent of the action and of the previous
// distance.
TEST(ToyRoomTest, F1DistanceIndependentOfAction) {
  ToyRoom w;
  w.Reset(17);
  Rng actions(23);
  std::vector<double> d, l, r, f, prev;
  const int n = 5000;
  float last = w.sensors()[0];
  for (int t = 0; t < n; ++t) {
    const double lt = actions.Uniform(-1.0, 1.0);
    const double rt = actions.Uniform(-1.0, 1.0);
    const double ft = actions.Uniform(0.0, 0.33);
    const float dt =
        Step(w, static_cast<float>(lt), static_cast<float>(rt), static_cast<float>(ft));
    ASSERT_GE(dt, 0.0f);
    ASSERT_LE(dt, 1.0f);
    d.push_back(dt);
    l.push_back(lt);
    r.push_back(rt);
    f.push_back(ft);
    prev.push_back(last);
    last = dt;
  }
  const Stats s = Describe(d);
  // Uniform on [0, 1]: mean 1/2 (sd of the mean 0.004), variance 1/12 (+ noise^2).
  EXPECT_NEAR(s.mean, 0.5, 0.02);
  EXPECT_NEAR(s.var, 1.0 / 12.0, 0.006);
  // |corr| of independent series of 5000 is below 0.05 with probability > 0.999.
  EXPECT_LT(std::fabs(Correlation(prev, d)), 0.05);
  EXPECT_LT(std::fabs(Correlation(l, d)), 0.05);
  EXPECT_LT(std::fabs(Correlation(r, d)), 0.05);
  EXPECT_LT(std::fabs(Correlation(f, d)), 0.05);
  // Histogram: each tenth of the range holds about a tenth of the draws.
  std::array<int, 10> bins{};
  for (double v : d) bins[static_cast<std::size_t>(std::min(9.0, v * 10.0))]++;
  for (int b : bins) EXPECT_NEAR(b, n / 10, 90);  // ~4.2 sd
}

// Tests that two f1 runs with opposite fixed actions have the same distance statistics.
TEST(ToyRoomTest, F1SameDistributionForDifferentActions) {
  ToyRoom a, b;
  a.Reset(1);
  b.Reset(2);
  std::vector<double> da, db;
  for (int t = 0; t < 5000; ++t) {
    da.push_back(Step(a, 1.0f, 1.0f, 0.0f));
    db.push_back(Step(b, -1.0f, 0.7f, 0.3f));
  }
  const Stats sa = Describe(da), sb = Describe(db);
  EXPECT_NEAR(sa.mean, sb.mean, 0.025);
  EXPECT_NEAR(sa.var, sb.var, 0.008);
  EXPECT_LT(std::fabs(sa.lag1), 0.05);
  EXPECT_LT(std::fabs(sb.lag1), 0.05);
}

// Tests that in f2 driving straight ahead at full speed from d = 0.5 gives 0.5 - 0.25 = 0.25.
TEST(ToyRoomTest, F2StraightAheadHandWorked) {
  ToyRoom w(Noiseless());
  w.Reset(0);
  GoTo(w, 2);  // 0 -> 0.25 -> 0.5 backing away
  ASSERT_EQ(w.sensors()[0], 0.5f);
  EXPECT_EQ(Step(w, 1.0f, 1.0f, kF2), 0.25f);
  // Half speed covers half the step.
  EXPECT_FLOAT_EQ(Step(w, 0.5f, 0.5f, kF2), 0.125f);
}

// Tests that a pure spin (l = -r) leaves the distance unchanged: v = 0, so the arc has no
// displacement.
TEST(ToyRoomTest, F2PureSpinKeepsDistance) {
  ToyRoom w(Noiseless());
  w.Reset(0);
  GoTo(w, 2);
  EXPECT_EQ(Step(w, -1.0f, 1.0f, kF2), 0.5f);
  EXPECT_EQ(Step(w, 1.0f, -1.0f, kF2), 0.5f);
  EXPECT_EQ(Step(w, -0.3f, 0.3f, kF2), 0.5f);
  EXPECT_EQ(Step(w, 0.0f, 0.0f, kF2), 0.5f);
}

// Tests that hand-computed arcs match: l = 0, r = 1 from d = 0.5 gives sqrt((0.5 - x)^2 + y^2) =
// 0.3902545.
TEST(ToyRoomTest, F2ArcHandComputed) {
  // v = (0 + 1)/2 * 0.25 = 0.125, w = (1 - 0)/2 * pi/2 = pi/4,
  // x = (v/w) sin w = (0.5/pi)(0.7071068) = 0.1125395,
  // y = (v/w)(1 - cos w) = (0.5/pi)(0.2928932) = 0.0466154,
  // d' = sqrt(0.3874605^2 + 0.0466154^2) = 0.3902545.
  ToyRoom w(Noiseless());
  w.Reset(0);
  GoTo(w, 2);
  EXPECT_NEAR(Step(w, 0.0f, 1.0f, kF2), 0.3902545, 1e-6);
  // Turning the other way (w = -pi/4) mirrors y, so the distance is the same.
  GoTo(w, 2);
  EXPECT_NEAR(Step(w, 1.0f, 0.0f, kF2), 0.3902545, 1e-6);
  // l = 1, r = 0.5 from 0.25: v = 0.1875, w = -pi/8,
  // x = 0.1875 sin(pi/8)/(pi/8) = 0.1827179, |y| = 0.1875 (1 - cos(pi/8))/(pi/8) = 0.0363448,
  // d' = sqrt(0.0672821^2 + 0.0363448^2) = 0.0764711.
  GoTo(w, 1);
  EXPECT_NEAR(Step(w, 1.0f, 0.5f, kF2), 0.0764711, 1e-6);
}

// Tests that the f2 map is non-linear: it depends on l and r separately, not only on l + r, and
// passing the toy folds the distance.
TEST(ToyRoomTest, F2IsNonLinear) {
  ToyRoom w(Noiseless());
  w.Reset(0);
  GoTo(w, 2);
  const float straight = Step(w, 0.5f, 0.5f, kF2);
  GoTo(w, 2);
  const float curved = Step(w, 0.0f, 1.0f, kF2);
  EXPECT_FLOAT_EQ(straight, 0.375f);
  EXPECT_GT(curved, straight + 0.01f);  // same l + r, different distance
  // From 0.25, full speed ahead reaches the toy, and a second step drives past it.
  GoTo(w, 1);
  EXPECT_EQ(Step(w, 1.0f, 1.0f, kF2), 0.0f);
  EXPECT_EQ(Step(w, 1.0f, 1.0f, kF2), 0.25f);
}

// Tests that f2 is a deterministic function of (l, r, d): with noise 0 the same state and action
// give the same distance.
TEST(ToyRoomTest, F2IsDeterministicWithoutNoise) {
  ToyRoom a(Noiseless()), b(Noiseless());
  a.Reset(1);
  b.Reset(99);
  GoTo(a, 3);
  GoTo(b, 3);
  Rng actions(5);
  for (int t = 0; t < 200; ++t) {
    const auto l = static_cast<float>(actions.Uniform(-1.0, 1.0));
    const auto r = static_cast<float>(actions.Uniform(-1.0, 1.0));
    ASSERT_EQ(Step(a, l, r, kF2), Step(b, l, r, kF2)) << "step " << t;
  }
}

// Tests that in f2 with default noise the sensed distance scatters around the noiseless one by
// about sensor_noise.
TEST(ToyRoomTest, F2NoiseHasDeclaredSpread) {
  ToyRoom w;
  w.Reset(8);
  double sum = 0.0, sum2 = 0.0;
  const int n = 4000;
  for (int t = 0; t < n; ++t) {
    // Pure spins keep the true distance; the last f1/f3 choice sets it.
    Step(w, 0.0f, 0.0f, kF3);
    Step(w, -1.0f, -1.0f, kF2);  // true distance 0.25
    const double e = Step(w, -1.0f, 1.0f, kF2) - 0.25;
    sum += e;
    sum2 += e * e;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.001);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.01, 0.001);
}

// Tests that the true distance is clamped at max_distance when backing into the wall, and noise is
// clamped at 0 and max.
TEST(ToyRoomTest, ClampsAtZeroAndMax) {
  ToyRoom w(Noiseless());
  w.Reset(0);
  GoTo(w, 4);
  ASSERT_EQ(w.sensors()[0], 1.0f);
  EXPECT_EQ(Step(w, -1.0f, -1.0f, kF2), 1.0f);  // 1.25 clamped
  // The clamp applies to the true distance: one step forward then gives 0.75.
  EXPECT_EQ(Step(w, 1.0f, 1.0f, kF2), 0.75f);

  ToyRoomParams p;
  p.sensor_noise = 0.5;
  ToyRoom loud(p);
  loud.Reset(4);
  int at_zero = 0, at_max = 0;
  Rng actions(9);
  for (int t = 0; t < 2000; ++t) {
    const float d =
        Step(loud, static_cast<float>(actions.Uniform(-1.0, 1.0)),
             static_cast<float>(actions.Uniform(-1.0, 1.0)), static_cast<float>(actions.Uniform()));
    ASSERT_GE(d, 0.0f);
    ASSERT_LE(d, 1.0f);
    at_zero += (d == 0.0f) ? 1 : 0;
    at_max += (d == 1.0f) ? 1 : 0;
  }
  EXPECT_GT(at_zero, 100);
  EXPECT_GT(at_max, 100);
  EXPECT_NO_THROW(loud.spec().CheckSensors(loud.sensors()));
}

// Tests that a NaN, a wrong size or an out-of-range value throws naming the channel and leaves
// state and stream unchanged.
TEST(ToyRoomTest, BadActionThrowsAndKeepsState) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  struct Case {
    std::vector<float> m;
    std::string names;
  };
  const std::vector<Case> cases = {
      {{nan, 0.0f, 0.5f}, "left"},
      {{0.0f, nan, 0.5f}, "right"},
      {{0.0f, 0.0f, nan}, "frequency"},
      {{1.5f, 0.0f, 0.5f}, "left"},
      {{0.0f, -1.01f, 0.5f}, "right"},
      {{0.0f, 0.0f, 1.1f}, "frequency"},
      {{0.0f, 0.0f, -0.1f}, "frequency"},
      {{inf, 0.0f, 0.5f}, "left"},
      {{0.0f, 0.0f}, "3 motors"},
      {{0.0f, 0.0f, 0.5f, 0.0f}, "3 motors"},
      {{}, "3 motors"},
  };
  ToyRoom w, twin;
  w.Reset(12);
  twin.Reset(12);
  for (const Case& c : cases) {
    const float before = w.sensors()[0];
    try {
      w.Act(c.m);
      ADD_FAILURE() << "no throw for case naming " << c.names;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.names), std::string::npos) << e.what();
    }
    EXPECT_EQ(w.sensors()[0], before);
    // The generator did not advance: w stays in step with a twin that never saw the bad action.
    EXPECT_EQ(Step(w, 0.1f, 0.2f, 0.2f), Step(twin, 0.1f, 0.2f, 0.2f));
  }
}

// Tests that the range ends themselves are accepted.
TEST(ToyRoomTest, RangeEndsAccepted) {
  ToyRoom w;
  EXPECT_NO_THROW(Step(w, -1.0f, 1.0f, 0.0f));
  EXPECT_NO_THROW(Step(w, 1.0f, -1.0f, 1.0f));
}

// Tests that Invalid names each bad constant, with the config's words, and
// that the constructor aborts on it.
TEST(ToyRoomTest, BadParamsNameTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    double ToyRoomParams::*field;
    double value;
    const char* name;
  };
  const std::vector<Case> cases = {
      {&ToyRoomParams::unlearnable_share, -0.1, "unlearnable_share"},
      {&ToyRoomParams::unlearnable_share, 1.0, "unlearnable_share"},
      {&ToyRoomParams::unlearnable_share, nan, "unlearnable_share"},
      {&ToyRoomParams::max_distance, 0.0, "max_distance"},
      {&ToyRoomParams::max_distance, -1.0, "max_distance"},
      {&ToyRoomParams::max_distance, inf, "max_distance"},
      {&ToyRoomParams::step_length, 0.0, "step_length"},
      {&ToyRoomParams::step_length, nan, "step_length"},
      {&ToyRoomParams::turn_angle, 0.0, "turn_angle"},
      {&ToyRoomParams::turn_angle, -1.0, "turn_angle"},
      {&ToyRoomParams::turn_angle, inf, "turn_angle"},
      {&ToyRoomParams::sensor_noise, -0.01, "sensor_noise"},
      {&ToyRoomParams::sensor_noise, nan, "sensor_noise"},
  };
  for (const Case& c : cases) {
    ToyRoomParams p;
    p.*c.field = c.value;
    const auto e = Invalid(p);
    ASSERT_TRUE(e) << "accepted " << c.name << " = " << c.value;
    EXPECT_EQ(e->field, c.name);
    if (!std::isfinite(c.value)) {
      EXPECT_EQ(e->reason, "must be a finite number");
    }
  }
  ToyRoomParams p;
  p.unlearnable_share = 1.2;
  EXPECT_EQ(Invalid(p)->reason, "must be in [0, 1) (got 1.2)");
  p = {};
  p.max_distance = -1.0;
  EXPECT_EQ(Invalid(p)->reason, "must be finite and > 0 (got -1)");
  p = {};
  p.sensor_noise = -0.01;
  EXPECT_EQ(Invalid(p)->reason, "must be finite and >= 0 (got -0.01)");
  EXPECT_EQ(Invalid(ToyRoomParams{}), std::nullopt);
  ToyRoomParams ok;
  ok.unlearnable_share = 0.0;
  ok.sensor_noise = 0.0;
  EXPECT_EQ(Invalid(ok), std::nullopt);
  EXPECT_NO_THROW(ToyRoom{ok});
  ToyRoomParams bad;
  bad.step_length = 0.0;
  EXPECT_DEATH(ToyRoom{bad}, "invalid toy_room.step_length: must be finite and > 0 \\(got 0\\)");
}

// Tests that the default zones put the borders at 1/3 and 2/3, agreeing with the paper's f1, f2,
// f3.
TEST(ToyRoomTest, DefaultZonesMatchPaper) {
  const ToyRoom w;
  EXPECT_EQ(w.Zone(0.0), 0);
  EXPECT_EQ(w.Zone(0.33), 0);
  EXPECT_EQ(w.Zone(std::nextafter(1.0 / 3.0, 0.0)), 0);
  EXPECT_EQ(w.Zone(1.0 / 3.0), 1);
  EXPECT_EQ(w.Zone(0.34), 1);
  EXPECT_EQ(w.Zone(0.66), 1);
  EXPECT_EQ(w.Zone(std::nextafter(2.0 / 3.0, 0.0)), 1);
  EXPECT_EQ(w.Zone(2.0 / 3.0), 2);
  EXPECT_EQ(w.Zone(0.67), 2);
  EXPECT_EQ(w.Zone(1.0), 2);
}

// Tests that sweeping unlearnable_share moves both borders to u and u + (1 - u)/2, and the
// behaviour follows.
TEST(ToyRoomTest, UnlearnableShareMovesBorders) {
  for (double u : {0.0, 0.1, 0.5, 0.8}) {
    ToyRoomParams p;
    p.unlearnable_share = u;
    p.sensor_noise = 0.0;
    ToyRoom w(p);
    const double b2 = (1.0 + u) / 2.0;  // = u + (1 - u)/2
    if (u > 0.0) {
      EXPECT_EQ(w.Zone(0.0), 0) << u;
      EXPECT_EQ(w.Zone(std::nextafter(u, 0.0)), 0) << u;
    }
    EXPECT_EQ(w.Zone(u), 1) << u;
    EXPECT_EQ(w.Zone(std::nextafter(b2, 0.0)), 1) << u;
    EXPECT_EQ(w.Zone(b2), 2) << u;
    EXPECT_EQ(w.Zone(1.0), 2) << u;
    // Just above u the toy stays still (a spin keeps the distance); near 1 it jumps to 0.
    const auto f2 = static_cast<float>(u + 0.01);
    const auto f3 = 0.999f;
    Step(w, 0.0f, 0.0f, f3);
    EXPECT_EQ(w.sensors()[0], 0.0f) << u;
    Step(w, -1.0f, -1.0f, f2);
    EXPECT_EQ(w.sensors()[0], 0.25f) << u;
    EXPECT_EQ(Step(w, -1.0f, 1.0f, f2), 0.25f) << u;
  }
  // With u = 0.5, a frequency of 0.4 is unlearnable, whereas by default it is in f2.
  ToyRoomParams p;
  p.unlearnable_share = 0.5;
  const ToyRoom half(p);
  EXPECT_EQ(half.Zone(0.4), 0);
  EXPECT_EQ(ToyRoom{}.Zone(0.4), 1);
}

// Tests that Label writes the zone of the action's frequency and rejects a wrong-sized output.
TEST(ToyRoomTest, LabelIsZone) {
  ToyRoom w;
  std::array<int, 1> out{-1};
  const std::array<float, 1> s{0.3f};
  for (const auto& [f, z] : std::vector<std::pair<float, int>>{{0.1f, 0}, {0.5f, 1}, {0.9f, 2}}) {
    const std::array<float, 3> m{0.0f, 0.0f, f};
    w.Label(m, s, out);
    EXPECT_EQ(out[0], z);
  }
  std::array<int, 2> too_big{};
  const std::array<float, 3> m{0.0f, 0.0f, 0.5f};
  EXPECT_THROW(w.Label(m, s, too_big), std::invalid_argument);
}

}  // namespace
}  // namespace iac
