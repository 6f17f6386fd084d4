#include "common/iac/spec.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "common/iac/rng.h"

namespace iac {
namespace {

[[noreturn]] void Fail(const std::string& what) { throw std::invalid_argument(what); }

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

double WorldSpec::sm_lo(std::size_t j) const {
  if (j < motors.size()) {
    const int p = PrimitiveOf(j);
    const double lo = motors[j].lo;
    return p >= 0 ? std::min(lo, primitives[static_cast<std::size_t>(p)].off_value) : lo;
  }
  return sensors[j - motors.size()].lo;
}

double WorldSpec::sm_hi(std::size_t j) const {
  if (j < motors.size()) {
    const int p = PrimitiveOf(j);
    const double hi = motors[j].hi;
    return p >= 0 ? std::max(hi, primitives[static_cast<std::size_t>(p)].off_value) : hi;
  }
  return sensors[j - motors.size()].hi;
}

int WorldSpec::PrimitiveOf(std::size_t dim) const {
  for (std::size_t p = 0; p < primitives.size(); ++p) {
    for (std::size_t d : primitives[p].motor_dims) {
      if (d == dim) return static_cast<int>(p);
    }
  }
  return -1;
}

void WorldSpec::Validate() const {
  if (motors.empty()) Fail("world spec '" + name + "': no motor channel");
  if (sensors.empty()) Fail("world spec '" + name + "': no sensor channel");
  auto check = [&](const std::vector<Channel>& cs, const char* kind) {
    for (std::size_t i = 0; i < cs.size(); ++i) {
      const Channel& c = cs[i];
      const std::string where = std::string(kind) + "[" + std::to_string(i) + "] '" + c.name + "'";
      if (c.name.empty()) Fail(where + ": empty name");
      if (!std::isfinite(c.lo) || !std::isfinite(c.hi)) Fail(where + ": non-finite range");
      if (!(c.lo < c.hi)) Fail(where + ": range lo " + Fmt(c.lo) + " is not below hi " + Fmt(c.hi));
    }
  };
  check(motors, "motors");
  check(sensors, "sensors");
  for (std::size_t p = 0; p < primitives.size(); ++p) {
    const Primitive& prim = primitives[p];
    const std::string where = "primitives[" + std::to_string(p) + "] '" + prim.name + "'";
    if (prim.motor_dims.empty()) Fail(where + ": no motor dimension");
    if (!std::isfinite(prim.off_value)) Fail(where + ": non-finite off value");
    for (std::size_t d : prim.motor_dims) {
      if (d >= motors.size())
        Fail(where + ": motor dimension " + std::to_string(d) + " does not exist");
      if (PrimitiveOf(d) != static_cast<int>(p))
        Fail(where + ": motor dimension " + std::to_string(d) + " belongs to two primitives");
      if (prim.off_value >= motors[d].lo && prim.off_value <= motors[d].hi) {
        Fail(where + ": off value " + Fmt(prim.off_value) + " lies inside the range of motor '" +
             motors[d].name + "'");
      }
    }
  }
}

void WorldSpec::CheckAction(std::span<const float> m) const {
  if (m.size() != motors.size()) {
    Fail("action has " + std::to_string(m.size()) + " values, world '" + name + "' declares " +
         std::to_string(motors.size()) + " motors");
  }
  for (std::size_t p = 0; p < primitives.size(); ++p) {
    const Primitive& prim = primitives[p];
    std::size_t off = 0;
    for (std::size_t d : prim.motor_dims)
      off += (m[d] == static_cast<float>(prim.off_value)) ? 1u : 0u;
    if (off != 0 && off != prim.motor_dims.size()) {
      Fail("action switches primitive '" + prim.name + "' only partly off");
    }
  }
  for (std::size_t j = 0; j < m.size(); ++j) {
    const Channel& c = motors[j];
    const float v = m[j];
    if (std::isnan(v)) Fail("motor '" + c.name + "' is NaN");
    const int p = PrimitiveOf(j);
    if (p >= 0 && v == static_cast<float>(primitives[static_cast<std::size_t>(p)].off_value))
      continue;
    if (!(v >= static_cast<float>(c.lo) && v <= static_cast<float>(c.hi))) {
      Fail("motor '" + c.name + "' = " + Fmt(v) + " is outside [" + Fmt(c.lo) + ", " + Fmt(c.hi) +
           "]");
    }
  }
}

void WorldSpec::CheckSensors(std::span<const float> s) const {
  if (s.size() != sensors.size()) {
    Fail("sensor state has " + std::to_string(s.size()) + " values, world '" + name +
         "' declares " + std::to_string(sensors.size()) + " sensors");
  }
  for (std::size_t j = 0; j < s.size(); ++j) {
    const Channel& c = sensors[j];
    if (std::isnan(s[j])) Fail("sensor '" + c.name + "' is NaN");
    if (!(s[j] >= static_cast<float>(c.lo) && s[j] <= static_cast<float>(c.hi))) {
      Fail("sensor '" + c.name + "' = " + Fmt(s[j]) + " is outside [" + Fmt(c.lo) + ", " +
           Fmt(c.hi) + "]");
    }
  }
}

ActionSampler::ActionSampler(const WorldSpec& spec)
    : primitives_(spec.primitives), exclusive_(spec.exclusive_primitives) {
  for (const Channel& c : spec.motors) {
    lo_.push_back(c.lo);
    span_.push_back(c.hi - c.lo);
  }
}

void ActionSampler::Sample(Rng& rng, std::span<float> out) const {
  const std::size_t n = lo_.size();
  std::size_t j = 0;
  double a, b;
  for (; j + 1 < n; j += 2) {
    rng.UniformPair(a, b);
    out[j] = static_cast<float>(lo_[j] + span_[j] * a);
    out[j + 1] = static_cast<float>(lo_[j + 1] + span_[j + 1] * b);
  }
  if (j < n) out[j] = static_cast<float>(lo_[j] + span_[j] * rng.Uniform());
  if (primitives_.empty()) return;
  auto off = [&](const Primitive& p) {
    for (std::size_t d : p.motor_dims) out[d] = static_cast<float>(p.off_value);
  };
  if (exclusive_) {
    // One of {none, p1, ..., pk}, uniformly.
    const std::uint64_t on = rng.Below(primitives_.size() + 1);
    for (std::size_t p = 0; p < primitives_.size(); ++p) {
      if (p + 1 != on) off(primitives_[p]);
    }
  } else {
    for (const Primitive& p : primitives_) {
      if (!rng.Bernoulli(0.5)) off(p);
    }
  }
}

void SampleAction(const WorldSpec& spec, Rng& rng, std::span<float> out) {
  ActionSampler(spec).Sample(rng, out);
}

}  // namespace iac
