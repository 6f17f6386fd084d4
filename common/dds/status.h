// The role and the state a service announces in ServiceStatus: enums in the
// IDL and here, text only at the edges (logs, JSON, the command line, reader
// tags). docs/topics.md describes the life cycle.
#pragma once

#include <optional>
#include <string_view>

#include "idl/iac.h"

namespace iac::dds {

// What a service does in the stack. kTool: a monitor or test program.
enum class Role {
  kWorldBridge = iac_msgs_WORLD_BRIDGE,
  kPredictor = iac_msgs_PREDICTOR,
  kAssessor = iac_msgs_ASSESSOR,
  kSelector = iac_msgs_SELECTOR,
  kRecorder = iac_msgs_RECORDER,
  kTool = iac_msgs_TOOL,
};

// A service's life cycle: kStarting until it can take part in the run,
// kReady, kRunning once the run has begun there, kDone once its part is
// complete; kStopping on a stop request, kFailed after an error. kWaiting:
// running, but waiting longer than --patience for a peer (back to kRunning
// when the peer delivers).
enum class State {
  kStarting = iac_msgs_STARTING,
  kReady = iac_msgs_READY,
  kRunning = iac_msgs_RUNNING,
  kDone = iac_msgs_DONE,
  kStopping = iac_msgs_STOPPING,
  kFailed = iac_msgs_FAILED,
  kWaiting = iac_msgs_WAITING,
};

// The lower-case names ("world_bridge", "running"); "unknown" for a value
// outside the enum (a newer peer's).
std::string_view ToString(Role role);
std::string_view ToString(State state);
// The inverse of ToString; nullopt for any other text.
std::optional<Role> RoleFromString(std::string_view text);
std::optional<State> StateFromString(std::string_view text);

inline iac_msgs_ServiceRole ToWire(Role role) { return static_cast<iac_msgs_ServiceRole>(role); }
inline iac_msgs_ServiceState ToWire(State state) {
  return static_cast<iac_msgs_ServiceState>(state);
}
inline Role RoleOf(const iac_msgs_ServiceStatus& m) { return static_cast<Role>(m.role); }
inline State StateOf(const iac_msgs_ServiceStatus& m) { return static_cast<State>(m.state); }

}  // namespace iac::dds
