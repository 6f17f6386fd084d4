// The playground of paper §7: a robot that can look, bite and bash, with a
// bitable and a bashable object at fixed head directions. Memoryless between
// actions (§7.3). Our own simulator; docs/worlds.md gives the rules.
#pragma once

#include <optional>

#include "common/iac/params.h"
#include "common/iac/rng.h"
#include "common/worlds/world.h"

namespace iac {

// The world's constants, fixed from the paper's description before any policy
// was compared (docs/worlds.md says why each value was chosen).
struct PlaygroundParams {
  // Head direction (pan, tilt) of each object, in [0, 1]^2.
  double bitable_pan = 0.25, bitable_tilt = 0.3;
  double bashable_pan = 0.75, bashable_tilt = 0.3;
  // An object is seen when the gaze is within this distance of it.
  double gaze_radius = 0.15;
  // A bite succeeds when looking at the bitable object with the crouch depth
  // within `bite_tolerance` of `bite_depth`.
  double bite_depth = 0.6, bite_tolerance = 0.15;
  // A bash is seen oscillating when looking at the bashable object with the
  // angle within `bash_tolerance` of `bash_angle` and the strength at least
  // `bash_min_strength`.
  double bash_angle = 0.4, bash_tolerance = 0.15, bash_min_strength = 0.5;
  // Probability per step that the oscillation sensor fires by itself (people
  // walking by).
  double spontaneous_oscillation = 0.02;
};

// The first constant of `p` out of range (docs/configuration.md), or nothing;
// the last check is that the objects' gaze discs do not overlap.
std::optional<ParamError> Invalid(const PlaygroundParams& p);

class Playground final : public World {
 public:
  enum Kind { kLook = 0, kBite = 1, kBash = 2 };
  enum Gaze { kNoObject = 0, kBitable = 1, kBashable = 2 };

  // `params` must be valid (Invalid(params) empty), else the process aborts.
  explicit Playground(const PlaygroundParams& params = {});

  const WorldSpec& spec() const override { return spec_; }
  void Reset(std::uint64_t seed) override;
  std::span<const float> sensors() const override { return state_; }
  void Act(std::span<const float> m) override;
  std::vector<std::string> LabelNames() const override { return {"kind", "gaze", "bite", "bash"}; }
  void Label(std::span<const float> m, std::span<const float> s_next,
             std::span<int> out) const override;

  // The kind of action `m` is (look, bite or bash) and where it looks.
  static Kind KindOf(std::span<const float> m);
  Gaze GazeOf(std::span<const float> m) const;
  const PlaygroundParams& params() const { return params_; }

 private:
  // spec().CheckAction plus the exclusivity of the primitives.
  void CheckMove(std::span<const float> m) const;
  // The deterministic rules for Bi and for a bash-caused Os.
  bool BiteSucceeds(std::span<const float> m) const;
  bool BashSucceeds(std::span<const float> m) const;

  PlaygroundParams params_;
  WorldSpec spec_;
  Rng rng_;
  std::vector<float> state_;  // (object seen, something bitten, oscillation)
};

}  // namespace iac
