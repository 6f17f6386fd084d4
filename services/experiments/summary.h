// The measures over a batch of runs: each run measured with common/analysis,
// then summed up over the batch (docs/experiments.md defines each measure).
// Plain data in, plain data out: the reports format these structures.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "common/analysis/analysis.h"
#include "services/experiments/batch.h"

namespace iac::experiments {

// The toy room's definitions (docs/experiments.md).
struct ToyRules {
  analysis::ShiftRule shift;
  analysis::PlateauRule plateau_relative{10, 0.0025, true};
  analysis::PlateauRule plateau_paper{5, 1e-4, false};
  std::vector<double> mse_levels{0.01, 0.005, 0.003, 0.002};
  std::size_t test_size = 500;
  std::uint64_t test_seed = 1000003;
};

// The measures of one toy-room run: its plateaus (both rules) and its shift.
struct ToyRunMeasures {
  analysis::Plateau plateau, paper;
  analysis::Shift shift;
};
ToyRunMeasures MeasureToyRun(const RunRecord& r, const ToyRules& rules, double unlearnable);

// The toy-room measures of a batch (steps are evaluation index x period).
struct ToySummary {
  std::string name;
  std::uint32_t runs = 0;
  std::vector<double> plateau_t, plateau_mse, paper_t, paper_mse;  // of the runs with one
  std::vector<std::vector<double>> level_t;  // per level: steps of the runs that reached it
  std::vector<double> final_mse;
  std::vector<double> mean_curve;                           // mean MSE per evaluation
  double shift = 0, sustained = 0, f1 = 0, f2 = 0, f3 = 0;  // shares (after the first shift window)
  std::vector<std::array<double, 3>> shares_over_time;      // mean per 1000-step window
  double seconds = 0;
};
ToySummary SummariseToy(const std::string& name, const std::vector<RunRecord>& recs,
                        const ToyRules& rules, double unlearnable, std::uint64_t period);

// The mean MSE of the batch at `step` (the evaluation step / period); NaN
// past the last evaluation.
double MseAt(const ToySummary& s, std::uint64_t step, std::uint64_t period);

// The times of a table of MSEs: each of `fixed` (ascending) that comes
// before the run's last step `steps`, then `steps`; each time once.
std::vector<std::uint64_t> TimesUpTo(const std::vector<std::uint64_t>& fixed, std::uint64_t steps);

// The playground measures of a batch (Table 1 per run and over the runs).
struct PlaySummary {
  std::string name;
  std::uint32_t runs = 0;
  std::vector<double> peaks;
  std::vector<double> flags;  // share of yes per boolean measure (8)
  double structure = 0;
  // Why structure is missing: the highest value each run's curve reaches,
  // averaged over the runs (success peaks need 0.15, gaze peaks 0.3).
  double max_bite_success = 0, max_bash_success = 0, max_gaze_bitable = 0, max_bite = 0;
  std::vector<std::array<double, 3>> kind_over_time;  // per 1500 steps
  double seconds = 0;
  std::vector<analysis::Table1> per_run;
};
PlaySummary SummarisePlay(const std::string& name, const std::vector<RunRecord>& recs);

// The index of the playground's typical run: the first run with the complete
// scenario, else the first run (0 for an empty batch).
std::size_t TypicalRun(const PlaySummary& s);

// The regions at the end of each run.
std::vector<double> Regions(const std::vector<RunRecord>& recs);

}  // namespace iac::experiments
