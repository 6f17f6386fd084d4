#include "services/tools/status.h"

#include <algorithm>
#include <chrono>
#include <iostream>
#include <sstream>

#include "common/cli/cli.h"
#include "common/dds/convert.h"
#include "common/dds/service.h"
#include "common/dds/topics.h"

namespace iac::tools {
namespace {

using Clock = std::chrono::steady_clock;

Clock::duration Seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

// Whether the board is complete for the options: the services are in the
// states waited for, or (no wait) every service named was heard from.
bool Complete(const StatusBoard& board, const StatusOptions& o,
              const std::vector<dds::State>& states) {
  if (!states.empty()) return board.AllIn(o.services, states);
  return !o.services.empty() && board.Heard(o.services);
}

// Reads ServiceStatus into `board` until Complete() or `deadline`.
void Listen(const StatusOptions& o, const std::vector<dds::State>& states, StatusBoard& board,
            Clock::time_point deadline) {
  dds::ConfigureCyclone(o.live.dds_config.empty() ? dds::DefaultDdsConfig() : o.live.dds_config,
                        !o.live.dds_config.empty());
  dds::Participant p(static_cast<dds_domainid_t>(o.live.domain));
  auto topic = dds::MakeTopic<iac_msgs_ServiceStatus>(p);
  auto reader = dds::MakeReader(p, topic, "");
  dds::WaitSet ws(p);
  ws.Attach(reader.condition(), 1);
  for (;;) {
    reader.TakeAll(
        [&](const iac_msgs_ServiceStatus& m, const dds_sample_info_t&) { board.Add(m); });
    const auto now = Clock::now();
    if (Complete(board, o, states) || now >= deadline) return;
    ws.Wait(std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - now).count());
  }
}

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// The services of `names` (every one on the board when none) not in `states`.
std::vector<std::string> NotIn(const StatusBoard& board, const std::vector<std::string>& names,
                               const std::vector<dds::State>& states) {
  std::vector<std::string> out;
  for (const auto& [name, row] : board.rows()) {
    const bool named = names.empty() || std::count(names.begin(), names.end(), name) > 0;
    if (named && std::count(states.begin(), states.end(), row.state) == 0) {
      out.push_back(name + " (" + std::string(dds::ToString(row.state)) + ")");
    }
  }
  return out;
}

}  // namespace

void StatusBoard::Add(const iac_msgs_ServiceStatus& m) {
  if (!run_id_.empty() && dds::View(m.run_id) != run_id_) return;
  StatusRow r;
  r.service = dds::View(m.service);
  r.role = dds::RoleOf(m);
  r.state = dds::StateOf(m);
  r.run_id = dds::View(m.run_id);
  r.step = m.step;
  r.heartbeat = m.heartbeat;
  r.pid = m.pid;
  r.message = dds::View(m.message);
  rows_[r.service] = std::move(r);
}

bool StatusBoard::Heard(const std::vector<std::string>& names) const {
  if (names.empty()) return !rows_.empty();
  return Missing(names).empty();
}

bool StatusBoard::AllIn(const std::vector<std::string>& names,
                        const std::vector<dds::State>& states) const {
  if (!Heard(names)) return false;
  for (const auto& [name, row] : rows_) {
    const bool named = names.empty() || std::count(names.begin(), names.end(), name) > 0;
    if (named && std::count(states.begin(), states.end(), row.state) == 0) return false;
  }
  return true;
}

std::vector<std::string> StatusBoard::Missing(const std::vector<std::string>& names) const {
  std::vector<std::string> out;
  for (const std::string& n : names) {
    if (!rows_.count(n)) out.push_back(n);
  }
  return out;
}

