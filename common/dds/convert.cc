#include "common/dds/convert.h"

#include <cmath>
#include <cstdio>

#include "common/iac/step.h"

namespace iac::dds {
namespace {

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

iac_msgs_Channel ToSample(const Channel& c) {
  iac_msgs_Channel out{};
  out.name = Str(c.name);
  out.lo = c.lo;
  out.hi = c.hi;
  return out;
}

std::vector<Channel> ToChannels(const dds_sequence_iac_msgs_Channel& seq) {
  std::vector<Channel> out;
  out.reserve(seq._length);
  for (std::uint32_t i = 0; i < seq._length; ++i) {
    const iac_msgs_Channel& c = seq._buffer[i];
    out.push_back(Channel{std::string(View(c.name)), c.lo, c.hi});
  }
  return out;
}

}  // namespace

void CheckRun(const char* run_id, const std::string& expected) {
  if (View(run_id) != expected) {
    throw SampleError("run id '" + std::string(View(run_id)) + "' is not this run's '" + expected +
                      "'");
  }
}

void CheckFinite(double v, const char* field) {
  if (!std::isfinite(v)) throw SampleError(std::string(field) + " is not finite (" + Fmt(v) + ")");
}

void CheckFinite(std::span<const float> v, const char* field) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      throw SampleError(std::string(field) + "[" + std::to_string(i) + "] is not finite (" +
                        Fmt(v[i]) + ")");
    }
  }
}

WorldSpecSample::WorldSpecSample(const WorldSpec& spec, const std::string& run_id,
                                 std::uint64_t steps)
    : run_id_(run_id), spec_(spec) {
  for (const Channel& c : spec_.motors) motors_.push_back(ToSample(c));
  for (const Channel& c : spec_.sensors) sensors_.push_back(ToSample(c));
  for (const Primitive& p : spec_.primitives) {
    dims_.emplace_back(p.motor_dims.begin(), p.motor_dims.end());
  }
  for (std::size_t i = 0; i < spec_.primitives.size(); ++i) {
    iac_msgs_Primitive p{};
    p.name = Str(spec_.primitives[i].name);
    p.motor_dims._buffer = dims_[i].data();
    p.motor_dims._length = p.motor_dims._maximum = static_cast<std::uint32_t>(dims_[i].size());
    p.motor_dims._release = false;
    p.off_value = spec_.primitives[i].off_value;
    primitives_.push_back(p);
  }
  sample_.run_id = Str(run_id_);
  sample_.step = 0;
  sample_.world = Str(spec_.name);
  sample_.motors = {static_cast<std::uint32_t>(motors_.size()),
                    static_cast<std::uint32_t>(motors_.size()), motors_.data(), false};
  sample_.sensors = {static_cast<std::uint32_t>(sensors_.size()),
                     static_cast<std::uint32_t>(sensors_.size()), sensors_.data(), false};
  sample_.primitives = {static_cast<std::uint32_t>(primitives_.size()),
                        static_cast<std::uint32_t>(primitives_.size()), primitives_.data(), false};
  sample_.exclusive_primitives = spec_.exclusive_primitives;
  sample_.steps = steps;
}

WorldSpec ToWorldSpec(const iac_msgs_WorldSpec& m) {
  WorldSpec spec;
  spec.name = std::string(View(m.world));
  spec.motors = ToChannels(m.motors);
  spec.sensors = ToChannels(m.sensors);
  for (std::uint32_t i = 0; i < m.primitives._length; ++i) {
    const iac_msgs_Primitive& p = m.primitives._buffer[i];
    Primitive prim;
    prim.name = std::string(View(p.name));
    for (std::uint32_t j = 0; j < p.motor_dims._length; ++j) {
      prim.motor_dims.push_back(p.motor_dims._buffer[j]);
    }
    prim.off_value = p.off_value;
    spec.primitives.push_back(std::move(prim));
  }
  spec.exclusive_primitives = m.exclusive_primitives;
  try {
    spec.Validate();
  } catch (const std::invalid_argument& e) {
    throw SampleError(e.what());
  }
  return spec;
}

