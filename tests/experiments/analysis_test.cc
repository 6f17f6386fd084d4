// The observer's measures (common/analysis) on hand-worked series, on a
// scripted agent that acts out the Fig. 8 scenario in the playground, and on
// RANDOM, which must show no structure.
#include "common/analysis/analysis.h"

#include <gtest/gtest.h>

#include "common/config/config.h"
#include "common/iac/rng.h"
#include "common/runner/runner.h"
#include "common/worlds/playground.h"

namespace iac::analysis {
namespace {

TEST(PlateauTest, FindsTheFirstWindowOfLowVariance) {
  // Hand-worked: points=3, absolute 1e-4. Windows from index 2: (.3,.2,.2)
  // has variance 0.00222; from 3: (.2,.2,.2) has 0.
  const std::vector<double> s{1, 0.5, 0.3, 0.2, 0.2, 0.2, 0.2};
  const Plateau p = FindPlateau(s, {3, 1e-4, false});
  ASSERT_TRUE(p.found);
  EXPECT_EQ(p.index, 3u);
  EXPECT_DOUBLE_EQ(p.mse, 0.2);
  // Relative: (2.1, 2.0, 1.9) has mean 2 and variance 0.02/3 ≤ 0.01 · 2².
  const std::vector<double> r{10, 5, 2.1, 2.0, 1.9, 2.0};
  const Plateau q = FindPlateau(r, {3, 0.01, true});
  ASSERT_TRUE(q.found);
  EXPECT_EQ(q.index, 2u);
  EXPECT_NEAR(q.mse, 2.0, 1e-12);
  // The same series under 0.001 relative: (2.1,2.0,1.9) fails (0.00667 >
  // 0.004), (2.0,1.9,2.0) has mean 1.9667, var 0.00222 ≤ 0.00387: index 3.
  EXPECT_EQ(FindPlateau(r, {3, 0.001, true}).index, 3u);
  EXPECT_FALSE(FindPlateau(std::vector<double>{1, 2, 1, 2}, {2, 0.1, false}).found);
  EXPECT_FALSE(FindPlateau(std::vector<double>{1}, {2, 1.0, false}).found);
}

TEST(PlateauTest, FirstAtOrBelow) {
  const std::vector<double> s{0.5, 0.3, 0.31, 0.1};
  EXPECT_EQ(FirstAtOrBelow(s, 0.3).value(), 1u);
  EXPECT_EQ(FirstAtOrBelow(s, 0.1).value(), 3u);
  EXPECT_FALSE(FirstAtOrBelow(s, 0.05).has_value());
}

TEST(PeakTest, TrailingShareHandWorked) {
  const std::vector<std::uint8_t> x{1, 0, 1, 1, 0, 0};
  const auto s = TrailingShare(x, 2);
  const std::vector<double> want{0.5, 0.5, 0.5, 1.0, 0.5, 0.0};
  EXPECT_EQ(s, want);
}

TEST(PeakTest, FindsRunsAboveHeightWithWidthAndMerging) {
  //                      0    1    2    3    4  5  6    7    8    9   10   11
  const std::vector<double> c{0, 0.7, 0.8, 0.7, 0, 0, 0.9, 0.9, 0.1, 0.6, 0.1, 0.65};
  auto p = FindPeaks(c, {0.6, 2, 1});
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].begin, 1u);
  EXPECT_EQ(p[0].end, 4u);
  EXPECT_DOUBLE_EQ(p[0].top, 0.8);
  EXPECT_EQ(p[1].begin, 6u);
  EXPECT_EQ(p[1].end, 8u);
  // Gaps shorter than 2 merge 6-7, 9 and 11 into one run 6..12.
  p = FindPeaks(c, {0.6, 2, 2});
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[1].begin, 6u);
  EXPECT_EQ(p[1].end, 12u);
  // Width 4: only the merged run is left.
  EXPECT_EQ(FindPeaks(c, {0.6, 4, 2}).size(), 1u);
}

