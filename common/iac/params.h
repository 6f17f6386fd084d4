// The parameters of the IAC core, as plain structs with the paper's defaults.
// The experiment configuration (common/config) fills them from JSON.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace iac {

// The expert of each region (paper §4.4).
enum class ExpertKind {
  kNearestNeighbour,  // the paper's choice: S(t+1) of the closest exemplar
  kKnn,               // mean S(t+1) of the k closest exemplars
  kLwr,               // locally weighted linear regression (§7.4's model)
};

struct ExpertParams {
  ExpertKind kind = ExpertKind::kNearestNeighbour;
  // Neighbours averaged by k-NN, and used by LWR.
  std::size_t k = 5;
  // Ridge term added to LWR's normal equations, for ill-posed neighbourhoods.
  double lwr_ridge = 1e-6;
  // Footnote 2's variant: one expert over every exemplar, with the regions
  // only keeping the error lists.
  bool monolithic = false;
};

// The region tree (paper §4.3).
struct RegionParams {
  // Criterion C1: a region splits when it holds more than T exemplars.
  std::size_t split_threshold = 250;
  // Each side of a C2 cut keeps at least this many exemplars.
  std::size_t min_child_size = 1;
};

// Learning progress in each region (paper §4.5).
struct ProgressParams {
  // θ: errors averaged in each mean are the last θ+1.
  std::size_t smoothing = 25;
  // τ: the older mean ends τ errors before the newer one.
  std::size_t window = 15;
};

// How the next action is chosen (paper §4.6, §6.5, §3).
enum class PolicyKind {
  kIac,             // max expected learning progress of the candidate's region
  kMax,             // max mean error <e> of the candidate's region (§6.5)
  kRandom,          // uniform random action (§6.5)
  kGlobalProgress,  // group 2 of §3: progress of one global error curve
};

// How a candidate is picked from the candidates' values (the study's
// selection rules; the paper takes the maximum).
enum class SelectionRule {
  kArgmax,        // the paper's: the candidate of highest value, ties at random
  kProportional,  // a candidate with probability ∝ max(value, 0); uniform if all ≤ 0
  kSoftmax,       // a candidate with probability ∝ exp(value / temperature)
};

struct PolicyParams {
  PolicyKind kind = PolicyKind::kIac;
  // ε-greedy: probability of a uniform random action instead (§4.6: 0.35).
  double epsilon = 0.35;
  // Number of candidate actions sampled at each step.
  std::size_t candidates = 100;
  // R-IAC's |LP| instead of the signed LP; off as in the paper.
  bool absolute_progress = false;
  // Footnote 4: r = alpha_progress * LP + sum_i sensor_weights[i] * mean
  // S(t+1)_i of the candidate's region. Empty weights mean no extrinsic term.
  double progress_weight = 1.0;
  std::vector<double> sensor_weights;
  // Group 2's memory of recent (SM, e) pairs from which it predicts a
  // candidate's error (nearest neighbour among them).
  std::size_t global_memory = 250;
  // How a greedy step picks among the candidates (argmax as in the paper).
  SelectionRule selection = SelectionRule::kArgmax;
  // Temperature of kSoftmax, in the values' units (> 0).
  double temperature = 0.01;
  // Stale progress: a region's value is multiplied by 2^(-age / half-life),
  // age = steps since the policy last chose an action in it. 0 = off (paper).
  std::size_t stale_halflife = 0;
};

}  // namespace iac
