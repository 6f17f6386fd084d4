#include "common/iac/policy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace iac {

std::optional<ParamError> InvalidFor(const PolicyParams& p, const WorldSpec& spec) {
  const std::size_t sensors = spec.sensor_dim();
  if (p.sensor_weights.empty() || p.sensor_weights.size() == sensors) return std::nullopt;
  return ParamError{"sensor_weights", "must be empty or hold one weight per sensor of " +
                                          spec.name + " (" + std::to_string(sensors) + "), got " +
                                          std::to_string(p.sensor_weights.size())};
}

Policy::Policy(const PolicyParams& params, const ProgressParams& progress, const WorldSpec& spec,
               std::uint64_t seed)
    : params_(params),
      spec_(spec),
      rng_(seed, 2),
      sampler_(spec),
      metric_(spec),
      global_errors_(progress.smoothing, progress.window) {
  AssertValid(Invalid(params), "policy");
  AssertValid(Invalid(progress), "progress");
  spec_.Validate();
  if (const auto e = InvalidFor(params, spec)) {
    throw std::invalid_argument("policy." + e->field + ": " + e->reason);
  }
  const bool progress_reward =
      params.kind == PolicyKind::kIac || params.kind == PolicyKind::kQLearning;
  plain_progress_ = progress_reward && !params.absolute_progress && params.progress_weight == 1.0 &&
                    params.sensor_weights.empty();
  candidate_.resize(spec.sm_dim());
  best_.resize(spec.motor_dim());
}

double Policy::Value(const RegionValue& v) const {
  if (params_.kind == PolicyKind::kMax) return v.mean_error;
  if (plain_progress_) return v.progress;
  double r =
      params_.progress_weight * (params_.absolute_progress ? std::abs(v.progress) : v.progress);
  for (std::size_t i = 0; i < params_.sensor_weights.size() && i < v.mean_outcome.size(); ++i) {
    r += params_.sensor_weights[i] * v.mean_outcome[i];
  }
  return r;
}

std::size_t Policy::DrawIndex(std::span<const double> values, SelectionRule rule,
                              double temperature, Rng& rng) {
  const std::size_t n = values.size();
  if (n == 0) throw std::invalid_argument("DrawIndex: no candidate");
  double total = 0.0;
  double top = -std::numeric_limits<double>::infinity();
  for (double v : values) top = std::max(top, v);
  auto weight = [&](double v) {
    return rule == SelectionRule::kSoftmax ? std::exp((v - top) / temperature) : std::max(v, 0.0);
  };
  for (double v : values) total += weight(v);
  const double u = rng.Uniform();
  if (!(total > 0.0)) return std::min(n - 1, static_cast<std::size_t>(u * static_cast<double>(n)));
  const double target = u * total;
  double acc = 0.0;
  std::size_t last_positive = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weight(values[i]);
    if (w <= 0.0) continue;
    last_positive = i;
    acc += w;
    if (target < acc) return i;
  }
  return last_positive;  // rounding: target == total
}

double Policy::StaleFactor(RegionId id) {
  if (id >= last_visit_.size()) last_visit_.resize(static_cast<std::size_t>(id) + 1, UINT64_MAX);
  std::uint64_t& last = last_visit_[id];
  if (last == UINT64_MAX) last = clock_;  // first seen: a split made it at the last step
  const double age = static_cast<double>(clock_ - last);
  return std::exp2(-age / static_cast<double>(params_.stale_halflife));
}

double Policy::GlobalValue(std::span<const float> sm) const {
  // KGA of group 2: the expected error of the candidate (that of the nearest
  // remembered SM) against the recent mean of the one global error curve.
  const std::size_t n = memory_error_.size();
  if (n == 0) return 0.0;
  const std::size_t d = spec_.sm_dim();
  float best = std::numeric_limits<float>::infinity();
  double expected = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const float dist = metric_.Distance(&memory_sm_[i * d], sm.data());
    if (dist < best) {
      best = dist;
      expected = memory_error_[i];
    }
  }
  return global_errors_.mean_error() - expected;
}