TEST(ShiftTest, HandMadeZoneSequences) {
  // Windows of 10 steps, focus 0.5, f1 share below 0.75 · 1/3 = 0.25.
  const ShiftRule rule{10, 0.5, 0.75};
  auto block = [](std::vector<int>& v, std::vector<int> pattern, int reps) {
    for (int i = 0; i < reps; ++i) v.insert(v.end(), pattern.begin(), pattern.end());
  };
  std::vector<int> z;
  block(z, {0, 1, 2, 0, 1, 2, 0, 1, 2, 0}, 1);  // window 0: random
  block(z, {2, 2, 2, 2, 2, 2, 1, 0, 2, 2}, 2);  // windows 1-2: f3
  block(z, {1, 1, 1, 1, 1, 1, 2, 0, 1, 1}, 2);  // windows 3-4: f2
  Shift s = ClassifyShift(z, 1.0 / 3.0, rule);
  EXPECT_EQ(s.first_focus, 2);
  EXPECT_EQ(s.first_f3, 1);
  EXPECT_EQ(s.first_f2_after_f3, 3);
  EXPECT_DOUBLE_EQ(s.f1_share, 0.1);
  EXPECT_TRUE(s.shift);
  EXPECT_EQ(s.longest_f2_run, 2);
  EXPECT_TRUE(s.sustained);
  // f2 first, then f3: no shift.
  std::vector<int> r;
  block(r, {1, 1, 1, 1, 1, 1, 2, 0, 1, 1}, 2);
  block(r, {2, 2, 2, 2, 2, 2, 1, 0, 2, 2}, 2);
  EXPECT_FALSE(ClassifyShift(r, 1.0 / 3.0, rule).shift);
  // A window focused on f1 breaks it.
  std::vector<int> f = z;
  block(f, {0, 0, 0, 0, 0, 0, 1, 2, 0, 0}, 1);
  s = ClassifyShift(f, 1.0 / 3.0, rule);
  EXPECT_TRUE(s.f1_focused);
  EXPECT_FALSE(s.shift);
  // f1 at 30 % of the time after the first window is not avoided.
  std::vector<int> g;
  block(g, {0, 1, 2, 0, 1, 2, 0, 1, 2, 0}, 1);
  block(g, {2, 2, 2, 2, 2, 0, 0, 0, 1, 2}, 2);
  block(g, {1, 1, 1, 1, 1, 0, 0, 0, 1, 2}, 2);
  s = ClassifyShift(g, 1.0 / 3.0, rule);
  EXPECT_NEAR(s.f1_share, 0.3, 1e-12);
  EXPECT_FALSE(s.f1_avoided);
  EXPECT_FALSE(s.shift);
}

// A hand-made trace of labels with known periods.
struct Trace {
  std::vector<int> kind, gaze, bite, bash;
  void Add(int n, int k, int g, int bi, int ba) {
    for (int i = 0; i < n; ++i) {
      kind.push_back(k);
      gaze.push_back(g);
      bite.push_back(bi);
      bash.push_back(ba);
    }
  }
  // `n` steps cycling through look/bite/bash, no object, no success.
  void Mixed(int n) {
    for (int i = 0; i < n; ++i) Add(1, i % 3, 0, 0, 0);
  }
};

TEST(Table1Test, HandMadeTraceGivesEveryMeasure) {
  Trace t;
  t.Mixed(600);
  t.Add(400, 0, 0, 0, 0);  // just looking
  t.Mixed(600);
  t.Add(400, 1, 0, 0, 0);  // biting, no object: non-affordant
  t.Mixed(600);
  t.Add(400, 2, 0, 0, 0);  // bashing, no object: non-affordant
  t.Mixed(600);
  t.Add(400, 1, 1, 1, 0);  // biting the bitable object, successfully
  t.Mixed(600);
  t.Add(400, 2, 2, 0, 1);  // bashing the bashable object, successfully
  t.Mixed(600);
  const RunPeaks p = DetectPeaks(MakeCurves(t.kind, t.gaze, t.bite, t.bash));
  EXPECT_EQ(p.look.size(), 1u);
  ASSERT_EQ(p.bite.size(), 2u);
  ASSERT_EQ(p.bash.size(), 2u);
  EXPECT_EQ(p.bite_affordant, (std::vector<bool>{false, true}));
  EXPECT_EQ(p.bash_affordant, (std::vector<bool>{false, true}));
  const Table1 m = MeasureTable1(p);
  EXPECT_EQ(m.peaks, 5u);
  EXPECT_TRUE(m.complete);
  EXPECT_TRUE(m.near_complete);
  EXPECT_TRUE(m.nonaffordant_bite_first);
  EXPECT_TRUE(m.nonaffordant_bash_first);
  EXPECT_TRUE(m.success_bite);
  EXPECT_TRUE(m.success_bash);
  EXPECT_TRUE(m.bite_before_bash);
  EXPECT_TRUE(m.success_bite_first);
  EXPECT_TRUE(m.Structure());
}

