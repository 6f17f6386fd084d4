// The playground of paper §7. docs/worlds.md gives the rules and says why each
// constant was chosen.
#include "common/worlds/playground.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace iac {
namespace {

// Motor indices of M(t) = (pan, tilt, bash strength, bash angle, crouch depth).
constexpr std::size_t kPan = 0, kTilt = 1, kStrength = 2, kAngle = 3, kDepth = 4;
constexpr std::size_t kMotors = 5;
constexpr float kOff = -1.0f;

[[noreturn]] void Fail(const std::string& what) { throw std::invalid_argument(what); }

// One constant and the range it must lie in.
struct Rule {
  const char* field;
  double value;
  enum { kUnit, kPositive, kTolerance } range;
};

std::optional<ParamError> Broken(const Rule& r) {
  if (auto e = NonFinite(r.field, r.value)) return e;
  const double v = r.value;
  const auto bad = [&](const char* rule) {
    return ParamError{r.field, std::string("must be ") + rule + " (got " + FormatParam(v) + ")"};
  };
  switch (r.range) {
    case Rule::kUnit:
      if (!(v >= 0.0 && v <= 1.0)) return bad("in [0, 1]");
      break;
    case Rule::kPositive:
      if (!(v > 0.0)) return bad("finite and > 0");
      break;
    case Rule::kTolerance:
      if (!(v >= 0.0)) return bad("finite and >= 0");
      break;
  }
  return std::nullopt;
}

// The objects' gaze discs must not overlap, so that a gaze sees one at most.
std::optional<ParamError> Overlapping(const PlaygroundParams& p) {
  const double gap = std::hypot(p.bitable_pan - p.bashable_pan, p.bitable_tilt - p.bashable_tilt);
  if (gap > 2.0 * p.gaze_radius) return std::nullopt;
  return ParamError{"gaze_radius", FormatParam(p.gaze_radius) +
                                       " makes the objects' gaze discs overlap: the objects are " +
                                       FormatParam(gap) +
                                       " apart, which must be more than 2 * gaze_radius (move "
                                       "bitable_pan/tilt or bashable_pan/tilt, or shrink "
                                       "gaze_radius)"};
}

WorldSpec MakeSpec() {
  WorldSpec s;
  s.name = "playground";
  s.motors = {{"pan", 0.0, 1.0},
              {"tilt", 0.0, 1.0},
              {"bash_strength", 0.0, 1.0},
              {"bash_angle", 0.0, 1.0},
              {"crouch_depth", 0.0, 1.0}};
  s.sensors = {{"object_seen", 0.0, 1.0}, {"bitten", 0.0, 1.0}, {"oscillation", 0.0, 1.0}};
  s.primitives = {{"bash", {kStrength, kAngle}, -1.0}, {"bite", {kDepth}, -1.0}};
  s.exclusive_primitives = true;
  s.Validate();
  return s;
}

void CheckSize(std::span<const float> m, const char* who) {
  if (m.size() != kMotors) {
    Fail(std::string(who) + ": action has " + std::to_string(m.size()) +
         " values, world 'playground' declares 5 motors");
  }
}

}  // namespace

std::optional<ParamError> Invalid(const PlaygroundParams& p) {
  const Rule rules[] = {
      {"bitable_pan", p.bitable_pan, Rule::kUnit},
      {"bitable_tilt", p.bitable_tilt, Rule::kUnit},
      {"bashable_pan", p.bashable_pan, Rule::kUnit},
      {"bashable_tilt", p.bashable_tilt, Rule::kUnit},
      {"gaze_radius", p.gaze_radius, Rule::kPositive},
      {"bite_depth", p.bite_depth, Rule::kUnit},
      {"bite_tolerance", p.bite_tolerance, Rule::kTolerance},
      {"bash_angle", p.bash_angle, Rule::kUnit},
      {"bash_tolerance", p.bash_tolerance, Rule::kTolerance},
      {"bash_min_strength", p.bash_min_strength, Rule::kUnit},
      {"spontaneous_oscillation", p.spontaneous_oscillation, Rule::kUnit},
  };
  for (const Rule& r : rules) {
    if (auto e = Broken(r)) return e;
  }
  return Overlapping(p);
}

