#include "common/analysis/analysis.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/iac/rng.h"

namespace iac::analysis {

TestSet MakeZoneTestSet(const ToyRoomParams& params, std::uint64_t seed, std::size_t size,
                        int zone) {
  if (size == 0) throw std::invalid_argument("test set size must be at least 1");
  if (zone < 0 || zone > 2) throw std::invalid_argument("zone must be 0, 1 or 2");
  ToyRoom world(params);
  world.Reset(seed);
  const WorldSpec& spec = world.spec();
  ActionSampler sampler(spec);
  Rng rng(seed, 3);
  TestSet set;
  set.sm_dim = spec.sm_dim();
  set.sensor_dim = spec.sensor_dim();
  std::vector<float> m(spec.motor_dim());
  std::vector<float> row(set.sm_dim + set.sensor_dim);
  while (set.size() < size) {
    sampler.Sample(rng, m);
    const float d = world.sensors()[0];
    world.Act(m);
    if (world.Zone(m[2]) != zone) continue;
    std::copy(m.begin(), m.end(), row.begin());
    row[spec.motor_dim()] = d;
    row[set.sm_dim] = world.sensors()[0];
    set.rows.insert(set.rows.end(), row.begin(), row.end());
  }
  return set;
}

TestSet MakeOpenRoomTestSet(const DoorRoomParams& params, std::uint64_t seed, std::size_t size) {
  if (size == 0) throw std::invalid_argument("test set size must be at least 1");
  DoorRoom world(params);
  world.Reset(seed);
  const WorldSpec& spec = world.spec();
  const std::vector<float> pull{0.0f, static_cast<float>((params.lever_lo + params.lever_hi) / 2),
                                0.0f};
  world.Act(pull);
  Rng rng(seed, 3);
  TestSet set;
  set.sm_dim = spec.sm_dim();
  set.sensor_dim = spec.sensor_dim();
  const auto room_lo = static_cast<float>(params.hall_share);
  std::vector<float> m(spec.motor_dim());
  for (std::size_t i = 0; i < size; ++i) {
    m[0] = std::max(room_lo, static_cast<float>(rng.Uniform(params.hall_share, 1.0)));
    m[1] = static_cast<float>(rng.Uniform());
    m[2] = static_cast<float>(rng.Uniform());
    set.rows.insert(set.rows.end(), m.begin(), m.end());
    const auto s = world.sensors();
    set.rows.insert(set.rows.end(), s.begin(), s.end());
    world.Act(m);
    const auto next = world.sensors();
    set.rows.insert(set.rows.end(), next.begin(), next.end());
  }
  return set;
}

double TestMse(const Learner& learner, const TestSet& set) {
  const std::size_t stride = set.sm_dim + set.sensor_dim;
  const std::size_t n = set.size();
  if (n == 0) return 0.0;
  std::vector<float> out(set.sensor_dim);
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const float* r = &set.rows[i * stride];
    learner.Predict(std::span<const float>(r, set.sm_dim), out);
    for (std::size_t k = 0; k < set.sensor_dim; ++k) {
      const double e = static_cast<double>(r[set.sm_dim + k]) - out[k];
      sum += e * e;
    }
  }
  return sum / static_cast<double>(n);
}

std::vector<std::vector<double>> WindowShares(std::span<const int> labels, int values,
                                              std::size_t window) {
  if (window == 0) throw std::invalid_argument("window must be at least 1");
  std::vector<std::vector<double>> out;
  for (std::size_t b = 0; b < labels.size(); b += window) {
    const std::size_t e = std::min(labels.size(), b + window);
    std::vector<double> row(static_cast<std::size_t>(values), 0.0);
    for (std::size_t t = b; t < e; ++t) {
      if (labels[t] >= 0 && labels[t] < values) row[static_cast<std::size_t>(labels[t])] += 1.0;
    }
    for (double& v : row) v /= static_cast<double>(e - b);
    out.push_back(std::move(row));
  }
  return out;
}