TEST(Table1Test, OrderMattersInTheHandMadeTrace) {
  // Affordant before non-affordant, bash before bite, no look peak.
  Trace t;
  t.Mixed(600);
  t.Add(400, 2, 2, 0, 1);
  t.Mixed(600);
  t.Add(400, 1, 1, 1, 0);
  t.Mixed(600);
  t.Add(400, 1, 0, 0, 0);
  t.Mixed(600);
  const Table1 m = MeasureTable1(DetectPeaks(MakeCurves(t.kind, t.gaze, t.bite, t.bash)));
  EXPECT_EQ(m.peaks, 3u);
  EXPECT_FALSE(m.complete);
  EXPECT_FALSE(m.near_complete);
  EXPECT_FALSE(m.nonaffordant_bite_first);
  EXPECT_FALSE(m.nonaffordant_bash_first);
  EXPECT_TRUE(m.success_bite);
  EXPECT_TRUE(m.success_bash);
  EXPECT_FALSE(m.bite_before_bash);
  EXPECT_FALSE(m.success_bite_first);
}

TEST(Table1Test, LabelsOfDifferentLengthsAreRefused) {
  const std::vector<int> a(10, 0), b(9, 0);
  EXPECT_THROW(MakeCurves(a, a, b, a), std::invalid_argument);
}

// A scripted agent in the real playground that acts out the Fig. 8 story:
// random, (A) just looking, (B) biting anywhere, (C) bashing anywhere,
// (D) looking around the bitable object, (E, F) biting it at the right depth,
// (G) bashing the bashable object right; 30 % random actions throughout.
std::vector<int> Fig8Script(Playground& w, Rng& rng, std::vector<int>& kind, std::vector<int>& gaze,
                            std::vector<int>& bite, std::vector<int>& bash) {
  struct Phase {
    int steps;
    char what;
  };
  const std::vector<Phase> phases{{2000, 'r'}, {600, 'A'}, {900, 'r'}, {700, 'B'}, {900, 'r'},
                                  {700, 'C'},  {900, 'r'}, {600, 'D'}, {900, 'r'}, {700, 'E'},
                                  {700, 'r'},  {600, 'F'}, {900, 'r'}, {900, 'G'}, {1000, 'r'}};
  const WorldSpec& spec = w.spec();
  ActionSampler sampler(spec);
  std::vector<float> m(5), labels(4);
  std::vector<int> l(4);
  const auto& p = w.params();
  auto u = [&](double lo, double hi) { return static_cast<float>(rng.Uniform(lo, hi)); };
  for (const Phase& ph : phases) {
    for (int i = 0; i < ph.steps; ++i) {
      sampler.Sample(rng, m);
      if (ph.what != 'r' && !rng.Bernoulli(0.3)) {
        m = {u(0, 1), u(0, 1), -1, -1, -1};
        switch (ph.what) {
          case 'B':
            m[4] = u(0, 1);
            break;
          case 'C':
            m[2] = u(0, 1);
            m[3] = u(0, 1);
            break;
          case 'D':
            m[0] = u(p.bitable_pan - 0.1, p.bitable_pan + 0.1);
            m[1] = u(p.bitable_tilt - 0.1, p.bitable_tilt + 0.1);
            break;
          case 'E':
          case 'F':
            m[0] = u(p.bitable_pan - 0.05, p.bitable_pan + 0.05);
            m[1] = u(p.bitable_tilt - 0.05, p.bitable_tilt + 0.05);
            m[4] = u(p.bite_depth - 0.1, p.bite_depth + 0.1);
            break;
          case 'G':
            m[0] = u(p.bashable_pan - 0.05, p.bashable_pan + 0.05);
            m[1] = u(p.bashable_tilt - 0.05, p.bashable_tilt + 0.05);
            m[2] = u(0.6, 1.0);
            m[3] = u(p.bash_angle - 0.1, p.bash_angle + 0.1);
            break;
          default:
            break;  // 'A': just looking anywhere
        }
      }
      w.Act(m);
      w.Label(m, w.sensors(), l);
      kind.push_back(l[0]);
      gaze.push_back(l[1]);
      bite.push_back(l[2]);
      bash.push_back(l[3]);
    }
  }
  return l;
}