SplitEvent ToSplitEvent(const iac_msgs_RegionSplit& m) {
  SplitEvent s;
  s.step = m.step;
  s.parent = m.region;
  s.left = m.left;
  s.right = m.right;
  s.dim = m.dim;
  s.cut = m.cut;
  s.left_count = m.left_count;
  s.right_count = m.right_count;
  CheckFinite(s.cut, "cut");
  if (s.left == s.right || s.left == s.parent || s.right == s.parent) {
    throw SampleError("split of region " + std::to_string(s.parent) + " names children " +
                      std::to_string(s.left) + " and " + std::to_string(s.right) +
                      ", not two new distinct regions");
  }
  if (s.left_count == 0 || s.right_count == 0) {
    throw SampleError("split of region " + std::to_string(s.parent) + " leaves a side empty");
  }
  return s;
}

void CheckSplitFits(const SplitEvent& split, const WorldSpec& spec) {
  try {
    iac::CheckSplitFits(split, spec);
  } catch (const std::invalid_argument& e) {
    throw SampleError(e.what());
  }
}

iac_msgs_MotorCommand ToCommand(const Decision& d, const std::string& run_id, std::uint64_t step,
                                std::uint64_t age, std::uint64_t draws,
                                std::span<const std::uint64_t> visits) {
  iac_msgs_MotorCommand m{};
  m.run_id = Str(run_id);
  m.step = step;
  m.values = FloatSeq(d.action);
  m.greedy = d.greedy;
  m.region = d.region;
  m.expected_reward = d.expected_reward;
  m.progress_age = age;
  m.policy_draws = draws;
  m.policy_visits = U64Seq(visits);
  return m;
}

ProgressRecord ToProgressRecord(const iac_msgs_LearningProgress& m) {
  CheckFinite(m.progress, "progress");
  CheckFinite(m.mean_error, "mean_error");
  CheckFinite(m.step_error, "step_error");
  if (m.step_samples != (m.split ? 3u : 1u)) {
    throw SampleError("step_samples " + std::to_string(m.step_samples) +
                      " does not fit split=" + (m.split ? "true" : "false"));
  }
  return ProgressRecord{m.step, ProgressUpdate{m.region, m.progress, m.mean_error, m.errors},
                        m.step_error, m.step_region, m.split};
}

StatsRecord ToStatsRecord(const iac_msgs_RegionStats& m) {
  const auto mean = Values(m.mean_outcome);
  CheckFinite(mean, "mean_outcome");
  if (m.step_samples != 1 && m.step_samples != 3) {
    throw SampleError("step_samples must be 1 or 3");
  }
  return StatsRecord{m.step, std::vector<float>(mean.begin(), mean.end())};
}

iac_msgs_RegionSplit ToSample(const SplitEvent& s, const std::string& run_id) {
  iac_msgs_RegionSplit m{};
  m.region = s.parent;
  m.run_id = Str(run_id);
  m.step = s.step;
  m.left = s.left;
  m.right = s.right;
  m.dim = s.dim;
  m.cut = s.cut;
  m.left_count = s.left_count;
  m.right_count = s.right_count;
  return m;
}

void CheckTransition(const iac_msgs_Transition& m, const WorldSpec& spec) {
  const auto sm = Values(m.sm), s_next = Values(m.s_next);
  if (sm.size() != spec.sm_dim()) {
    throw SampleError("sm has " + std::to_string(sm.size()) + " values, world '" + spec.name +
                      "' declares " + std::to_string(spec.sm_dim()));
  }
  if (s_next.size() != spec.sensor_dim()) {
    throw SampleError("s_next has " + std::to_string(s_next.size()) + " values, world '" +
                      spec.name + "' declares " + std::to_string(spec.sensor_dim()));
  }
  try {
    spec.CheckAction(sm.first(spec.motor_dim()));
    spec.CheckSensors(sm.subspan(spec.motor_dim()));
    spec.CheckSensors(s_next);
  } catch (const std::invalid_argument& e) {
    throw SampleError(e.what());
  }
}

}  // namespace iac::dds