Playground::Playground(const PlaygroundParams& params) : params_(params) {
  AssertValid(Invalid(params_), "playground");
  spec_ = MakeSpec();
  Reset(0);
}

void Playground::Reset(std::uint64_t seed) {
  rng_ = Rng(seed, 1);
  state_.assign(3, 0.0f);
}

Playground::Kind Playground::KindOf(std::span<const float> m) {
  CheckSize(m, "Playground::KindOf");
  if (m[kDepth] != kOff) return kBite;
  if (m[kStrength] != kOff || m[kAngle] != kOff) return kBash;
  return kLook;
}

Playground::Gaze Playground::GazeOf(std::span<const float> m) const {
  CheckSize(m, "Playground::GazeOf");
  const double pan = m[kPan];
  const double tilt = m[kTilt];
  const double to_bitable = std::hypot(pan - params_.bitable_pan, tilt - params_.bitable_tilt);
  const double to_bashable = std::hypot(pan - params_.bashable_pan, tilt - params_.bashable_tilt);
  // The discs do not overlap (checked at construction), so at most one holds.
  if (to_bitable <= params_.gaze_radius && to_bitable <= to_bashable) return kBitable;
  if (to_bashable <= params_.gaze_radius) return kBashable;
  return kNoObject;
}

void Playground::CheckMove(std::span<const float> m) const {
  spec_.CheckAction(m);
  // The spec declares its primitives exclusive; CheckAction does not enforce
  // that, so an action that both bites and bashes is refused here.
  if (m[kDepth] != kOff && m[kStrength] != kOff) {
    Fail(
        "action uses primitives 'bash' and 'bite' together; world 'playground' declares them "
        "exclusive (set bash_strength and bash_angle, or crouch_depth, to -1)");
  }
}

bool Playground::BiteSucceeds(std::span<const float> m) const {
  return KindOf(m) == kBite && GazeOf(m) == kBitable &&
         std::fabs(static_cast<double>(m[kDepth]) - params_.bite_depth) <= params_.bite_tolerance;
}

bool Playground::BashSucceeds(std::span<const float> m) const {
  return KindOf(m) == kBash && GazeOf(m) == kBashable &&
         std::fabs(static_cast<double>(m[kAngle]) - params_.bash_angle) <= params_.bash_tolerance &&
         static_cast<double>(m[kStrength]) >= params_.bash_min_strength;
}

void Playground::Act(std::span<const float> m) {
  CheckMove(m);  // throws before any state changes
  // Drawn on every step, whatever the action, so the spontaneous events form
  // one stream that the learner's choices cannot shift.
  const bool spontaneous = rng_.Bernoulli(params_.spontaneous_oscillation);
  state_[0] = GazeOf(m) != kNoObject ? 1.0f : 0.0f;
  state_[1] = BiteSucceeds(m) ? 1.0f : 0.0f;
  state_[2] = (BashSucceeds(m) || spontaneous) ? 1.0f : 0.0f;
}

void Playground::Label(std::span<const float> m, std::span<const float> s_next,
                       std::span<int> out) const {
  CheckMove(m);
  spec_.CheckSensors(s_next);
  if (out.size() != 4) {
    Fail("playground labels: out has " + std::to_string(out.size()) +
         " slots, expected 4 ('kind', 'gaze', 'bite', 'bash')");
  }
  out[0] = KindOf(m);
  out[1] = GazeOf(m);
  // Bi is a deterministic function of the action, so this equals s_next's Bi.
  out[2] = BiteSucceeds(m) ? 1 : 0;
  // Only an oscillation the bash caused; a spontaneous one does not count.
  out[3] = BashSucceeds(m) ? 1 : 0;
}

}  // namespace iac
