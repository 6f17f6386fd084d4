// The robot client library (remote robots, docs/architecture.md): what a
// robot's own computer links to serve its sensors and motors to an IAC stack
// running elsewhere. The robot implements iac::World (its WorldSpec, its
// sensor reading, and the execution of one action); ServeRobot runs it as the
// stack's world bridge: it declares the spec on the WorldSpec topic, publishes
// S(t) and the transitions it makes, and executes each MotorCommand.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "common/config/config.h"
#include "common/worlds/world.h"

namespace iac::robot {

// Builds the robot's World from the experiment config (for its seed, step
// count and any world parameters it reads).
using RobotFactory = std::function<std::unique_ptr<World>(const Experiment&)>;

// The whole of a robot program's main(): the same command line as every
// service (--config, --set, --domain, --run-id, --dds-config; `--help` lists
// them), then serves the robot until the run's last step or SIGINT/SIGTERM.
// On a robot the Cyclone config is the remote template filled in for its
// network (deploy/cyclonedds-remote.xml.in). Returns the exit code.
int ServeRobot(int argc, char** argv, const std::string& description, const RobotFactory& make);

}  // namespace iac::robot