double Policy::CandidateValue(const ProgressTable& values, RegionId region, bool stale) {
  double v = params_.kind == PolicyKind::kGlobalProgress ? GlobalValue(candidate_)
                                                         : Value(values.at(region));
  if (stale) v *= StaleFactor(region);
  return v;
}

void Policy::ChooseRandom(const Partition& partition, bool stale, Decision& out) {
  const std::span<float> m(candidate_.data(), spec_.motor_dim());
  sampler_.Sample(rng_, m);
  std::copy(m.begin(), m.end(), out.action.begin());
  out.greedy = false;
  out.region = partition.Locate(candidate_);
  out.expected_reward = 0.0;
  if (stale) {
    StaleFactor(out.region);
    last_visit_[out.region] = clock_;
  }
}

void Policy::ChooseByRule(const Partition& partition, const ProgressTable& values, bool stale,
                          Decision& out) {
  const std::size_t md = spec_.motor_dim();
  const std::span<float> m(candidate_.data(), md);
  const std::size_t k = params_.candidates;
  all_motors_.resize(k * md);
  all_values_.resize(k);
  all_regions_.resize(k);
  for (std::size_t c = 0; c < k; ++c) {
    sampler_.Sample(rng_, m);
    const RegionId region = partition.Locate(candidate_);
    all_values_[c] = CandidateValue(values, region, stale);
    all_regions_[c] = region;
    std::copy(m.begin(), m.end(), all_motors_.begin() + static_cast<std::ptrdiff_t>(c * md));
  }
  const std::size_t pick = DrawIndex(all_values_, params_.selection, params_.temperature, rng_);
  std::copy_n(all_motors_.begin() + static_cast<std::ptrdiff_t>(pick * md), md, out.action.begin());
  out.greedy = true;
  out.region = all_regions_[pick];
  out.expected_reward = all_values_[pick];
  if (stale) last_visit_[out.region] = clock_;
}

void Policy::ChooseArgmax(const Partition& partition, const ProgressTable& values, bool stale,
                          Decision& out) {
  const std::span<float> m(candidate_.data(), spec_.motor_dim());
  double best_value = -std::numeric_limits<double>::infinity();
  RegionId best_region = 0;
  std::uint64_t ties = 0;
  for (std::size_t c = 0; c < params_.candidates; ++c) {
    sampler_.Sample(rng_, m);
    const RegionId region = partition.Locate(candidate_);
    const double v = CandidateValue(values, region, stale);
    // Ties are broken uniformly at random by reservoir sampling: the j-th
    // equal candidate replaces the kept one with probability 1/j.
    if (v > best_value) {
      best_value = v;
      ties = 1;
    } else if (v == best_value) {
      ++ties;
      if (rng_.Below(ties) != 0) continue;
    } else {
      continue;
    }
    best_region = region;
    std::copy(m.begin(), m.end(), best_.begin());
  }
  std::copy(best_.begin(), best_.end(), out.action.begin());
  out.greedy = true;
  out.region = best_region;
  out.expected_reward = best_value;
  if (stale) last_visit_[out.region] = clock_;
}

double& Policy::QOf(const Partition& partition, RegionId id) {
  if (const auto it = q_.find(id); it != q_.end()) return it->second;
  double inherited = 0.0;
  for (RegionId a = id; a != partition.Parent(a);) {
    a = partition.Parent(a);
    if (const auto it = q_.find(a); it != q_.end()) {
      inherited = it->second;
      break;
    }
  }
  return q_[id] = inherited;
}

void Policy::UpdateQ(const Partition& partition, const ProgressTable& values, double next_best) {
  const RegionId r = partition.Locate(last_sm_);
  double& q = QOf(partition, r);
  const double reward = Value(values.at(r));
  q += params_.learning_rate * (reward + params_.discount * next_best - q);
}

