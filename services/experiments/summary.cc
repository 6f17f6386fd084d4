#include "services/experiments/summary.h"

#include <algorithm>
#include <cmath>

namespace iac::experiments {
namespace {

// Adds a run's generalisation curve: its share of the mean curve, its final
// MSE, its plateaus and the steps at which it reached each MSE level.
void AddCurve(ToySummary& s, const RunRecord& r, const ToyRunMeasures& m, const ToyRules& rules,
              std::uint64_t period, std::size_t runs) {
  for (std::size_t i = 0; i < r.mse.size(); ++i)
    s.mean_curve[i] += r.mse[i] / static_cast<double>(runs);
  if (!r.mse.empty()) s.final_mse.push_back(r.mse.back());
  if (m.plateau.found) {
    s.plateau_t.push_back(static_cast<double>(m.plateau.index * period));
    s.plateau_mse.push_back(m.plateau.mse);
  }
  if (m.paper.found) {
    s.paper_t.push_back(static_cast<double>(m.paper.index * period));
    s.paper_mse.push_back(m.paper.mse);
  }
  for (std::size_t l = 0; l < rules.mse_levels.size(); ++l) {
    if (auto i = analysis::FirstAtOrBelow(r.mse, rules.mse_levels[l])) {
      s.level_t[l].push_back(static_cast<double>(*i * period));
    }
  }
}

// Counts of each zone over the steps from the first shift window on.
struct ZoneCounts {
  std::array<double, 3> share{0, 0, 0};
  std::size_t counted = 0;
};

// Adds a run's zones: its steps to `counts`, its share of the mean shares
// per 1000-step window.
void AddZones(ToySummary& s, ZoneCounts& counts, const RunRecord& r, std::size_t from,
              std::size_t runs) {
  for (std::size_t t = from; t < r.zone.size(); ++t, ++counts.counted) {
    counts.share[static_cast<std::size_t>(r.zone[t])] += 1;
  }
  const auto w = analysis::WindowShares(r.zone, 3, 1000);
  if (s.shares_over_time.size() < w.size()) s.shares_over_time.resize(w.size(), {0, 0, 0});
  for (std::size_t i = 0; i < w.size(); ++i) {
    for (std::size_t z = 0; z < 3; ++z)
      s.shares_over_time[i][z] += w[i][z] / static_cast<double>(runs);
  }
}

double MaxOf(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

// Adds one playground run to the batch's measures (`n` runs in all).
void AddPlayRun(PlaySummary& s, const RunRecord& r, double n) {
  s.seconds += r.seconds;
  const auto c = analysis::MakeCurves(r.kind, r.gaze, r.bite, r.bash);
  const auto t = analysis::MeasureTable1(analysis::DetectPeaks(c));
  s.max_bite_success += MaxOf(c.bite_success) / n;
  s.max_bash_success += MaxOf(c.bash_success) / n;
  s.max_gaze_bitable += MaxOf(c.gaze_bitable) / n;
  s.max_bite += MaxOf(c.bite) / n;
  s.per_run.push_back(t);
  s.peaks.push_back(static_cast<double>(t.peaks));
  const auto f = analysis::Table1Flags(t);
  for (std::size_t i = 0; i < f.size(); ++i) s.flags[i] += f[i] / n;
  s.structure += t.Structure() / n;
  const auto w = analysis::WindowShares(r.kind, 3, 1500);
  if (s.kind_over_time.size() < w.size()) s.kind_over_time.resize(w.size(), {0, 0, 0});
  for (std::size_t i = 0; i < w.size(); ++i) {
    for (std::size_t z = 0; z < 3; ++z) s.kind_over_time[i][z] += w[i][z] / n;
  }
}

}  // namespace

ToyRunMeasures MeasureToyRun(const RunRecord& r, const ToyRules& rules, double unlearnable) {
  return {.plateau = analysis::FindPlateau(r.mse, rules.plateau_relative),
          .paper = analysis::FindPlateau(r.mse, rules.plateau_paper),
          .shift = analysis::ClassifyShift(r.zone, unlearnable, rules.shift)};
}

ToySummary SummariseToy(const std::string& name, const std::vector<RunRecord>& recs,
                        const ToyRules& rules, double unlearnable, std::uint64_t period) {
  ToySummary s;
  s.name = name;
  s.runs = static_cast<std::uint32_t>(recs.size());
  s.level_t.resize(rules.mse_levels.size());
  std::size_t evals = 0;
  for (const auto& r : recs) evals = std::max(evals, r.mse.size());
  s.mean_curve.assign(evals, 0.0);
  double shifts = 0, sustained = 0;
  ZoneCounts counts;
  for (const RunRecord& r : recs) {
    s.seconds += r.seconds;
    const ToyRunMeasures m = MeasureToyRun(r, rules, unlearnable);
    AddCurve(s, r, m, rules, period, recs.size());
    shifts += m.shift.shift;
    sustained += m.shift.sustained;
    AddZones(s, counts, r, rules.shift.window, recs.size());
  }
  s.shift = recs.empty() ? 0 : shifts / static_cast<double>(recs.size());
  s.sustained = recs.empty() ? 0 : sustained / static_cast<double>(recs.size());
  if (counts.counted) {
    s.f1 = counts.share[0] / static_cast<double>(counts.counted);
    s.f2 = counts.share[1] / static_cast<double>(counts.counted);
    s.f3 = counts.share[2] / static_cast<double>(counts.counted);
  }
  return s;
}

double MseAt(const ToySummary& s, std::uint64_t step, std::uint64_t period) {
  const std::size_t i = static_cast<std::size_t>(step / period);
  return i < s.mean_curve.size() ? s.mean_curve[i] : NAN;
}

std::vector<std::uint64_t> TimesUpTo(const std::vector<std::uint64_t>& fixed, std::uint64_t steps) {
  std::vector<std::uint64_t> times;
  for (std::uint64_t t : fixed) {
    if (t < steps) times.push_back(t);
  }
  times.push_back(steps);
  return times;
}

PlaySummary SummarisePlay(const std::string& name, const std::vector<RunRecord>& recs) {
  PlaySummary s;
  s.name = name;
  s.runs = static_cast<std::uint32_t>(recs.size());
  s.flags.assign(8, 0.0);
  for (const RunRecord& r : recs) AddPlayRun(s, r, static_cast<double>(recs.size()));
  return s;
}

std::size_t TypicalRun(const PlaySummary& s) {
  for (std::size_t i = 0; i < s.per_run.size(); ++i) {
    if (s.per_run[i].complete) return i;
  }
  return 0;
}

std::vector<double> Regions(const std::vector<RunRecord>& recs) {
  std::vector<double> regions;
  for (const auto& x : recs) regions.push_back(static_cast<double>(x.regions));
  return regions;
}

}  // namespace iac::experiments
