// The parameters of the IAC core, as plain structs with the paper's defaults.
// The experiment configuration (common/config) fills them from JSON and
// checks each with its Invalid() below, once; the constructors that take them
// only assert (AssertValid). docs/configuration.md lists the ranges.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace iac {

// A parameter out of range: the field's name within its struct (the JSON
// name, "split_threshold" or "sensor_weights[1]") and why, in the words of
// the config's errors ("must be at least 2, got 1").
struct ParamError {
  std::string field;
  std::string reason;
};

// Aborts the process with "iac: invalid <what>.<field>: <reason>" on stderr
// when `error` holds a value, in every build type. The constructors call it
// on parameters that the config (or the caller) must already have checked.
void AssertValid(const std::optional<ParamError>& error, const char* what);

// "must be a finite number" for a NaN or an infinity, else nothing: the
// first check of every double parameter.
std::optional<ParamError> NonFinite(const std::string& field, double value);

// %.9g: how a double is written in a ParamError's reason.
std::string FormatParam(double value);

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

// The first field of `p` out of range (kind outside the enum, k < 1,
// lwr_ridge < 0 or not finite), or nothing.
std::optional<ParamError> Invalid(const ExpertParams& p);

// The region tree (paper §4.3).
struct RegionParams {
  // Criterion C1: a region splits when it holds more than T exemplars.
  std::size_t split_threshold = 250;
  // Each side of a C2 cut keeps at least this many exemplars.
  std::size_t min_child_size = 1;
  // Off (the paper): C2's ties go to the lowest dimension, then the lowest
  // cut. On: to the most balanced cut (the largest smaller side), then the
  // earlier one (docs/algorithm.md, "C2 on binary outputs").
  bool balanced_ties = false;
};

// The first field of `p` out of range (split_threshold < 2, min_child_size
// outside [1, (split_threshold + 1) / 2]), or nothing.
std::optional<ParamError> Invalid(const RegionParams& p);

// Learning progress in each region (paper §4.5).
struct ProgressParams {
  // θ: errors averaged in each mean are the last θ+1.
  std::size_t smoothing = 25;
  // τ: the older mean ends τ errors before the newer one.
  std::size_t window = 15;
};

// The ranges of ProgressParams, which bound the error lists' memory.
inline constexpr std::size_t kMaxSmoothing = 100000;
inline constexpr std::size_t kMaxWindow = 100000;

// The first field of `p` out of range (smoothing above kMaxSmoothing, window
// outside [1, kMaxWindow]), or nothing.
std::optional<ParamError> Invalid(const ProgressParams& p);

// How the next action is chosen (paper §4.6, §6.5, §3).
enum class PolicyKind {
  kIac,             // max expected learning progress of the candidate's region
  kMax,             // max mean error <e> of the candidate's region (§6.5)
  kRandom,          // uniform random action (§6.5)
  kGlobalProgress,  // group 2 of §3: progress of one global error curve
  kQLearning,       // §4.6's extension: Q-learning with learning progress as the reward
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
  // kQLearning (docs/algorithm.md): the discount γ of future progress, in
  // [0, 1), and the learning rate α of the Q update, in (0, 1].
  double discount = 0.9;
  double learning_rate = 0.1;
};

// The ranges of PolicyParams.
inline constexpr std::size_t kMaxCandidates = 1000000;
inline constexpr std::size_t kMaxStaleHalflife = 100000000;

// The first field of `p` out of range, or nothing: kind or selection
// outside its enum, then a double not finite, then epsilon outside [0, 1],
// candidates outside [1, kMaxCandidates], global_memory < 1, temperature
// <= 0, stale_halflife above kMaxStaleHalflife, discount outside [0, 1),
// learning_rate outside (0, 1]. Whether
// sensor_weights fits a world is InvalidFor in common/iac/policy.h.
std::optional<ParamError> Invalid(const PolicyParams& p);

}  // namespace iac
