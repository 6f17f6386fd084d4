// Behaviour of the playground (paper §7): gaze, bite and bash rules with
// hand-chosen actions, the spontaneous oscillation stream, the observer's
// labels, and input and parameter validation.
#include "common/worlds/playground.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace iac {
namespace {

using Action = std::array<float, 5>;
using Sense = std::array<float, 3>;

Action Look(float pan, float tilt) { return {pan, tilt, -1.0f, -1.0f, -1.0f}; }
Action Bite(float pan, float tilt, float depth) { return {pan, tilt, -1.0f, -1.0f, depth}; }
Action Bash(float pan, float tilt, float strength, float angle) {
  return {pan, tilt, strength, angle, -1.0f};
}

// Default objects: bitable at (0.25, 0.3), bashable at (0.75, 0.3), radius 0.15.
const Action kLookBitable = Look(0.25f, 0.3f);
const Action kLookBashable = Look(0.75f, 0.3f);
const Action kLookNowhere = Look(0.5f, 0.8f);

PlaygroundParams Quiet() {
  PlaygroundParams p;
  p.spontaneous_oscillation = 0.0;
  return p;
}

Sense Step(Playground& w, const Action& m) {
  w.Act(m);
  const auto s = w.sensors();
  return {s[0], s[1], s[2]};
}

// A uniformly random valid action: look, bite or bash with equal probability.
Action RandomAction(Rng& rng) {
  const auto u = [&] { return static_cast<float>(rng.Uniform()); };
  const float pan = u(), tilt = u();
  switch (rng.Below(3)) {
    case 0:
      return Look(pan, tilt);
    case 1:
      return Bite(pan, tilt, u());
    default: {
      const float strength = u();
      return Bash(pan, tilt, strength, u());
    }
  }
}

std::array<int, 4> Labels(const Playground& w, const Action& m, const Sense& s) {
  std::array<int, 4> out{-1, -1, -1, -1};
  w.Label(m, s, out);
  return out;
}

// Tests that the spec declares the paper's five motors, three binary sensors and the two exclusive
// primitives.
TEST(PlaygroundTest, SpecDeclaresChannelsAndPrimitives) {
  const Playground w;
  const WorldSpec& s = w.spec();
  EXPECT_EQ(s.name, "playground");
  ASSERT_EQ(s.motor_dim(), 5u);
  ASSERT_EQ(s.sensor_dim(), 3u);
  const std::vector<std::string> motors{"pan", "tilt", "bash_strength", "bash_angle",
                                        "crouch_depth"};
  const std::vector<std::string> sensors{"object_seen", "bitten", "oscillation"};
  for (std::size_t j = 0; j < 5; ++j) {
    EXPECT_EQ(s.motors[j].name, motors[j]);
    EXPECT_EQ(s.motors[j].lo, 0.0);
    EXPECT_EQ(s.motors[j].hi, 1.0);
  }
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ(s.sensors[j].name, sensors[j]);
    EXPECT_EQ(s.sensors[j].lo, 0.0);
    EXPECT_EQ(s.sensors[j].hi, 1.0);
  }
  ASSERT_EQ(s.primitives.size(), 2u);
  EXPECT_EQ(s.primitives[0].name, "bash");
  EXPECT_EQ(s.primitives[0].motor_dims, (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(s.primitives[0].off_value, -1.0);
  EXPECT_EQ(s.primitives[1].name, "bite");
  EXPECT_EQ(s.primitives[1].motor_dims, (std::vector<std::size_t>{4}));
  EXPECT_EQ(s.primitives[1].off_value, -1.0);
  EXPECT_TRUE(s.exclusive_primitives);
  EXPECT_NO_THROW(s.Validate());
  EXPECT_EQ(w.LabelNames(), (std::vector<std::string>{"kind", "gaze", "bite", "bash"}));
}

// Tests that the state is all zeros after construction and after Reset, whatever came before.
TEST(PlaygroundTest, ResetZerosState) {
  Playground w(Quiet());
  ASSERT_EQ(w.sensors().size(), 3u);
  for (float v : w.sensors()) EXPECT_EQ(v, 0.0f);
  Step(w, Bite(0.25f, 0.3f, 0.6f));
  EXPECT_EQ(w.sensors()[1], 1.0f);
  w.Reset(9);
  for (float v : w.sensors()) EXPECT_EQ(v, 0.0f);
}

// Tests that the same seed and actions give the same sensor sequence, and another seed a different
// one.
TEST(PlaygroundTest, SameSeedSameSequence) {
  PlaygroundParams p;
  p.spontaneous_oscillation = 0.3;
  Playground a(p), b(p), c(p);
  a.Reset(77);
  b.Reset(77);
  c.Reset(78);
  Rng actions(1);
  int differ = 0;
  for (int t = 0; t < 1000; ++t) {
    const Action m = RandomAction(actions);
    const Sense sa = Step(a, m);
    ASSERT_EQ(sa, Step(b, m)) << "step " << t;
    differ += (sa != Step(c, m)) ? 1 : 0;
  }
  EXPECT_GT(differ, 200);
  a.Reset(77);
  b.Reset(77);
  for (int t = 0; t < 100; ++t) ASSERT_EQ(Step(a, kLookNowhere), Step(b, kLookNowhere));
}

// Tests that Ov is 1 exactly when the gaze is within gaze_radius of either object.
TEST(PlaygroundTest, ObjectSeenByGaze) {
  Playground w(Quiet());
  EXPECT_EQ(Step(w, kLookBitable), (Sense{1, 0, 0}));
  EXPECT_EQ(Step(w, kLookBashable), (Sense{1, 0, 0}));
  EXPECT_EQ(Step(w, kLookNowhere), (Sense{0, 0, 0}));
  EXPECT_EQ(Step(w, Look(0.25f + 0.14f, 0.3f)), (Sense{1, 0, 0}));
  EXPECT_EQ(Step(w, Look(0.25f + 0.16f, 0.3f)), (Sense{0, 0, 0}));
  EXPECT_EQ(Step(w, Look(0.75f, 0.3f - 0.14f)), (Sense{1, 0, 0}));
  EXPECT_EQ(Step(w, Look(0.75f, 0.3f + 0.16f)), (Sense{0, 0, 0}));
  // Off-axis: (0.1, 0.1) from the bitable object is 0.141 away (seen), (0.11, 0.11) is 0.156 (not).
  EXPECT_EQ(Step(w, Look(0.35f, 0.4f)), (Sense{1, 0, 0}));
  EXPECT_EQ(Step(w, Look(0.36f, 0.41f)), (Sense{0, 0, 0}));
  // Gaze rules hold whatever primitive runs.
  EXPECT_EQ(Step(w, Bite(0.5f, 0.8f, 0.6f))[0], 0.0f);
  EXPECT_EQ(Step(w, Bash(0.25f, 0.3f, 0.1f, 0.9f))[0], 1.0f);
}

// Tests that a bite succeeds only when looking at the bitable object with the depth within
// tolerance of 0.6.
TEST(PlaygroundTest, BiteNeedsGazeAndDepth) {
  Playground w(Quiet());
  EXPECT_EQ(Step(w, Bite(0.25f, 0.3f, 0.6f)), (Sense{1, 1, 0}));
  EXPECT_EQ(Step(w, Bite(0.25f, 0.3f, 0.7f)), (Sense{1, 1, 0}));
  EXPECT_EQ(Step(w, Bite(0.25f, 0.3f, 0.5f)), (Sense{1, 1, 0}));
  EXPECT_EQ(Step(w, Bite(0.3f, 0.4f, 0.62f)), (Sense{1, 1, 0}));  // off-centre but in the disc
  // Depth out of tolerance.
  EXPECT_EQ(Step(w, Bite(0.25f, 0.3f, 0.8f)), (Sense{1, 0, 0}));
  EXPECT_EQ(Step(w, Bite(0.25f, 0.3f, 0.4f)), (Sense{1, 0, 0}));
  EXPECT_EQ(Step(w, Bite(0.25f, 0.3f, 0.0f)), (Sense{1, 0, 0}));
  EXPECT_EQ(Step(w, Bite(0.25f, 0.3f, 1.0f)), (Sense{1, 0, 0}));
  // Right depth, wrong gaze: the bashable object cannot be bitten, nor empty space.
  EXPECT_EQ(Step(w, Bite(0.75f, 0.3f, 0.6f)), (Sense{1, 0, 0}));
  EXPECT_EQ(Step(w, Bite(0.5f, 0.8f, 0.6f)), (Sense{0, 0, 0}));
  EXPECT_EQ(Step(w, Bite(0.25f, 0.5f, 0.6f)), (Sense{0, 0, 0}));
  // Bashing the bitable object with any parameters bites nothing.
  EXPECT_EQ(Step(w, Bash(0.25f, 0.3f, 0.6f, 0.6f)), (Sense{1, 0, 0}));
  // Looking only never bites.
  EXPECT_EQ(Step(w, kLookBitable), (Sense{1, 0, 0}));
}

// Tests that a bash is seen oscillating only with gaze on the bashable object, the angle near 0.4
// and strength >= 0.5.
TEST(PlaygroundTest, BashNeedsGazeAngleAndStrength) {
  Playground w(Quiet());
  EXPECT_EQ(Step(w, Bash(0.75f, 0.3f, 0.8f, 0.4f)), (Sense{1, 0, 1}));
  EXPECT_EQ(Step(w, Bash(0.75f, 0.3f, 0.5f, 0.4f)), (Sense{1, 0, 1}));  // strength at the threshold
  EXPECT_EQ(Step(w, Bash(0.75f, 0.3f, 1.0f, 0.3f)), (Sense{1, 0, 1}));
  EXPECT_EQ(Step(w, Bash(0.75f, 0.3f, 1.0f, 0.5f)), (Sense{1, 0, 1}));
  EXPECT_EQ(Step(w, Bash(0.8f, 0.2f, 0.9f, 0.45f)), (Sense{1, 0, 1}));  // off-centre gaze
  // Each condition missing alone.
  EXPECT_EQ(Step(w, Bash(0.75f, 0.3f, 0.3f, 0.4f)), (Sense{1, 0, 0}));   // too weak
  EXPECT_EQ(Step(w, Bash(0.75f, 0.3f, 0.49f, 0.4f)), (Sense{1, 0, 0}));  // just too weak
  EXPECT_EQ(Step(w, Bash(0.75f, 0.3f, 0.8f, 0.7f)), (Sense{1, 0, 0}));   // angle too high
  EXPECT_EQ(Step(w, Bash(0.75f, 0.3f, 0.8f, 0.2f)), (Sense{1, 0, 0}));   // angle too low
  EXPECT_EQ(Step(w, Bash(0.25f, 0.3f, 0.8f, 0.4f)), (Sense{1, 0, 0}));   // gaze on bitable
  EXPECT_EQ(Step(w, Bash(0.5f, 0.8f, 0.8f, 0.4f)), (Sense{0, 0, 0}));    // gaze on nothing
  EXPECT_EQ(Step(w, Bash(0.75f, 0.5f, 0.8f, 0.4f)), (Sense{0, 0, 0}));   // just off the disc
  // Biting or looking at the bashable object does not make it oscillate.
  EXPECT_EQ(Step(w, Bite(0.75f, 0.3f, 0.4f)), (Sense{1, 0, 0}));
  EXPECT_EQ(Step(w, kLookBashable), (Sense{1, 0, 0}));
}

// Tests that the world is memoryless: the same action gives the same sensors whatever came before.
TEST(PlaygroundTest, MemorylessBetweenActions) {
  Playground w(Quiet());
  Rng actions(3);
  const std::vector<Action> probes = {kLookBitable, Bite(0.25f, 0.3f, 0.6f),
                                      Bash(0.75f, 0.3f, 0.8f, 0.4f), kLookNowhere};
  std::vector<Sense> first;
  for (const Action& m : probes) first.push_back(Step(w, m));
  for (int round = 0; round < 50; ++round) {
    for (int k = 0; k < 7; ++k) Step(w, RandomAction(actions));
    for (std::size_t i = 0; i < probes.size(); ++i) ASSERT_EQ(Step(w, probes[i]), first[i]);
  }
}

// Tests that the spontaneous oscillation fires at rate p on any action, and never touches Ov or Bi.
TEST(PlaygroundTest, SpontaneousRateMatchesP) {
  for (double p : {0.02, 0.2, 0.5}) {
    PlaygroundParams params;
    params.spontaneous_oscillation = p;
    Playground w(params);
    w.Reset(31);
    const int n = 20000;
    int fired_look = 0, fired_bite = 0;
    for (int t = 0; t < n; ++t) {
      const Sense a = Step(w, kLookNowhere);
      ASSERT_EQ(a[0], 0.0f);
      ASSERT_EQ(a[1], 0.0f);
      fired_look += a[2] == 1.0f ? 1 : 0;
      const Sense b = Step(w, Bite(0.25f, 0.3f, 0.6f));
      ASSERT_EQ(b[0], 1.0f);
      ASSERT_EQ(b[1], 1.0f);
      fired_bite += b[2] == 1.0f ? 1 : 0;
    }
    // 5 standard deviations of a binomial proportion over n draws.
    const double tol = 5.0 * std::sqrt(p * (1.0 - p) / n);
    EXPECT_NEAR(static_cast<double>(fired_look) / n, p, tol) << p;
    EXPECT_NEAR(static_cast<double>(fired_bite) / n, p, tol) << p;
  }
}

// Tests that the spontaneous events form one stream independent of the actions chosen.
TEST(PlaygroundTest, SpontaneousStreamIndependentOfActions) {
  PlaygroundParams p;
  p.spontaneous_oscillation = 0.3;
  Playground a(p), b(p);
  a.Reset(4);
  b.Reset(4);
  Rng actions(8);
  int fired = 0;
  for (int t = 0; t < 2000; ++t) {
    // a always looks at nothing; b does anything, including successful bashes.
    const Sense sa = Step(a, kLookNowhere);
    const Action m = (t % 5 == 0) ? Bash(0.75f, 0.3f, 0.8f, 0.4f) : RandomAction(actions);
    const Sense sb = Step(b, m);
    std::array<int, 4> lab = Labels(b, m, sb);
    fired += sa[2] == 1.0f ? 1 : 0;
    if (lab[3] == 0) {
      ASSERT_EQ(sa[2], sb[2]) << "step " << t;  // only the stream can fire
    } else {
      ASSERT_EQ(sb[2], 1.0f);
    }
  }
  EXPECT_GT(fired, 400);
}

// Tests that with spontaneous_oscillation = 0 the oscillation sensor fires only on successful
// bashes.
TEST(PlaygroundTest, NoSpontaneousMeansNoFalseOscillation) {
  Playground w(Quiet());
  w.Reset(6);
  Rng actions(12);
  int bashes = 0;
  for (int t = 0; t < 20000; ++t) {
    const Action m = RandomAction(actions);
    const Sense s = Step(w, m);
    const std::array<int, 4> lab = Labels(w, m, s);
    ASSERT_EQ(s[2], lab[3] == 1 ? 1.0f : 0.0f) << "step " << t;
    bashes += lab[3];
  }
  // Random bashes succeed rarely: P = 1/3 * (pi 0.15^2) * 0.3 * 0.5 ~ 0.0035.
  EXPECT_GT(bashes, 20);
  EXPECT_LT(bashes, 150);
  for (int t = 0; t < 5000; ++t) ASSERT_EQ(Step(w, kLookBashable)[2], 0.0f);
}

// Tests that with spontaneous_oscillation = 1 the sensor always fires but the bash label stays 0
// unless a bash caused it.
TEST(PlaygroundTest, SpontaneousOscillationIsNotLabelledABash) {
  PlaygroundParams p;
  p.spontaneous_oscillation = 1.0;
  Playground w(p);
  for (const Action& m : {kLookNowhere, kLookBashable, Bite(0.75f, 0.3f, 0.6f),
                          Bash(0.75f, 0.3f, 0.2f, 0.4f), Bash(0.25f, 0.3f, 0.8f, 0.4f)}) {
    const Sense s = Step(w, m);
    EXPECT_EQ(s[2], 1.0f);
    EXPECT_EQ(Labels(w, m, s)[3], 0);
  }
  const Action good = Bash(0.75f, 0.3f, 0.8f, 0.4f);
  const Sense s = Step(w, good);
  EXPECT_EQ(s[2], 1.0f);
  EXPECT_EQ(Labels(w, good, s)[3], 1);
}

// Tests that KindOf tells look, bite and bash apart by which parameters are -1.
TEST(PlaygroundTest, KindOfReadsPrimitives) {
  EXPECT_EQ(Playground::KindOf(Look(0.1f, 0.2f)), Playground::kLook);
  EXPECT_EQ(Playground::KindOf(Bite(0.1f, 0.2f, 0.0f)), Playground::kBite);
  EXPECT_EQ(Playground::KindOf(Bite(0.1f, 0.2f, 0.6f)), Playground::kBite);
  EXPECT_EQ(Playground::KindOf(Bash(0.1f, 0.2f, 0.0f, 0.0f)), Playground::kBash);
  EXPECT_EQ(Playground::KindOf(Bash(0.9f, 0.9f, 1.0f, 0.4f)), Playground::kBash);
  // The paper's example (0.3, 0.95, -1, -1, 0.29) is a bite.
  EXPECT_EQ(Playground::KindOf(Action{0.3f, 0.95f, -1.0f, -1.0f, 0.29f}), Playground::kBite);
  EXPECT_THROW(Playground::KindOf(std::array<float, 4>{0.0f, 0.0f, -1.0f, -1.0f}),
               std::invalid_argument);
}

// Tests that GazeOf names the object whose disc holds the gaze, or none.
TEST(PlaygroundTest, GazeOfNamesObject) {
  const Playground w;
  EXPECT_EQ(w.GazeOf(kLookBitable), Playground::kBitable);
  EXPECT_EQ(w.GazeOf(kLookBashable), Playground::kBashable);
  EXPECT_EQ(w.GazeOf(kLookNowhere), Playground::kNoObject);
  EXPECT_EQ(w.GazeOf(Look(0.5f, 0.3f)), Playground::kNoObject);  // between the objects
  EXPECT_EQ(w.GazeOf(Look(0.36f, 0.3f)), Playground::kBitable);
  EXPECT_EQ(w.GazeOf(Look(0.64f, 0.3f)), Playground::kBashable);
  EXPECT_EQ(w.GazeOf(Bite(0.2f, 0.2f, 0.6f)), Playground::kBitable);
  EXPECT_EQ(w.GazeOf(Bash(0.7f, 0.4f, 0.6f, 0.1f)), Playground::kBashable);
  // Moved objects move the discs.
  PlaygroundParams p;
  p.bitable_pan = 0.1;
  p.bitable_tilt = 0.9;
  p.gaze_radius = 0.05;
  const Playground moved(p);
  EXPECT_EQ(moved.GazeOf(Look(0.12f, 0.88f)), Playground::kBitable);
  EXPECT_EQ(moved.GazeOf(kLookBitable), Playground::kNoObject);
  EXPECT_EQ(moved.GazeOf(Look(0.75f, 0.33f)), Playground::kBashable);
  EXPECT_EQ(moved.GazeOf(Look(0.75f, 0.37f)), Playground::kNoObject);
  EXPECT_THROW(w.GazeOf(std::array<float, 2>{0.25f, 0.3f}), std::invalid_argument);
}

// Tests that Label writes kind, gaze, bite and bash for hand-chosen steps.
TEST(PlaygroundTest, LabelsDescribeTheStep) {
  Playground w(Quiet());
  struct Case {
    Action m;
    std::array<int, 4> labels;
  };
  const std::vector<Case> cases = {
      {kLookNowhere, {Playground::kLook, Playground::kNoObject, 0, 0}},
      {kLookBitable, {Playground::kLook, Playground::kBitable, 0, 0}},
      {Bite(0.25f, 0.3f, 0.6f), {Playground::kBite, Playground::kBitable, 1, 0}},
      {Bite(0.25f, 0.3f, 0.9f), {Playground::kBite, Playground::kBitable, 0, 0}},
      {Bite(0.75f, 0.3f, 0.6f), {Playground::kBite, Playground::kBashable, 0, 0}},
      {Bash(0.75f, 0.3f, 0.8f, 0.4f), {Playground::kBash, Playground::kBashable, 0, 1}},
      {Bash(0.75f, 0.3f, 0.8f, 0.9f), {Playground::kBash, Playground::kBashable, 0, 0}},
      {Bash(0.5f, 0.8f, 0.8f, 0.4f), {Playground::kBash, Playground::kNoObject, 0, 0}},
  };
  for (const Case& c : cases) {
    const Sense s = Step(w, c.m);
    const std::array<int, 4> lab = Labels(w, c.m, s);
    EXPECT_EQ(lab, c.labels);
    EXPECT_EQ(lab[2], s[1] == 1.0f ? 1 : 0);  // bite label = Bi
  }
  std::array<int, 3> too_small{};
  EXPECT_THROW(w.Label(kLookNowhere, Sense{0, 0, 0}, too_small), std::invalid_argument);
}

// Tests that a half-off primitive, -1 outside a primitive, NaN, out-of-range and wrong size throw
// naming the channel, leaving state and stream unchanged.
TEST(PlaygroundTest, BadActionsRejectedStateUnchanged) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  struct Case {
    std::vector<float> m;
    std::string names;
  };
  const std::vector<Case> cases = {
      {{0.75f, 0.3f, -1.0f, 0.4f, -1.0f}, "'bash'"},  // strength off, angle on
      {{0.75f, 0.3f, 0.8f, -1.0f, -1.0f}, "'bash'"},  // angle off, strength on
      {{-1.0f, 0.3f, -1.0f, -1.0f, -1.0f}, "'pan'"},  // pan has no off value
      {{0.3f, -1.0f, -1.0f, -1.0f, -1.0f}, "'tilt'"},
      {{0.3f, 0.3f, -1.0f, -1.0f, -0.5f}, "'crouch_depth'"},  // only -1 means off
      {{0.3f, 0.3f, -0.5f, -0.5f, -1.0f}, "'bash_strength'"},
      {{0.3f, 0.3f, 1.5f, 0.4f, -1.0f}, "'bash_strength'"},
      {{0.3f, 0.3f, 0.5f, 1.01f, -1.0f}, "'bash_angle'"},
      {{0.3f, 0.3f, -1.0f, -1.0f, 2.0f}, "'crouch_depth'"},
      {{1.2f, 0.3f, -1.0f, -1.0f, -1.0f}, "'pan'"},
      {{nan, 0.3f, -1.0f, -1.0f, -1.0f}, "'pan'"},
      {{0.3f, 0.3f, -1.0f, -1.0f, nan}, "'crouch_depth'"},
      {{0.3f, 0.3f, nan, nan, -1.0f}, "'bash_strength'"},
      {{0.3f, 0.3f, -1.0f, -1.0f}, "5 motors"},
      {{0.3f, 0.3f, -1.0f, -1.0f, -1.0f, 0.0f}, "5 motors"},
      {{0.75f, 0.3f, 0.8f, 0.4f, 0.6f}, "exclusive"},  // bash and bite together
  };
  PlaygroundParams p;
  p.spontaneous_oscillation = 0.4;
  Playground w(p), twin(p);
  w.Reset(21);
  twin.Reset(21);
  Step(w, Bite(0.25f, 0.3f, 0.6f));
  Step(twin, Bite(0.25f, 0.3f, 0.6f));
  for (const Case& c : cases) {
    const Sense before{w.sensors()[0], w.sensors()[1], w.sensors()[2]};
    try {
      w.Act(c.m);
      ADD_FAILURE() << "no throw for case naming " << c.names;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.names), std::string::npos) << e.what();
    }
    const Sense after{w.sensors()[0], w.sensors()[1], w.sensors()[2]};
    EXPECT_EQ(after, before) << c.names;
    // The generator did not advance: w keeps in step with a twin that never saw the bad action.
    ASSERT_EQ(Step(w, Bite(0.25f, 0.3f, 0.6f)), Step(twin, Bite(0.25f, 0.3f, 0.6f)));
  }
}

