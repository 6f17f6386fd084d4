// The door room: a world with memory (issue 13). A robot acts either in a
// hall, where a lever opens a door, or in a room behind that door, whose
// light it can learn to predict only while the door is open. The door stays
// as the last hall action left it, so the room's progress is reachable only
// after an action elsewhere. Our own world; docs/worlds.md gives its rules
// and why each constant was chosen.
#pragma once

#include <array>
#include <optional>

#include "common/iac/params.h"
#include "common/worlds/world.h"

namespace iac {

// The world's constants, fixed before any policy was compared on it
// (docs/worlds.md).
struct DoorRoomParams {
  // An action whose `place` is below this acts in the hall, else in the room.
  double hall_share = 0.5;
  // A hall action with `x` in [lever_lo, lever_hi) pulls the lever: the
  // door opens. Any other hall action lets the lever go: the door closes.
  double lever_lo = 0.7, lever_hi = 0.8;
  // The room's light while the door is open:
  // 0.5 + light_amplitude · sin(2π · light_cycles · x) · sin(2π · light_cycles · y).
  double light_amplitude = 0.4;
  double light_cycles = 1.0;
};

// The first constant of `p` out of range (docs/configuration.md), or nothing.
std::optional<ParamError> Invalid(const DoorRoomParams& p);

class DoorRoom final : public World {
 public:
  enum Area { kHall = 0, kRoom = 1 };

  // `params` must be valid (Invalid(params) empty), else the process aborts.
  explicit DoorRoom(const DoorRoomParams& params = {});

  const WorldSpec& spec() const override { return spec_; }
  // The door closed, the light 0. The world draws no random number, so the
  // seed changes nothing.
  void Reset(std::uint64_t seed) override;
  std::span<const float> sensors() const override { return state_; }
  void Act(std::span<const float> m) override;
  // "area" (0 hall, 1 room), "door" (1 iff the door is open after the
  // action), "open_room" (1 iff a room action with the door open).
  std::vector<std::string> LabelNames() const override { return {"area", "door", "open_room"}; }
  void Label(std::span<const float> m, std::span<const float> s_next,
             std::span<int> out) const override;

  Area AreaOf(double place) const { return place < params_.hall_share ? kHall : kRoom; }
  bool Pulls(double x) const { return x >= params_.lever_lo && x < params_.lever_hi; }
  // The room's light with the door open, at (x, y).
  double Light(double x, double y) const;
  const DoorRoomParams& params() const { return params_; }

 private:
  DoorRoomParams params_;
  WorldSpec spec_;
  std::array<float, 2> state_{};  // (door, light)
};

}  // namespace iac
