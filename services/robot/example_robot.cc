// iac-robot-example: the program a robot's own computer runs to join an IAC
// stack on another host. Replace ExampleRobot's three hardware calls with the
// robot's drivers; everything else is the client library.
//
// This example's "hardware" is the toy room of paper §6 (a two-wheeled robot
// emitting a sound, a toy whose behaviour depends on the frequency), so a run
// through it equals the in-process run of the same seed.
#include <memory>

#include "common/worlds/toy_room.h"
#include "services/robot/robot_client.h"

namespace {

// A robot seen through the World interface: it declares its channels, reads
// its sensors and executes an action.
class ExampleRobot final : public iac::World {
 public:
  explicit ExampleRobot(const iac::ToyRoomParams& p) : hardware_(p) {}

  // The channels and ranges the robot declares to the stack (WorldSpec).
  const iac::WorldSpec& spec() const override { return hardware_.spec(); }
  // Homes the robot; the seed makes a simulated robot reproducible.
  void Reset(std::uint64_t seed) override { hardware_.Reset(seed); }
  // The latest sensor reading S(t).
  std::span<const float> sensors() const override { return hardware_.sensors(); }
  // Sends M(t) to the motors and waits until the action is over and S(t+1)
  // measured. Out-of-range commands are refused before they reach a motor.
  void Act(std::span<const float> m) override {
    hardware_.spec().CheckAction(m);
    hardware_.Act(m);
  }
  std::vector<std::string> LabelNames() const override { return hardware_.LabelNames(); }
  void Label(std::span<const float> m, std::span<const float> s_next,
             std::span<int> out) const override {
    hardware_.Label(m, s_next, out);
  }

 private:
  iac::ToyRoom hardware_;  // stands in for the robot's drivers
};

}  // namespace

int main(int argc, char** argv) {
  return iac::robot::ServeRobot(
      argc, argv,
      "iac-robot-example: serves a robot's sensors and motors to an IAC stack on another host\n"
      "(here a simulated two-wheeled robot in the toy room). Run it on the robot's computer\n"
      "with --dds-config pointing at deploy/cyclonedds-remote.xml.in filled in for its network.",
      [](const iac::Experiment& e) { return std::make_unique<ExampleRobot>(e.toy_room); });
}
