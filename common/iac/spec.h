// The sensorimotor space a world declares (paper §4.2): motor and sensor
// channels with their ranges and names, and the motor primitives that can be
// switched off. The learner never hard-codes a dimension; it reads this.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace iac {

// One real-valued channel of M(t) or S(t), with its declared range.
struct Channel {
  std::string name;
  double lo = 0.0;
  double hi = 1.0;
  bool operator==(const Channel&) const = default;
};

// A motor primitive whose parameters all take `off_value` when it is not used
// (the playground's "-1 is a convention used for not using a motor primitive",
// §7.1).
struct Primitive {
  std::string name;
  std::vector<std::size_t> motor_dims;  // indices into WorldSpec::motors
  double off_value = -1.0;
  bool operator==(const Primitive&) const = default;
};

// Everything a learner or a selector needs to know about a world.
struct WorldSpec {
  std::string name;
  std::vector<Channel> motors;   // M(t)
  std::vector<Channel> sensors;  // S(t)
  // Optional motor primitives. When `exclusive_primitives` is true an action
  // uses at most one of them, chosen uniformly among {none, p1, ..., pk};
  // otherwise each is switched on with probability 1/2, independently.
  std::vector<Primitive> primitives;
  bool exclusive_primitives = true;

  std::size_t motor_dim() const { return motors.size(); }
  std::size_t sensor_dim() const { return sensors.size(); }
  // Dimension of SM(t) = (M(t), S(t)).
  std::size_t sm_dim() const { return motors.size() + sensors.size(); }

  // Range of dimension j of SM(t) (motors first, then sensors). Primitive
  // dimensions report the span including their off value.
  double sm_lo(std::size_t j) const;
  double sm_hi(std::size_t j) const;

  // Throws std::invalid_argument naming the field if the spec is inconsistent
  // (empty, lo >= hi, non-finite range, a primitive naming a missing motor).
  void Validate() const;

  // Throws std::invalid_argument naming the channel if `m` has the wrong size,
  // a NaN, a value outside its range, or a primitive half switched off.
  void CheckAction(std::span<const float> m) const;
  // Throws std::invalid_argument naming the channel if `s` has the wrong size,
  // a NaN or a value outside its declared range.
  void CheckSensors(std::span<const float> s) const;

  // Index of the primitive that owns motor `dim`, or -1.
  int PrimitiveOf(std::size_t dim) const;

  // Every field equal (ranges compared as doubles, exactly).
  bool operator==(const WorldSpec&) const = default;
};

class Rng;

// Draws actions uniformly within the declared motor ranges, with the
// primitives switched on or off as the spec says; built once per spec, since
// an IAC step samples K candidates.
class ActionSampler {
 public:
  explicit ActionSampler(const WorldSpec& spec);
  // Writes spec.motor_dim() values into `out`.
  void Sample(Rng& rng, std::span<float> out) const;

 private:
  std::vector<double> lo_, span_;
  std::vector<Primitive> primitives_;
  bool exclusive_ = true;
};

// One action from ActionSampler(spec) (convenient, not for hot loops).
void SampleAction(const WorldSpec& spec, Rng& rng, std::span<float> out);

}  // namespace iac
