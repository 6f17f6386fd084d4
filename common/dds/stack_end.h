// When a run's stack is done, from the heartbeats of its services: what the
// recorder and the Foxglove bridge wait for before they finish.
#pragma once

#include <chrono>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/dds/status.h"

namespace iac::dds {

class StackEnd {
 public:
  using Clock = std::chrono::steady_clock;
  // An instance silent for `gone` counts as gone (a dead replica does not
  // hold up the end of the run).
  explicit StackEnd(Clock::duration gone) : gone_(gone) {}
  // A ServiceStatus sample as it came (CDR), heard at `at`; one of another
  // run is ignored, an undecodable one logged.
  void Note(std::span<const std::uint8_t> bytes, const std::string& run_id, Clock::time_point at);
  // Every role of `stack` (but `except`) has an instance done, and each
  // other instance of it is done or has gone silent.
  bool Done(const std::vector<Role>& stack, Clock::time_point now,
            std::optional<Role> except = std::nullopt) const;

 private:
  struct Heartbeat {
    Role role;
    State state;
    Clock::time_point at;
  };
  Clock::duration gone_;
  std::map<std::string, Heartbeat> services_;  // by instance name
};

}  // namespace iac::dds