Shift ClassifyShift(std::span<const int> zones, double unlearnable_share, const ShiftRule& rule) {
  Shift s;
  const auto shares = WindowShares(zones, 3, rule.window);
  for (std::size_t w = 0; w < shares.size(); ++w) {
    // A short last window does not count as a focus.
    if ((w + 1) * rule.window > zones.size()) break;
    for (int z = 0; z < 3; ++z) {
      if (shares[w][static_cast<std::size_t>(z)] < rule.focus) continue;
      if (s.first_focus < 0) s.first_focus = z;
      if (z == 0) s.f1_focused = true;
      if (z == 2 && s.first_f3 < 0) s.first_f3 = static_cast<long>(w);
      if (z == 1 && s.first_f3 >= 0 && s.first_f2_after_f3 < 0) {
        s.first_f2_after_f3 = static_cast<long>(w);
      }
    }
  }
  long run = 0;
  for (std::size_t w = 0; w < shares.size() && s.first_f3 >= 0; ++w) {
    if ((w + 1) * rule.window > zones.size()) break;
    if (static_cast<long>(w) <= s.first_f3) continue;
    run = shares[w][1] >= rule.focus ? run + 1 : 0;
    s.longest_f2_run = std::max(s.longest_f2_run, run);
  }
  std::size_t f1 = 0, n = 0;
  for (std::size_t t = rule.window; t < zones.size(); ++t, ++n) f1 += zones[t] == 0;
  s.f1_share = n ? static_cast<double>(f1) / static_cast<double>(n) : 0.0;
  s.f1_avoided = !s.f1_focused && n > 0 && s.f1_share < rule.f1_ratio * unlearnable_share;
  s.shift = s.first_focus == 2 && s.first_f2_after_f3 >= 0 && s.f1_avoided;
  s.sustained = s.shift && s.longest_f2_run >= 2;
  return s;
}

Plateau FindPlateau(std::span<const double> series, const PlateauRule& rule) {
  Plateau p;
  const std::size_t k = rule.points;
  if (k == 0 || series.size() < k) return p;
  for (std::size_t i = 0; i + k <= series.size(); ++i) {
    double mean = 0.0;
    for (std::size_t j = i; j < i + k; ++j) mean += series[j];
    mean /= static_cast<double>(k);
    double var = 0.0;
    for (std::size_t j = i; j < i + k; ++j) var += (series[j] - mean) * (series[j] - mean);
    var /= static_cast<double>(k);
    const double limit = rule.relative ? rule.max_variance * mean * mean : rule.max_variance;
    if (var <= limit) {
      p.found = true;
      p.index = i;
      p.mse = mean;
      return p;
    }
  }
  return p;
}

std::optional<std::size_t> FirstAtOrBelow(std::span<const double> series, double level) {
  for (std::size_t i = 0; i < series.size(); ++i) {
    if (series[i] <= level) return i;
  }
  return std::nullopt;
}

std::vector<double> TrailingShare(std::span<const std::uint8_t> indicator, std::size_t window) {
  if (window == 0) throw std::invalid_argument("window must be at least 1");
  const std::size_t n = indicator.size();
  std::vector<double> out(n, 0.0);
  std::size_t sum = 0;
  for (std::size_t t = 0; t < n; ++t) {
    sum += indicator[t];
    if (t >= window) sum -= indicator[t - window];
    if (t + 1 >= window) out[t] = static_cast<double>(sum) / static_cast<double>(window);
  }
  if (n < window) {
    const double v = n ? static_cast<double>(sum) / static_cast<double>(n) : 0.0;
    std::fill(out.begin(), out.end(), v);
  } else {
    std::fill(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(window - 1), out[window - 1]);
  }
  return out;
}

std::vector<Peak> FindPeaks(std::span<const double> curve, const PeakRule& rule) {
  std::vector<Peak> runs;
  for (std::size_t t = 0; t < curve.size();) {
    if (!(curve[t] >= rule.height)) {
      ++t;
      continue;
    }
    Peak p{t, t, curve[t]};
    while (t < curve.size() && curve[t] >= rule.height) p.top = std::max(p.top, curve[t++]);
    p.end = t;
    if (!runs.empty() && p.begin - runs.back().end < rule.merge_gap) {
      runs.back().end = p.end;
      runs.back().top = std::max(runs.back().top, p.top);
    } else {
      runs.push_back(p);
    }
  }
  std::vector<Peak> out;
  for (const Peak& p : runs) {
    if (p.end - p.begin >= rule.width) out.push_back(p);
  }
  return out;
}

