// The environment a robot acts in: it declares its sensorimotor space and maps
// an action M(t) to the next sensor state S(t+1). The in-process runner and the
// world-bridge service drive the same objects.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/iac/spec.h"

namespace iac {

class World {
 public:
  virtual ~World() = default;

  // The declared channels, ranges and primitives; constant for the world's life.
  virtual const WorldSpec& spec() const = 0;

  // Puts the world in its initial state, seeded; the same seed gives the same
  // sequence of states for the same actions.
  virtual void Reset(std::uint64_t seed) = 0;

  // The current sensor state S(t), of size spec().sensor_dim().
  virtual std::span<const float> sensors() const = 0;

  // Executes `m` (size spec().motor_dim()) and advances to S(t+1), which
  // sensors() then returns. Throws std::invalid_argument naming the channel
  // when `m` has the wrong size, a NaN or a value out of range; the state is
  // then unchanged.
  virtual void Act(std::span<const float> m) = 0;

  // Names of the observer's labels of a step, for the measures of §6.4 and
  // §7.4 (the toy room: "zone"; the playground: "kind", "gaze", "bite",
  // "bash"). The learner never sees them.
  virtual std::vector<std::string> LabelNames() const = 0;
  // Writes one integer per label name for the step that executed `m` and
  // observed `s_next` (for example the sound zone 0, 1, 2 for f1, f2, f3).
  virtual void Label(std::span<const float> m, std::span<const float> s_next,
                     std::span<int> out) const = 0;
};

}  // namespace iac
