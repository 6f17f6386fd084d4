#include "common/dds/watch.h"

#include <cstdio>

namespace iac::dds {
namespace {

std::string Seconds(WatchClock::duration d) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", std::chrono::duration<double>(d).count());
  return buf;
}

std::string Name(Role r) {
  std::string s(ToString(r));
  for (char& c : s) c = c == '_' ? ' ' : c;
  return s;
}

}  // namespace

void PeerBoard::Heard(Role role, std::int32_t pid, WatchClock::time_point at) {
  Seen& s = seen_[role];
  if (at >= s.at) s = Seen{pid, at};
}

std::optional<std::string> PeerBoard::Silence(Role role, WatchClock::time_point now,
                                              WatchClock::duration gone_after) const {
  const auto it = seen_.find(role);
  if (it == seen_.end()) return "no " + Name(role) + " has been heard from";
  if (now - it->second.at < gone_after) return std::nullopt;
  return "the " + Name(role) + " (pid " + std::to_string(it->second.pid) +
         ") has sent no heartbeat for " + Seconds(now - it->second.at) + " s";
}

WaitChange WaitWatch::Update(std::uint64_t step, const std::optional<Awaited>& a,
                             const PeerBoard& peers, WatchClock::time_point now) {
  WaitChange c;
  if (!a || !since_ || step != step_) {
    if (waiting_) {
      c.kind = WaitChange::kEnd;
      c.message = "waited " + Seconds(now - *since_) + " s at step " + std::to_string(step_);
    }
    waiting_ = false;
    announced_.clear();
    since_ = a ? std::optional(now) : std::nullopt;
    step_ = step;
    return c;
  }
  const WatchClock::duration waited = now - *since_;
  const std::optional<std::string> silence = peers.Silence(a->peer, now, gone_after_);
  if (waited < patience_ && !(silence && waited >= gone_after_)) return c;
  const std::string key = a->what + (silence ? " | silent" : "");
  if (waiting_ && key == announced_) return c;
  c.kind = waiting_ ? WaitChange::kUpdate : WaitChange::kStart;
  c.peer = a->peer;
  c.message = "waiting " + Seconds(waited) + " s for the " + Name(a->peer) + ": " + a->what +
              " (step " + std::to_string(step) + ")" + (silence ? "; " + *silence : "");
  waiting_ = true;
  announced_ = key;
  return c;
}

}  // namespace iac::dds
