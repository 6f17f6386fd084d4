// No silent hang (docs/architecture.md, "No silent hang"): which peers are
// heard on the ServiceStatus topic, and when a service that waits for one
// says so. Pure logic over time points, driven by dds::Service.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "common/dds/status.h"

namespace iac::dds {

using WatchClock = std::chrono::steady_clock;

// What a service waits for: the peer's role and a phrase naming the sample,
// e.g. {kAssessor, "the learning progress of step 412"}.
struct Awaited {
  Role peer;
  std::string what;
};

// The newest heartbeat heard of each role (any instance).
class PeerBoard {
 public:
  void Heard(Role role, std::int32_t pid, WatchClock::time_point at);
  // nullopt while `role` was heard within `gone_after`; otherwise a phrase:
  // "the assessor (pid 123) has sent no heartbeat for 2.4 s", or "no
  // assessor has been heard from".
  std::optional<std::string> Silence(Role role, WatchClock::time_point now,
                                     WatchClock::duration gone_after) const;

 private:
  struct Seen {
    std::int32_t pid = 0;
    WatchClock::time_point at;
  };
  std::map<Role, Seen> seen_;
};

// The change a service announces after a turn.
struct WaitChange {
  enum Kind { kNone, kStart, kUpdate, kEnd } kind = kNone;
  std::string message;  // kStart, kUpdate: what the service waits for; kEnd: how long it waited
  Role peer = Role::kTool;
};

// Decides when a wait is announced: once the service has been at one step
// for `patience` while waiting for a peer, or for `gone_after` if that peer
// is silent that long (a dead peer is named as soon as its silence shows).
class WaitWatch {
 public:
  WaitWatch(WatchClock::duration patience, WatchClock::duration gone_after)
      : patience_(patience), gone_after_(gone_after) {}

  // Called at every turn: the service is at `step` and waits for `a`
  // (nullopt: for nothing).
  WaitChange Update(std::uint64_t step, const std::optional<Awaited>& a, const PeerBoard& peers,
                    WatchClock::time_point now);
  bool waiting() const { return waiting_; }
  // Forgets the current wait (the service left the running states).
  void Reset() {
    since_.reset();
    waiting_ = false;
  }

 private:
  WatchClock::duration patience_, gone_after_;
  std::optional<WatchClock::time_point> since_;  // when the current step's wait began
  std::uint64_t step_ = 0;
  bool waiting_ = false;
  std::string announced_;  // the what and silence last announced
};

}  // namespace iac::dds