// Tests that -1 is accepted as "off" for each primitive, and the range ends are accepted.
TEST(PlaygroundTest, OffValueAcceptedOnlyAsOff) {
  Playground w;
  EXPECT_NO_THROW(w.Act(Look(0.0f, 1.0f)));
  EXPECT_NO_THROW(w.Act(Bite(1.0f, 0.0f, 0.0f)));
  EXPECT_NO_THROW(w.Act(Bite(0.5f, 0.5f, 1.0f)));
  EXPECT_NO_THROW(w.Act(Bash(0.5f, 0.5f, 0.0f, 1.0f)));
  EXPECT_NO_THROW(w.Act(Bash(0.5f, 0.5f, 1.0f, 0.0f)));
  EXPECT_NO_THROW(w.spec().CheckSensors(w.sensors()));
}

// Tests that Invalid names each bad constant, with the config's words, and
// that the constructor aborts on it.
TEST(PlaygroundTest, BadParamsNameTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    double PlaygroundParams::*field;
    double value;
    const char* name;
  };
  const std::vector<Case> cases = {
      {&PlaygroundParams::bitable_pan, -0.1, "bitable_pan"},
      {&PlaygroundParams::bitable_tilt, 1.1, "bitable_tilt"},
      {&PlaygroundParams::bashable_pan, nan, "bashable_pan"},
      {&PlaygroundParams::bashable_tilt, 2.0, "bashable_tilt"},
      {&PlaygroundParams::gaze_radius, 0.0, "gaze_radius"},
      {&PlaygroundParams::gaze_radius, -0.1, "gaze_radius"},
      {&PlaygroundParams::gaze_radius, inf, "gaze_radius"},
      {&PlaygroundParams::bite_depth, 1.5, "bite_depth"},
      {&PlaygroundParams::bite_tolerance, -0.01, "bite_tolerance"},
      {&PlaygroundParams::bite_tolerance, nan, "bite_tolerance"},
      {&PlaygroundParams::bash_angle, -0.5, "bash_angle"},
      {&PlaygroundParams::bash_tolerance, -1.0, "bash_tolerance"},
      {&PlaygroundParams::bash_min_strength, 1.5, "bash_min_strength"},
      {&PlaygroundParams::spontaneous_oscillation, -0.1, "spontaneous_oscillation"},
      {&PlaygroundParams::spontaneous_oscillation, 1.1, "spontaneous_oscillation"},
      {&PlaygroundParams::spontaneous_oscillation, nan, "spontaneous_oscillation"},
  };
  for (const Case& c : cases) {
    PlaygroundParams p;
    p.*c.field = c.value;
    const auto e = Invalid(p);
    ASSERT_TRUE(e) << "accepted " << c.name << " = " << c.value;
    EXPECT_EQ(e->field, c.name);
    if (!std::isfinite(c.value)) {
      EXPECT_EQ(e->reason, "must be a finite number");
    }
  }
  PlaygroundParams p;
  p.bite_depth = 1.5;
  EXPECT_EQ(Invalid(p)->reason, "must be in [0, 1] (got 1.5)");
  p = {};
  p.gaze_radius = 0.0;
  EXPECT_EQ(Invalid(p)->reason, "must be finite and > 0 (got 0)");
  p = {};
  p.bash_tolerance = -1.0;
  EXPECT_EQ(Invalid(p)->reason, "must be finite and >= 0 (got -1)");
  EXPECT_EQ(Invalid(PlaygroundParams{}), std::nullopt);
  PlaygroundParams ok;
  ok.bite_tolerance = 0.0;
  ok.bash_tolerance = 0.0;
  ok.spontaneous_oscillation = 1.0;
  ok.bash_min_strength = 0.0;
  EXPECT_EQ(Invalid(ok), std::nullopt);
  EXPECT_NO_THROW(Playground{ok});
  PlaygroundParams bad;
  bad.bitable_tilt = 1.1;
  EXPECT_DEATH(Playground{bad}, "invalid playground.bitable_tilt: must be in \\[0, 1\\]");
}

// Tests that overlapping gaze discs (objects at most 2 * gaze_radius apart) are refused with a
// message naming gaze_radius.
TEST(PlaygroundTest, OverlappingGazeDiscsRejected) {
  const auto message = [](const PlaygroundParams& p) -> std::string {
    const auto e = Invalid(p);
    return e ? e->field + ": " + e->reason : "";
  };
  PlaygroundParams wide;
  wide.gaze_radius = 0.25;  // objects are 0.5 apart: discs touch
  const std::string m1 = message(wide);
  EXPECT_EQ(m1.rfind("gaze_radius: 0.25 makes the objects' gaze discs overlap", 0), 0u) << m1;
  EXPECT_NE(m1.find("overlap"), std::string::npos) << m1;
  PlaygroundParams close;
  close.bashable_pan = 0.5;  // 0.25 apart, radius 0.15
  const std::string m2 = message(close);
  EXPECT_NE(m2.find("gaze_radius"), std::string::npos) << m2;
  EXPECT_NE(m2.find("bashable_pan"), std::string::npos) << m2;
  PlaygroundParams just_apart;
  just_apart.gaze_radius = 0.249;
  EXPECT_EQ(message(just_apart), "");
}

}  // namespace
}  // namespace iac
