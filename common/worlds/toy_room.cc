// The toy room of paper §6. docs/worlds.md gives the equations and says why
// each constant was chosen.
#include "common/worlds/toy_room.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace iac {
namespace {

// The first constant that is not finite. It binds every field, so that a new
// field breaks the build here until it is checked.
std::optional<ParamError> NonFiniteParam(const ToyRoomParams& p) {
  const auto& [u, d, s, t, n] = p;
  for (const auto& [field, v] :
       {std::pair{"unlearnable_share", u}, std::pair{"max_distance", d},
        std::pair{"step_length", s}, std::pair{"turn_angle", t}, std::pair{"sensor_noise", n}}) {
    if (auto e = NonFinite(field, v)) return e;
  }
  return std::nullopt;
}

ParamError Bad(const char* field, const char* rule, double value) {
  return {field, std::string("must be ") + rule + " (got " + FormatParam(value) + ")"};
}

WorldSpec MakeSpec(const ToyRoomParams& p) {
  WorldSpec s;
  s.name = "toy_room";
  s.motors = {{"left", -1.0, 1.0}, {"right", -1.0, 1.0}, {"frequency", 0.0, 1.0}};
  s.sensors = {{"distance", 0.0, p.max_distance}};
  s.Validate();
  return s;
}

// The robot starts at the origin facing +x, with the toy at (d, 0) (the
// orienting reflex), and drives one step along an arc of length v with a
// heading change w. Returns the robot-toy distance at the end of the arc,
// before clamping.
double ArcDistance(double v, double w, double d) {
  // x = v sin(w)/w, y = v (1 - cos w)/w; series near w = 0, where the closed
  // form loses its digits (the series' error is below 1e-17 there).
  double sinc = 0.0;
  double cosc = 0.0;
  if (std::fabs(w) < 1e-4) {
    const double w2 = w * w;
    sinc = 1.0 - w2 / 6.0;
    cosc = w / 2.0 - w * w2 / 24.0;
  } else {
    sinc = std::sin(w) / w;
    cosc = (1.0 - std::cos(w)) / w;
  }
  const double x = v * sinc;
  const double y = v * cosc;
  return std::hypot(d - x, y);
}

}  // namespace

std::optional<ParamError> Invalid(const ToyRoomParams& p) {
  if (auto e = NonFiniteParam(p)) return e;
  if (!(p.unlearnable_share >= 0.0 && p.unlearnable_share < 1.0)) {
    return Bad("unlearnable_share", "in [0, 1)", p.unlearnable_share);
  }
  if (!(p.max_distance > 0.0)) return Bad("max_distance", "finite and > 0", p.max_distance);
  if (!(p.step_length > 0.0)) return Bad("step_length", "finite and > 0", p.step_length);
  if (!(p.turn_angle > 0.0)) return Bad("turn_angle", "finite and > 0", p.turn_angle);
  if (!(p.sensor_noise >= 0.0)) return Bad("sensor_noise", "finite and >= 0", p.sensor_noise);
  return std::nullopt;
}

ToyRoom::ToyRoom(const ToyRoomParams& params) : params_(params) {
  AssertValid(Invalid(params_), "toy_room");
  spec_ = MakeSpec(params_);
  Reset(0);
}

void ToyRoom::Reset(std::uint64_t seed) {
  rng_ = Rng(seed, 1);
  true_distance_ = rng_.Uniform(0.0, params_.max_distance);
  distance_ = Sense(true_distance_);
}

float ToyRoom::Sense(double true_distance) {
  // One normal draw per step whatever the noise level, so the stream of draws
  // has the same shape for every setting.
  const double noisy = true_distance + params_.sensor_noise * rng_.Normal();
  return static_cast<float>(std::clamp(noisy, 0.0, params_.max_distance));
}

int ToyRoom::Zone(double f) const {
  const double u = params_.unlearnable_share;
  if (f < u) return 0;
  // u + (1 - u)/2 written as (1 + u)/2: one rounding instead of three, so the
  // default border is the double nearest 2/3.
  if (f < (1.0 + u) / 2.0) return 1;
  return 2;
}

void ToyRoom::Act(std::span<const float> m) {
  spec_.CheckAction(m);  // throws before any state changes
  const double l = m[0];
  const double r = m[1];
  double next = 0.0;
  switch (Zone(m[2])) {
    case 0:  // f1: the toy moves at random, whatever the robot does.
      next = rng_.Uniform(0.0, params_.max_distance);
      break;
    case 1: {  // f2: the toy stays still; the robot drives one arc.
      const double v = (l + r) / 2.0 * params_.step_length;
      const double w = (r - l) / 2.0 * params_.turn_angle;
      next = std::clamp(ArcDistance(v, w, true_distance_), 0.0, params_.max_distance);
      break;
    }
    default:  // f3: the toy jumps into the robot.
      next = 0.0;
      break;
  }
  true_distance_ = next;
  distance_ = Sense(true_distance_);
}

void ToyRoom::Label(std::span<const float> m, std::span<const float> s_next,
                    std::span<int> out) const {
  spec_.CheckAction(m);
  spec_.CheckSensors(s_next);
  if (out.size() != 1) {
    throw std::invalid_argument("toy_room labels: out has " + std::to_string(out.size()) +
                                " slots, expected 1 ('zone')");
  }
  out[0] = Zone(m[2]);
}

}  // namespace iac
