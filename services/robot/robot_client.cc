#include "services/robot/robot_client.h"

#include "common/dds/service.h"
#include "services/world_bridge/world_bridge.h"

namespace iac::robot {

int ServeRobot(int argc, char** argv, const std::string& description, const RobotFactory& make) {
  return dds::ServiceMain(argc, argv, "world_bridge", description, nullptr,
                          [&](const dds::ServiceOptions& o, const Experiment& e) {
                            return std::make_unique<svc::WorldBridge>(o, e, make(e));
                          });
}

}  // namespace iac::robot