namespace {

std::vector<std::uint8_t> Indicator(std::span<const int> v, int value) {
  std::vector<std::uint8_t> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[i] == value;
  return out;
}

void CheckSizes(std::size_t n, std::span<const int> a, const char* name) {
  if (a.size() != n) {
    throw std::invalid_argument(std::string("label '") + name + "' has " +
                                std::to_string(a.size()) + " steps, 'kind' has " +
                                std::to_string(n));
  }
}

std::vector<bool> Affordant(const std::vector<Peak>& actions, const std::vector<Peak>& gaze) {
  std::vector<bool> out(actions.size(), false);
  for (std::size_t i = 0; i < actions.size(); ++i) {
    for (const Peak& g : gaze) out[i] = out[i] || actions[i].Overlaps(g);
  }
  return out;
}

// A non-affordant peak begins before an affordant one.
bool NonAffordantFirst(const std::vector<Peak>& peaks, const std::vector<bool>& affordant) {
  for (std::size_t i = 0; i < peaks.size(); ++i) {
    if (affordant[i]) continue;
    for (std::size_t j = 0; j < peaks.size(); ++j) {
      if (affordant[j] && peaks[i].begin < peaks[j].begin) return true;
    }
  }
  return false;
}

// `a` has a peak, and its first begins before any peak of `b`.
bool FirstBefore(const std::vector<Peak>& a, const std::vector<Peak>& b) {
  if (a.empty()) return false;
  return b.empty() || a.front().begin < b.front().begin;
}

}  // namespace

Curves MakeCurves(std::span<const int> kind, std::span<const int> gaze, std::span<const int> bite,
                  std::span<const int> bash, const CurveWindows& w) {
  const std::size_t n = kind.size();
  CheckSizes(n, gaze, "gaze");
  CheckSizes(n, bite, "bite");
  CheckSizes(n, bash, "bash");
  Curves c;
  c.look = TrailingShare(Indicator(kind, 0), w.action);
  c.bite = TrailingShare(Indicator(kind, 1), w.action);
  c.bash = TrailingShare(Indicator(kind, 2), w.action);
  c.gaze_none = TrailingShare(Indicator(gaze, 0), w.gaze);
  c.gaze_bitable = TrailingShare(Indicator(gaze, 1), w.gaze);
  c.gaze_bashable = TrailingShare(Indicator(gaze, 2), w.gaze);
  c.bite_success = TrailingShare(Indicator(bite, 1), w.success);
  c.bash_success = TrailingShare(Indicator(bash, 1), w.success);
  return c;
}

RunPeaks DetectPeaks(const Curves& c, const PeakRules& r) {
  RunPeaks p;
  p.look = FindPeaks(c.look, r.action);
  p.bite = FindPeaks(c.bite, r.action);
  p.bash = FindPeaks(c.bash, r.action);
  p.gaze_bitable = FindPeaks(c.gaze_bitable, r.gaze);
  p.gaze_bashable = FindPeaks(c.gaze_bashable, r.gaze);
  p.bite_success = FindPeaks(c.bite_success, r.success);
  p.bash_success = FindPeaks(c.bash_success, r.success);
  p.bite_affordant = Affordant(p.bite, p.gaze_bitable);
  p.bash_affordant = Affordant(p.bash, p.gaze_bashable);
  return p;
}

Table1 MeasureTable1(const RunPeaks& p) {
  Table1 t;
  t.peaks = p.look.size() + p.bite.size() + p.bash.size();
  t.nonaffordant_bite_first = NonAffordantFirst(p.bite, p.bite_affordant);
  t.nonaffordant_bash_first = NonAffordantFirst(p.bash, p.bash_affordant);
  t.near_complete = t.nonaffordant_bite_first && t.nonaffordant_bash_first;
  // (2): the first of all action peaks is a "just looking" one.
  bool look_first = !p.look.empty();
  for (const auto* other : {&p.bite, &p.bash}) {
    if (!other->empty() && !p.look.empty() && other->front().begin <= p.look.front().begin) {
      look_first = false;
    }
  }
  t.complete = look_first && t.near_complete;
  t.success_bite = !p.bite_success.empty();
  t.success_bash = !p.bash_success.empty();
  t.bite_before_bash = FirstBefore(p.bite, p.bash);
  t.success_bite_first = FirstBefore(p.bite_success, p.bash_success);
  return t;
}

std::vector<std::string> Table1Names() {
  return {"(1) number of peaks",
          "(2) complete scenario",
          "(3) near complete scenario",
          "(4) non-affordant bite before affordant bite",
          "(5) non-affordant bash before affordant bash",
          "(6) period of systematic successful bite",
          "(7) period of systematic successful bash",
          "(8) bite before bash",
          "(9) successful bite before successful bash"};
}

std::vector<int> Table1Flags(const Table1& t) {
  return {t.complete,     t.near_complete, t.nonaffordant_bite_first, t.nonaffordant_bash_first,
          t.success_bite, t.success_bash,  t.bite_before_bash,        t.success_bite_first};
}

}  // namespace iac::analysis
