// iac-world-bridge: serves a simulated world (toy room, playground, door room) to the
// IAC stack over DDS.
#include "common/dds/service.h"
#include "services/world_bridge/world_bridge.h"

int main(int argc, char** argv) {
  return iac::dds::ServiceMain(
      argc, argv, "world_bridge",
      "iac-world-bridge: hosts the configured world (toy room, playground or door room), "
      "publishes\n"
      "WorldSpec and SensorState, and executes one MotorCommand per step, publishing the\n"
      "Transition it made (lockstep; docs/architecture.md).",
      nullptr, [](const iac::dds::ServiceOptions& o, const iac::Experiment& e) {
        return std::make_unique<iac::svc::WorldBridge>(o, e);
      });
}