std::string StatusBoard::Text() const {
  std::ostringstream s;
  char line[160];
  std::snprintf(line, sizeof line, "%-16s %-13s %-9s %10s %8s %s\n", "SERVICE", "ROLE", "STATE",
                "STEP", "PID", "MESSAGE");
  s << line;
  for (const auto& [name, r] : rows_) {
    std::snprintf(line, sizeof line, "%-16s %-13s %-9s %10llu %8d ", name.c_str(),
                  std::string(dds::ToString(r.role)).c_str(),
                  std::string(dds::ToString(r.state)).c_str(),
                  static_cast<unsigned long long>(r.step), r.pid);
    s << line << (r.message.empty() ? "-" : r.message) << "\n";
  }
  return s.str();
}

nlohmann::json StatusBoard::Json() const {
  nlohmann::json services = nlohmann::json::array();
  for (const auto& [name, r] : rows_) {
    services.push_back({{"service", name},
                        {"role", dds::ToString(r.role)},
                        {"run_id", r.run_id},
                        {"state", dds::ToString(r.state)},
                        {"step", r.step},
                        {"heartbeat", r.heartbeat},
                        {"pid", r.pid},
                        {"message", r.message}});
  }
  return {{"services", services}};
}

std::optional<std::vector<dds::State>> ParseStates(const std::vector<std::string>& names,
                                                   std::string* bad) {
  std::vector<dds::State> states;
  for (const std::string& n : names) {
    const std::optional<dds::State> s = dds::StateFromString(n);
    if (!s) {
      if (bad) *bad = n;
      return std::nullopt;
    }
    states.push_back(*s);
  }
  return states;
}

int Status(const StatusOptions& o, std::ostream& out) {
  std::string bad;
  const auto states = ParseStates(o.wait_for, &bad);
  if (!states) {
    std::cerr << "iac-tool: error: --wait-for: unknown state '" << bad
              << "' (starting, ready, running, done, stopping, failed)\n";
    return cli::kUsage;
  }
  const bool waiting = !states->empty();
  const double seconds = waiting ? o.timeout : o.listen;
  if (!(seconds >= 0)) {
    std::cerr << "iac-tool: error: " << (waiting ? "--timeout" : "--listen")
              << " must be at least 0\n";
    return cli::kUsage;
  }
  StatusBoard board(o.run_id);
  Listen(o, *states, board, Clock::now() + Seconds(seconds));
  if (o.json) {
    out << board.Json().dump() << "\n";
  } else {
    out << board.Text();
  }
  out.flush();
  const std::vector<std::string> missing = board.Missing(o.services);
  if (!missing.empty()) std::cerr << "iac-tool: not heard from: " << Join(missing) << "\n";
  if (waiting && !board.AllIn(o.services, *states)) {
    const std::vector<std::string> other = NotIn(board, o.services, *states);
    if (!other.empty())
      std::cerr << "iac-tool: not in the state waited for: " << Join(other) << "\n";
    if (board.rows().empty() && o.services.empty()) std::cerr << "iac-tool: no service heard\n";
    return cli::kFailure;
  }
  return missing.empty() ? cli::kOk : cli::kFailure;
}

StatusCommand::StatusCommand(CLI::App& app)
    : cmd_(app.add_subcommand("status",
                              "each service's role, state and step, from the live stack")) {
  AddLiveOptions(cmd_, o_.live);
  cmd_->add_option("--run-id", o_.run_id, "only the services of this run");
  cmd_->add_option("--service", o_.services,
                   "instance names expected (e.g. world_bridge); without --wait-for, stop "
                   "listening once all are heard; exit 1 if one is not")
      ->delimiter(',');
  cmd_->add_option("--wait-for", o_.wait_for,
                   "states (e.g. ready,running,done): listen until every --service (none: every "
                   "service heard) is in one of them; exit 1 at --timeout")
      ->delimiter(',');
  cmd_->add_option("--listen", o_.listen, "seconds to listen without --wait-for")
      ->capture_default_str();
  cmd_->add_option("--timeout", o_.timeout, "seconds to wait with --wait-for")
      ->capture_default_str();
  cmd_->add_flag("--json", o_.json, "as one JSON object");
}

}  // namespace iac::tools
