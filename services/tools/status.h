// iac-tool status: each service's latest ServiceStatus, read from the live
// stack for a short time, one line each or JSON; optionally waits until the
// services named are in one of the states named (docs/tools.md, "status").
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <iosfwd>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/dds/status.h"
#include "services/tools/tools.h"

namespace iac::tools {

// One service's latest status.
struct StatusRow {
  std::string service;  // instance name (the topic's key)
  dds::Role role = dds::Role::kTool;
  dds::State state = dds::State::kStarting;
  std::string run_id;
  std::uint64_t step = 0;
  std::uint64_t heartbeat = 0;
  std::int32_t pid = 0;
  std::string message;
};

// The latest status of each service heard from, by instance name.
class StatusBoard {
 public:
  // Keeps statuses of run `run_id` only (empty: of every run).
  explicit StatusBoard(std::string run_id) : run_id_(std::move(run_id)) {}

  // Takes a sample: it replaces what the board held for its service (the
  // latest received wins, so a restarted service's first heartbeat counts).
  void Add(const iac_msgs_ServiceStatus& m);
  // Whether every service in `names` has been heard from; with no names,
  // whether any has.
  bool Heard(const std::vector<std::string>& names) const;
  // Whether every service in `names` (no names: every one heard, at least
  // one) reports one of `states`.
  bool AllIn(const std::vector<std::string>& names, const std::vector<dds::State>& states) const;
  // The services in `names` not heard from, in their order.
  std::vector<std::string> Missing(const std::vector<std::string>& names) const;

  // One line a service, sorted by name: SERVICE ROLE STATE STEP PID MESSAGE,
  // white-space separated (the message last, "-" when empty), after a header.
  std::string Text() const;
  // {"services": [{"service", "role", "run_id", "state", "step", "heartbeat",
  // "pid", "message"}, ...]}, sorted by name.
  nlohmann::json Json() const;
  const std::map<std::string, StatusRow>& rows() const { return rows_; }

 private:
  std::string run_id_;
  std::map<std::string, StatusRow> rows_;
};

struct StatusOptions {
  LiveOptions live;
  std::string run_id;                 // only this run's services (empty: all)
  std::vector<std::string> services;  // instance names expected
  std::vector<std::string> wait_for;  // states (text) to wait for
  double listen = 1.0;                // seconds to listen without --wait-for
  double timeout = 10.0;              // seconds to wait with --wait-for
  bool json = false;
};

// Parses a comma-separated list of state names; nullopt names the first bad
// one in `bad`.
std::optional<std::vector<dds::State>> ParseStates(const std::vector<std::string>& names,
                                                   std::string* bad);

// Listens on o.live.domain. Without wait_for: for o.listen seconds, or less
// once every service of o.services is heard from; exit code 1 if one of them
// is not. With wait_for: until every service of o.services (none named:
// every one heard, at least one) reports one of those states, exit 0, or
// o.timeout seconds, exit 1. Prints the board to `out` either way; 2 for a
// bad option.
int Status(const StatusOptions& o, std::ostream& out);

// Declares `iac-tool status` and its options on `app`; Run() runs it once
// the command line is parsed, if it was the subcommand given.
class StatusCommand {
 public:
  explicit StatusCommand(CLI::App& app);
  bool parsed() const { return cmd_->parsed(); }
  CLI::App* app() const { return cmd_; }
  int Run(std::ostream& out) const { return Status(o_, out); }

 private:
  CLI::App* cmd_;
  StatusOptions o_;
};

}  // namespace iac::tools
