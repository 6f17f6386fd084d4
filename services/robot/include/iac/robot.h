// The robot SDK's one header (docs/robots.md): what a robot program includes
// to serve its sensors and motors to an IAC stack. Installed with the package
// `iac_robot` (find_package(iac_robot), target iac::robot; pkg-config
// iac_robot), it needs C++20 and nothing else at compile time.
//
// A robot implements iac::World (common/worlds/world.h): its WorldSpec (the
// motor and sensor channels with their ranges, common/iac/spec.h), its sensor
// reading and the execution of one action; iac::robot::ServeRobot
// (services/robot/robot_client.h) runs it as the stack's world bridge.
#pragma once

#include "common/config/config.h"
#include "common/iac/rng.h"
#include "common/iac/spec.h"
#include "common/worlds/world.h"
#include "services/robot/robot_client.h"
