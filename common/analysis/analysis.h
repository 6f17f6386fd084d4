// The observer's measures of the paper's experiments (§6.4-6.5, §7.4,
// Table 1): the f2 generalisation test, plateaus, time shares per zone, the
// f3 -> f2 shift, peaks in windowed curves and the nine measures of Table 1.
// docs/experiments.md defines each measure and its thresholds; the learner
// never sees any of this.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/iac/learner.h"
#include "common/worlds/door_room.h"
#include "common/worlds/toy_room.h"

namespace iac::analysis {

// ---------------------------------------------------------------- toy room --

// Transitions (SM(t), S(t+1)) of one sound zone, collected by a run of
// uniform random actions (§6.5): rows of sm_dim + sensor_dim floats.
struct TestSet {
  std::size_t sm_dim = 0, sensor_dim = 0;
  std::vector<float> rows;
  std::size_t size() const { return sm_dim + sensor_dim ? rows.size() / (sm_dim + sensor_dim) : 0; }
};

// Runs a toy room with `params`, seeded `seed`, under uniform random actions
// drawn from Rng(seed, 3) until `size` transitions of `zone` (1 = f2) are
// kept. Throws std::invalid_argument for size 0 or a zone outside 0..2.
TestSet MakeZoneTestSet(const ToyRoomParams& params, std::uint64_t seed, std::size_t size,
                        int zone = 1);

// Transitions of the door room's room with the door open, the area a learner
// can make progress in only after pulling the lever: the lever pulled once,
// then `size` uniform random room actions from Rng(seed, 3), each row
// (SM(t), S(t+1)). Throws std::invalid_argument for size 0.
TestSet MakeOpenRoomTestSet(const DoorRoomParams& params, std::uint64_t seed, std::size_t size);

// The mean squared error ||S(t+1) - S̃(t+1)||² of the learner's predictions
// over the test set; the learner is only read (frozen).
double TestMse(const Learner& learner, const TestSet& set);

// Shares of each label value 0..values-1 in consecutive windows of `window`
// steps ([w * window, (w + 1) * window)); the last window may be shorter.
std::vector<std::vector<double>> WindowShares(std::span<const int> labels, int values,
                                              std::size_t window);

// The f3 -> f2 shift with f1 avoided (docs/experiments.md): windows of
// `window` steps; a window focuses on a zone when the zone's share is at
// least `focus`. The shift holds when the first focused window focuses on f3,
// a later window focuses on f2, no window focuses on f1, and f1's share over
// every step from `window` on is below `f1_ratio` times its share under
// uniform random actions (the unlearnable share).
struct ShiftRule {
  std::size_t window = 500;
  double focus = 0.5;
  double f1_ratio = 0.75;
};
struct Shift {
  int first_focus = -1;                        // zone of the first focused window, -1 if none
  long first_f3 = -1, first_f2_after_f3 = -1;  // window indices, -1 if none
  bool f1_focused = false;
  double f1_share = 0.0;  // f1's share from step `window` on
  bool f1_avoided = false;
  bool shift = false;  // the whole criterion
  // Longest run of consecutive f2-focused windows after the first f3 focus,
  // and the stricter reading: the shift with that run at least 2 windows.
  long longest_f2_run = 0;
  bool sustained = false;
};
Shift ClassifyShift(std::span<const int> zones, double unlearnable_share,
                    const ShiftRule& rule = {});

// A plateau of a generalisation curve sampled every `period` actions: the
// first evaluation i such that the `points` evaluations i..i+points-1 have a
// population variance at most `max_variance` (absolute) or, when
// `relative`, a variance at most max_variance * mean² (so the rule does not
// depend on the world's distance scale). The MSE at the plateau is the mean
// of those points.
struct PlateauRule {
  std::size_t points = 10;
  double max_variance = 1e-4;
  bool relative = false;
};
struct Plateau {
  bool found = false;
  std::size_t index = 0;  // evaluation index where the plateau starts
  double mse = 0.0;       // mean of the plateau's points
};
Plateau FindPlateau(std::span<const double> series, const PlateauRule& rule);

// First index i with series[i] <= level, if any.
std::optional<std::size_t> FirstAtOrBelow(std::span<const double> series, double level);

// -------------------------------------------------------------- playground --

// share[t] = mean of indicator over the trailing window (t - window, t]; for
// t < window - 1 (not yet a full window) the share over the first window.
std::vector<double> TrailingShare(std::span<const std::uint8_t> indicator, std::size_t window);

// A peak: a maximal run of steps [begin, end) where a curve is at least
// `height`, at least `width` steps long, runs closer than `merge_gap` steps
// merged first.
struct PeakRule {
  double height = 0.5;
  std::size_t width = 50;
  std::size_t merge_gap = 50;
};
struct Peak {
  std::size_t begin = 0, end = 0;  // steps [begin, end)
  double top = 0.0;                // highest value in it
  bool Overlaps(const Peak& o) const { return begin < o.end && o.begin < end; }
};
std::vector<Peak> FindPeaks(std::span<const double> curve, const PeakRule& rule);

// The nine curves of Fig. 8, from a run's labels (kind 0 look, 1 bite,
// 2 bash; gaze 0 none, 1 bitable, 2 bashable; bite, bash 1 on success).
struct Curves {
  std::vector<double> look, bite, bash;                        // action kinds, window 100
  std::vector<double> gaze_none, gaze_bitable, gaze_bashable;  // gaze, window 200
  std::vector<double> bite_success, bash_success;              // successes, window 200
};
struct CurveWindows {
  std::size_t action = 100, gaze = 200, success = 200;
};
Curves MakeCurves(std::span<const int> kind, std::span<const int> gaze, std::span<const int> bite,
                  std::span<const int> bash, const CurveWindows& windows = {});

// The peak thresholds of Table 1's measures (docs/experiments.md).
struct PeakRules {
  PeakRule action{0.6, 50, 50};
  PeakRule gaze{0.3, 100, 100};
  PeakRule success{0.15, 100, 100};
};

// The peaks of each curve, each bite/bash peak marked affordant when it
// overlaps a peak of gaze at the bitable/bashable object.
struct RunPeaks {
  std::vector<Peak> look, bite, bash, gaze_bitable, gaze_bashable, bite_success, bash_success;
  std::vector<bool> bite_affordant, bash_affordant;
};
RunPeaks DetectPeaks(const Curves& curves, const PeakRules& rules = {});

// Table 1's nine measures of one run (docs/experiments.md gives the exact
// reading of each question).
struct Table1 {
  std::size_t peaks = 0;                 // (1) peaks in the three action curves
  bool complete = false;                 // (2)
  bool near_complete = false;            // (3)
  bool nonaffordant_bite_first = false;  // (4)
  bool nonaffordant_bash_first = false;  // (5)
  bool success_bite = false;             // (6)
  bool success_bash = false;             // (7)
  bool bite_before_bash = false;         // (8)
  bool success_bite_first = false;       // (9)
  // The "Table 1 structure": (3) and (6) and (7).
  bool Structure() const { return near_complete && success_bite && success_bash; }
};
Table1 MeasureTable1(const RunPeaks& peaks);

// Names of the measures in table order, and the boolean ones of a run as
// 0/1 (measure 1 excluded).
std::vector<std::string> Table1Names();
std::vector<int> Table1Flags(const Table1& t);

}  // namespace iac::analysis