TEST(Fig8ScenarioTest, TheScriptedAgentIsDetected) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    Playground w;
    w.Reset(seed);
    Rng rng(seed, 5);
    std::vector<int> kind, gaze, bite, bash;
    Fig8Script(w, rng, kind, gaze, bite, bash);
    const RunPeaks p = DetectPeaks(MakeCurves(kind, gaze, bite, bash));
    EXPECT_EQ(p.look.size(), 2u) << "A and D, seed " << seed;
    EXPECT_EQ(p.bite.size(), 3u) << "B, E and F, seed " << seed;
    EXPECT_EQ(p.bash.size(), 2u) << "C and G, seed " << seed;
    EXPECT_EQ(p.bite_affordant, (std::vector<bool>{false, true, true})) << seed;
    EXPECT_EQ(p.bash_affordant, (std::vector<bool>{false, true})) << seed;
    EXPECT_EQ(p.bite_success.size(), 2u) << seed;
    EXPECT_EQ(p.bash_success.size(), 1u) << seed;
    const Table1 m = MeasureTable1(p);
    EXPECT_EQ(m.peaks, 7u);
    EXPECT_TRUE(m.complete) << seed;
    EXPECT_TRUE(m.bite_before_bash);
    EXPECT_TRUE(m.success_bite_first);
  }
}

TEST(RandomControlTest, RandomShowsNoPeaksAndNoShift) {
  // RANDOM in the playground: 15,000 steps, no peak on any curve, so no
  // measure holds; in the toy room: no focused window, no shift.
  Experiment e;
  e.world = WorldKind::kPlayground;
  e.steps = 15000;
  e.policy.kind = PolicyKind::kRandom;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    Runner runner(e, seed);
    struct Sink : TraceSink {
      std::vector<int> k, g, bi, ba;
      void OnStep(const StepRow& r) override {
        k.push_back(r.labels[0]);
        g.push_back(r.labels[1]);
        bi.push_back(r.labels[2]);
        ba.push_back(r.labels[3]);
      }
      void OnSplit(const SplitEvent&) override {}
    } sink;
    runner.Run(&sink);
    const RunPeaks p = DetectPeaks(MakeCurves(sink.k, sink.g, sink.bi, sink.ba));
    const Table1 m = MeasureTable1(p);
    EXPECT_EQ(m.peaks, 0u) << seed;
    EXPECT_TRUE(p.gaze_bitable.empty() && p.gaze_bashable.empty()) << seed;
    for (int f : Table1Flags(m)) EXPECT_EQ(f, 0) << seed;
  }
  Experiment t;
  t.steps = 10000;
  t.policy.kind = PolicyKind::kRandom;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    Runner runner(t, seed);
    struct Sink : TraceSink {
      std::vector<int> z;
      void OnStep(const StepRow& r) override { z.push_back(r.labels[0]); }
      void OnSplit(const SplitEvent&) override {}
    } sink;
    runner.Run(&sink);
    const Shift s = ClassifyShift(sink.z, 1.0 / 3.0);
    EXPECT_EQ(s.first_focus, -1) << seed;
    EXPECT_FALSE(s.shift);
  }
}

TEST(TestSetTest, HoldsOnlyF2TransitionsOfTheWorld) {
  const TestSet set = MakeZoneTestSet(ToyRoomParams{}, 11, 200, 1);
  ASSERT_EQ(set.size(), 200u);
  ToyRoom room;
  for (std::size_t i = 0; i < set.size(); ++i) {
    EXPECT_EQ(room.Zone(set.rows[i * 5 + 2]), 1);
  }
  // Same seed, same set; the MSE of an empty learner is that of its constant
  // prediction (the middle of the range, 0.5).
  EXPECT_EQ(MakeZoneTestSet(ToyRoomParams{}, 11, 200, 1).rows, set.rows);
  Learner learner(room.spec(), ExpertParams{}, RegionParams{}, ProgressParams{});
  double want = 0;
  for (std::size_t i = 0; i < set.size(); ++i) {
    const double e = set.rows[i * 5 + 4] - 0.5;
    want += e * e;
  }
  EXPECT_NEAR(TestMse(learner, set), want / 200, 1e-12);
  EXPECT_THROW(MakeZoneTestSet(ToyRoomParams{}, 1, 0, 1), std::invalid_argument);
  EXPECT_THROW(MakeZoneTestSet(ToyRoomParams{}, 1, 10, 3), std::invalid_argument);
}

}  // namespace
}  // namespace iac::analysis
