#include "common/iac/decider.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace iac {

Decider::Decider(const PolicyParams& policy, const ProgressParams& progress, const WorldSpec& spec,
                 std::uint64_t seed, bool lockstep)
    : spec_(spec), policy_(policy, progress, spec, seed), sm_(spec.sm_dim()), lockstep_(lockstep) {
  table_.Mutable(partition_.root()).mean_outcome.assign(spec_.sensor_dim(), 0.0f);
}

const Decision& Decider::Decide(std::uint64_t step, std::span<const float> s) {
  if (in_flight_ || step != next_) {
    throw std::logic_error("decide step " + std::to_string(step) + ": the protocol is at step " +
                           std::to_string(next_) + (in_flight_ ? ", in flight" : ""));
  }
  policy_.Choose(partition_, table_, s, decision_);
  const std::size_t md = spec_.motor_dim();
  std::copy(decision_.action.begin(), decision_.action.end(), sm_.begin());
  std::copy(s.begin(), s.end(), sm_.begin() + static_cast<std::ptrdiff_t>(md));
  if (lockstep_) {
    in_flight_ = true;
  } else {
    ++next_;
  }
  return decision_;
}

void Decider::Apply(const StepOutcome& o) {
  if (!lockstep_) throw std::logic_error("Apply on a free-running Decider");
  if (!in_flight_ || o.step != next_) {
    throw std::invalid_argument("outcome of step " + std::to_string(o.step) +
                                ", the step in flight is " +
                                (in_flight_ ? std::to_string(next_) : "none"));
  }
  if (o.region != decision_.region) {
    throw std::invalid_argument("outcome of region " + std::to_string(o.region) +
                                ", the step's SM is in region " + std::to_string(decision_.region));
  }
  const std::size_t expected = o.split ? 3 : 1;
  if (o.updates.size() != expected || o.updates[0].value.region != o.region ||
      (o.split && (o.split->parent != o.region || o.updates[1].value.region != o.split->left ||
                   o.updates[2].value.region != o.split->right))) {
    throw std::invalid_argument("outcome of step " + std::to_string(o.step) +
                                " does not update the region and its split's children in order");
  }
  if (o.split) partition_.Apply(*o.split);  // throws, unchanged, on a bad split
  for (const RegionUpdate& u : o.updates) SetValue(u);
  policy_.Observe(sm_, o.error);
  in_flight_ = false;
  ++next_;
}

void Decider::SetValue(const RegionUpdate& u) {
  RegionValue& v = table_.Mutable(u.value.region);
  SetProgress(v, u.value);
  v.mean_outcome = u.mean_outcome;
}

void Decider::Resume(const ResumePoint& p) {
  if (next_ != 0 || in_flight_) throw std::logic_error("Resume on a Decider already in use");
  if (policy_.params().kind == PolicyKind::kGlobalProgress) {
    throw std::runtime_error("cannot resume the run at step " + std::to_string(p.step) +
                             ": the GLOBAL_PROGRESS policy's memory of recent errors is on no "
                             "topic (a restarted selector resumes IAC, MAX and RANDOM runs)");
  }
  if (policy_.params().kind == PolicyKind::kQLearning) {
    throw std::runtime_error("cannot resume the run at step " + std::to_string(p.step) +
                             ": the Q_LEARNING policy's action values are on no topic (a "
                             "restarted selector resumes IAC, MAX and RANDOM runs)");
  }
  Partition partition;
  for (const SplitEvent& s : p.splits) partition.Apply(s);
  // Without values (a free-running resume, which takes them as they come)
  // the root keeps its initial value.
  ProgressTable table = p.values.empty() ? table_ : ProgressTable{};
  for (const RegionUpdate& u : p.values) {
    if (!partition.Contains(u.value.region) || !partition.IsLeaf(u.value.region)) {
      throw std::invalid_argument("a value of region " + std::to_string(u.value.region) +
                                  ", which is not a leaf of the resumed partition");
    }
    RegionValue& v = table.Mutable(u.value.region);
    SetProgress(v, u.value);
    v.mean_outcome = u.mean_outcome;
  }
  policy_.rng().Discard(p.policy_draws);
  policy_.RestoreVisits(p.step, p.policy_visits);
  partition_ = std::move(partition);
  table_ = std::move(table);
  next_ = p.step;
}

}  // namespace iac
