// The door room. docs/worlds.md gives the rules and says why each constant
// was chosen.
#include "common/worlds/door_room.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace iac {
namespace {

ParamError Bad(const char* field, const char* rule, double value) {
  return {field, std::string("must be ") + rule + " (got " + FormatParam(value) + ")"};
}

// The first constant that is not finite. It binds every field, so that a new
// field breaks the build here until it is checked.
std::optional<ParamError> NonFiniteParam(const DoorRoomParams& p) {
  const auto& [h, lo, hi, a, c] = p;
  for (const auto& [field, v] :
       {std::pair{"hall_share", h}, std::pair{"lever_lo", lo}, std::pair{"lever_hi", hi},
        std::pair{"light_amplitude", a}, std::pair{"light_cycles", c}}) {
    if (auto e = NonFinite(field, v)) return e;
  }
  return std::nullopt;
}

WorldSpec MakeSpec() {
  WorldSpec s;
  s.name = "door_room";
  s.motors = {{"place", 0.0, 1.0}, {"x", 0.0, 1.0}, {"y", 0.0, 1.0}};
  s.sensors = {{"door", 0.0, 1.0}, {"light", 0.0, 1.0}};
  s.Validate();
  return s;
}

}  // namespace

std::optional<ParamError> Invalid(const DoorRoomParams& p) {
  if (auto e = NonFiniteParam(p)) return e;
  if (!(p.hall_share > 0.0 && p.hall_share < 1.0)) {
    return Bad("hall_share", "in (0, 1)", p.hall_share);
  }
  if (!(p.lever_lo >= 0.0 && p.lever_lo < 1.0)) return Bad("lever_lo", "in [0, 1)", p.lever_lo);
  if (!(p.lever_hi > p.lever_lo && p.lever_hi <= 1.0)) {
    return Bad("lever_hi", "in (lever_lo, 1]", p.lever_hi);
  }
  if (!(p.light_amplitude >= 0.0 && p.light_amplitude <= 0.5)) {
    return Bad("light_amplitude", "in [0, 0.5]", p.light_amplitude);
  }
  if (!(p.light_cycles > 0.0)) return Bad("light_cycles", "finite and > 0", p.light_cycles);
  return std::nullopt;
}

DoorRoom::DoorRoom(const DoorRoomParams& params) : params_(params) {
  AssertValid(Invalid(params_), "door_room");
  spec_ = MakeSpec();
  Reset(0);
}

void DoorRoom::Reset(std::uint64_t /*seed*/) { state_ = {0.0f, 0.0f}; }

double DoorRoom::Light(double x, double y) const {
  const double w = 2.0 * std::numbers::pi * params_.light_cycles;
  return 0.5 + params_.light_amplitude * std::sin(w * x) * std::sin(w * y);
}

void DoorRoom::Act(std::span<const float> m) {
  spec_.CheckAction(m);  // throws before any state changes
  if (AreaOf(m[0]) == kHall) {
    state_ = {Pulls(m[1]) ? 1.0f : 0.0f, 0.0f};
    return;
  }
  const bool open = state_[0] == 1.0f;
  state_[1] = open ? static_cast<float>(Light(m[1], m[2])) : 0.0f;
}

void DoorRoom::Label(std::span<const float> m, std::span<const float> s_next,
                     std::span<int> out) const {
  spec_.CheckAction(m);
  spec_.CheckSensors(s_next);
  if (out.size() != 3) {
    throw std::invalid_argument("door_room labels: out has " + std::to_string(out.size()) +
                                " slots, expected 3 ('area', 'door', 'open_room')");
  }
  const int area = AreaOf(m[0]);
  const int door = s_next[0] == 1.0f ? 1 : 0;
  out[0] = area;
  out[1] = door;
  out[2] = area == kRoom && door == 1 ? 1 : 0;
}

}  // namespace iac
