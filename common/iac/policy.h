// Action selection (paper §4.6): K candidate actions, each valued by the
// region its SM would fall in; IAC takes the one of highest expected learning
// progress, with ε-greedy random actions. Also the baselines MAX and RANDOM of
// §6.5, the group-2 global-progress drive of §3.2, and §4.6's Q-learning over
// learning progress (docs/algorithm.md defines its state, action and reward).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <unordered_map>
#include <vector>

#include "common/iac/expert.h"
#include "common/iac/params.h"
#include "common/iac/partition.h"
#include "common/iac/progress.h"
#include "common/iac/rng.h"
#include "common/iac/spec.h"

namespace iac {

// Whether `p.sensor_weights` fits the world of `spec`: empty, or one weight
// per sensor. The error names "sensor_weights" and the world.
std::optional<ParamError> InvalidFor(const PolicyParams& p, const WorldSpec& spec);

// The action chosen for one step.
struct Decision {
  std::vector<float> action;   // M(t)
  bool greedy = false;         // false for an ε or RANDOM draw
  RegionId region = 0;         // region of the chosen (M(t), S(t))
  double expected_reward = 0;  // its value under the policy (0 when random)
};

class Policy {
 public:
  // Draws from Rng(seed, 2), a stream of its own. `params` and `progress`
  // must be valid (Invalid(), else the process aborts); throws
  // std::invalid_argument "policy.sensor_weights: ..." if the sensor weights
  // do not fit `spec` (InvalidFor), which may come from a robot at run time.
  Policy(const PolicyParams& params, const ProgressParams& progress, const WorldSpec& spec,
         std::uint64_t seed);

  // Chooses M(t) in context S(t) given the region partition and the regions'
  // latest values. Throws std::invalid_argument on a malformed S(t).
  void Choose(const Partition& partition, const ProgressTable& values, std::span<const float> s,
              Decision& out);

  // Tells the policy the error of the step just made (the group-2 drive keeps
  // a global error curve and a memory of recent (SM, e) pairs).
  void Observe(std::span<const float> sm, double error);

  const PolicyParams& params() const { return params_; }
  Rng& rng() { return rng_; }
  // 64-bit draws of the generator so far (Rng::draws).
  std::uint64_t draws() const { return rng_.draws(); }

  // Stale progress (params().stale_halflife > 0): for each region id, 1 + the
  // number of decisions made when the policy last chose in it or first saw
  // it, 0 for a region not yet seen. Empty when staleness is off. What a
  // resumed policy needs, with the generator's draws, to continue a run.
  std::vector<std::uint64_t> Visits() const;
  // Continues after `decisions` decisions with the visits `visits` (as
  // Visits() returned them then).
  void RestoreVisits(std::uint64_t decisions, std::span<const std::uint64_t> visits);

  // The index a non-argmax rule draws from candidate values `values` (not
  // empty): kProportional with probability max(v, 0) / Σ max(v, 0) (uniform
  // when every value is ≤ 0), kSoftmax with probability ∝ exp(v / temperature).
  // One Uniform() draw. kArgmax is handled by Choose (ties at random).
  static std::size_t DrawIndex(std::span<const double> values, SelectionRule rule,
                               double temperature, Rng& rng);

  // Q_LEARNING: the action value Q(R) of each region seen so far (a region
  // is first seen when a candidate or the last SM falls in it, and starts
  // with its nearest seen ancestor's value, 0 for none).
  const std::unordered_map<RegionId, double>& q_values() const { return q_; }

 private:
  double Value(const RegionValue& v) const;
  // 2^(-age / stale_halflife) for region `id`; registers unseen regions.
  double StaleFactor(RegionId id);
  double GlobalValue(std::span<const float> sm) const;
  // The value of the candidate in candidate_, which lies in `region`: its
  // region's (or, for GLOBAL_PROGRESS, the global curve's), times the stale
  // factor if `stale`.
  double CandidateValue(const ProgressTable& values, RegionId region, bool stale);
  // Choose's three ways, each writing `out` whole with S(t) already in
  // candidate_: one uniform action (an ε step or RANDOM); K candidates and
  // a draw by the non-argmax selection rule; K candidates and the argmax,
  // ties at random. Each marks the chosen region visited if `stale`.
  void ChooseRandom(const Partition& partition, bool stale, Decision& out);
  void ChooseByRule(const Partition& partition, const ProgressTable& values, bool stale,
                    Decision& out);
  void ChooseArgmax(const Partition& partition, const ProgressTable& values, bool stale,
                    Decision& out);
  // Q_LEARNING: K candidates valued by Q; the update of the last step's
  // Q(R) with the reward of its region and the candidates' best Q; then
  // the argmax (ties at random), or, if `random`, a uniform candidate.
  void ChooseQ(const Partition& partition, const ProgressTable& values, bool random, Decision& out);
  // Q(id), registering an unseen region with its nearest seen ancestor's Q.
  double& QOf(const Partition& partition, RegionId id);
  // Q(R) += α (reward(R) + γ next_best − Q(R)), R the leaf now holding the
  // last SM.
  void UpdateQ(const Partition& partition, const ProgressTable& values, double next_best);

  PolicyParams params_;
  bool plain_progress_ = false;  // the paper's reward: the signed LP alone
  WorldSpec spec_;
  Rng rng_;
  ActionSampler sampler_;
  Metric metric_;
  std::vector<float> candidate_;  // SM of the candidate under evaluation
  std::vector<float> best_;
  // Group 2 (§3.2): the global error curve and its recent (SM, e) memory.
  ErrorWindow global_errors_;
  std::vector<float> memory_sm_;
  std::vector<double> memory_error_;
  std::size_t memory_next_ = 0;
  // Non-argmax rules: every candidate's motors and value.
  std::vector<float> all_motors_;
  std::vector<double> all_values_;
  std::vector<RegionId> all_regions_;
  // Stale progress: the step at which the policy last chose in each region.
  std::uint64_t clock_ = 0;
  std::vector<std::uint64_t> last_visit_;
  // Q_LEARNING: Q per region, and the SM of the last decision.
  std::unordered_map<RegionId, double> q_;
  std::vector<float> last_sm_;
  bool has_last_ = false;
};

}  // namespace iac