void Policy::ChooseQ(const Partition& partition, const ProgressTable& values, bool random,
                     Decision& out) {
  const std::size_t md = spec_.motor_dim();
  const std::span<float> m(candidate_.data(), md);
  const std::size_t k = params_.candidates;
  all_motors_.resize(k * md);
  all_regions_.resize(k);
  double next_best = -std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < k; ++c) {
    sampler_.Sample(rng_, m);
    all_regions_[c] = partition.Locate(candidate_);
    next_best = std::max(next_best, QOf(partition, all_regions_[c]));
    std::copy(m.begin(), m.end(), all_motors_.begin() + static_cast<std::ptrdiff_t>(c * md));
  }
  if (has_last_) UpdateQ(partition, values, next_best);
  std::size_t pick = 0;
  if (random) {
    pick = static_cast<std::size_t>(rng_.Below(k));
  } else {
    double best = -std::numeric_limits<double>::infinity();
    std::uint64_t ties = 0;
    for (std::size_t c = 0; c < k; ++c) {
      const double v = q_.at(all_regions_[c]);  // after the update
      if (v > best) {
        best = v;
        ties = 1;
        pick = c;
      } else if (v == best && rng_.Below(++ties) == 0) {
        pick = c;
      }
    }
  }
  std::copy_n(all_motors_.begin() + static_cast<std::ptrdiff_t>(pick * md), md, out.action.begin());
  out.greedy = !random;
  out.region = all_regions_[pick];
  out.expected_reward = random ? 0.0 : q_.at(out.region);
  last_sm_.assign(candidate_.begin(), candidate_.end());
  std::copy_n(out.action.begin(), md, last_sm_.begin());
  has_last_ = true;
}

void Policy::Choose(const Partition& partition, const ProgressTable& values,
                    std::span<const float> s, Decision& out) {
  spec_.CheckSensors(s);
  const std::size_t md = spec_.motor_dim();
  out.action.resize(md);
  std::copy(s.begin(), s.end(), candidate_.begin() + static_cast<std::ptrdiff_t>(md));

  ++clock_;
  if (params_.kind == PolicyKind::kQLearning) {
    const bool random = rng_.Bernoulli(params_.epsilon);
    ChooseQ(partition, values, random, out);
    return;
  }
  const bool stale = params_.stale_halflife > 0 && params_.kind != PolicyKind::kGlobalProgress &&
                     params_.kind != PolicyKind::kRandom;
  // RANDOM draws no ε coin.
  if (params_.kind == PolicyKind::kRandom || rng_.Bernoulli(params_.epsilon)) {
    ChooseRandom(partition, stale, out);
  } else if (params_.selection != SelectionRule::kArgmax) {
    ChooseByRule(partition, values, stale, out);
  } else {
    ChooseArgmax(partition, values, stale, out);
  }
}

void Policy::Observe(std::span<const float> sm, double error) {
  if (params_.kind != PolicyKind::kGlobalProgress) return;
  global_errors_.Push(error);
  const std::size_t d = spec_.sm_dim();
  if (memory_error_.size() < params_.global_memory) {
    memory_sm_.insert(memory_sm_.end(), sm.begin(), sm.end());
    memory_error_.push_back(error);
  } else {
    std::copy(sm.begin(), sm.end(),
              memory_sm_.begin() + static_cast<std::ptrdiff_t>(memory_next_ * d));
    memory_error_[memory_next_] = error;
  }
  memory_next_ = (memory_next_ + 1) % params_.global_memory;
}

std::vector<std::uint64_t> Policy::Visits() const {
  std::vector<std::uint64_t> out;
  if (params_.stale_halflife == 0) return out;
  out.reserve(last_visit_.size());
  for (std::uint64_t v : last_visit_) out.push_back(v == UINT64_MAX ? 0 : v + 1);
  return out;
}

void Policy::RestoreVisits(std::uint64_t decisions, std::span<const std::uint64_t> visits) {
  clock_ = decisions;
  last_visit_.clear();
  for (std::uint64_t v : visits) last_visit_.push_back(v == 0 ? UINT64_MAX : v - 1);
}

}  // namespace iac
