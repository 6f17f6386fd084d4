// The toy room of paper §6: a two-wheeled robot that emits a sound, and a toy
// whose behaviour depends on the sound's frequency. Our own simulator with the
// three properties the paper names; docs/worlds.md gives the equations.
#pragma once

#include <optional>

#include "common/iac/params.h"
#include "common/iac/rng.h"
#include "common/worlds/world.h"

namespace iac {

// The world's constants, fixed from the paper's description before any policy
// was compared (docs/worlds.md says why each value was chosen).
struct ToyRoomParams {
  // Share of the frequency range [0, 1] where the toy moves at random (f1);
  // the rest is split equally between f2 (toy still) and f3 (toy jumps).
  double unlearnable_share = 1.0 / 3.0;
  // Largest distance the sensor reports; distances are clamped to [0, this].
  double max_distance = 1.0;
  // Distance covered in one step when both wheels turn at speed 1.
  double step_length = 0.25;
  // Heading change in one step, in radians, when r - l = 2.
  double turn_angle = 1.5707963267948966;
  // Standard deviation of the distance sensor's Gaussian noise.
  double sensor_noise = 0.01;
};

// The first constant of `p` out of range (docs/configuration.md), or nothing.
std::optional<ParamError> Invalid(const ToyRoomParams& p);

class ToyRoom final : public World {
 public:
  // `params` must be valid (Invalid(params) empty), else the process aborts.
  explicit ToyRoom(const ToyRoomParams& params = {});

  const WorldSpec& spec() const override { return spec_; }
  void Reset(std::uint64_t seed) override;
  std::span<const float> sensors() const override { return {&distance_, 1}; }
  void Act(std::span<const float> m) override;
  std::vector<std::string> LabelNames() const override { return {"zone"}; }
  void Label(std::span<const float> m, std::span<const float> s_next,
             std::span<int> out) const override;

  // Sound zone of frequency f: 0 for f1, 1 for f2, 2 for f3.
  int Zone(double f) const;
  const ToyRoomParams& params() const { return params_; }

 private:
  // Draws the sensor noise and returns clamp(true + noise, 0, max) as float.
  float Sense(double true_distance);

  ToyRoomParams params_;
  WorldSpec spec_;
  Rng rng_;
  float distance_ = 0.0f;  // the sensed distance S(t)
  double true_distance_ = 0.0;
};

}  // namespace iac
