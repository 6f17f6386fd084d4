#include "services/predictor/membership.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>

namespace iac::svc {

using Kind = dds::MembershipMsg::Kind;

namespace {
const char* Verb(MemberChange::Kind k) { return k == MemberChange::Kind::kJoin ? "join" : "leave"; }
}  // namespace

MembershipAgent::MembershipAgent(Shard& shard, std::uint32_t self, std::uint32_t initial,
                                 bool joins, Clock::time_point now)
    : shard_(shard), self_(self), initial_(initial), joins_(joins), start_(now) {}

Owners MembershipAgent::Members(std::uint32_t before_epoch) const {
  Owners m;
  for (std::uint32_t i = 1; i <= initial_; ++i) m.push_back(i);
  for (const auto& [epoch, c] : decided_) {
    if (epoch >= before_epoch) break;
    if (c.kind == MemberChange::Kind::kJoin) {
      m.insert(std::upper_bound(m.begin(), m.end(), c.index), c.index);
    } else {
      m.erase(std::remove(m.begin(), m.end(), c.index), m.end());
    }
  }
  return m;
}

void MembershipAgent::Decide(const MemberChange& c) {
  if (decided_.count(c.epoch)) return;
  decided_.emplace(c.epoch, c);
  shard_.AddChange(c);
  spdlog::info("predictor {} {}s before step {} (change {})", c.index, Verb(c.kind), c.step,
               c.epoch);
  if (mine_ && mine_->msg.epoch == c.epoch && c.index != self_) {
    spdlog::info("change {} went to predictor {}: asking again as change {}", c.epoch, c.index,
                 NextEpoch());
    if (mine_->msg.change == MemberChange::Kind::kLeave) leave_asked_ = true;
    mine_.reset();  // asked again by the next Poll
  }
}

void MembershipAgent::Take(const Msg& m) {
  switch (m.kind) {
    case Kind::kDecision:
      Decide(m.Change());
      break;
    case Kind::kJoinRequest:
    case Kind::kLeaveRequest:
      asks_[m.epoch].push_back(m);
      break;
    case Kind::kAnswer:
      if (mine_ && mine_->msg.epoch == m.epoch && m.subject == self_) {
        mine_->answers[m.sender] = m.step;
      }
      break;
    case Kind::kSplitsBefore:
      if (m.subject == self_) shard_.AddSplitsBefore(m.step, m.splits);
      break;
    case Kind::kWithdrawn: {
      auto& asks = asks_[m.epoch];
      asks.erase(std::remove_if(asks.begin(), asks.end(),
                                [&](const Msg& a) { return a.subject == m.subject; }),
                 asks.end());
      if (answered_.erase(m.epoch) && !decided_.count(m.epoch)) shard_.Resume();
      break;
    }
  }
}

void MembershipAgent::Ask(MemberChange::Kind change, std::uint64_t step, Clock::time_point now,
                          std::vector<Msg>& out) {
  Msg m;
  m.kind = change == MemberChange::Kind::kJoin ? Kind::kJoinRequest : Kind::kLeaveRequest;
  m.epoch = NextEpoch();
  m.change = change;
  m.subject = m.sender = self_;
  m.step = step;
  mine_ = Request{m, now, {}};
  answered_.insert(m.epoch);  // it answers no other request of its epoch
  spdlog::info("asking to {} from step {} (change {}; members {})", Verb(change), step, m.epoch,
               Text(Members(m.epoch)));
  out.push_back(m);
}

void MembershipAgent::Answer(std::vector<Msg>& out) {
  const std::uint32_t e = NextEpoch();
  const auto asks = asks_.find(e);
  if (!shard_.joined() || answered_.count(e) || asks == asks_.end() || asks->second.empty()) return;
  const Msg& a = asks->second.front();  // the first request of its epoch heard
  Msg m = a;
  m.kind = Kind::kAnswer;
  m.sender = self_;
  m.step = shard_.Pause();
  answered_.insert(e);
  spdlog::info("pausing before step {} for predictor {}'s request to {} (change {})", m.step,
               a.subject, Verb(a.change), e);
  out.push_back(m);
}

Owners MembershipAgent::Missing() const {
  Owners missing;
  for (std::uint32_t i : Members(mine_->msg.epoch)) {
    if (i != self_ && !mine_->answers.count(i)) missing.push_back(i);
  }
  return missing;
}

void MembershipAgent::Conclude(Clock::time_point now, std::vector<Msg>& out) {
  if (!mine_ || decided_.count(mine_->msg.epoch)) return;
  if (Missing().empty()) {
    Msg d = mine_->msg;
    d.kind = Kind::kDecision;
    for (const auto& [i, step] : mine_->answers) d.step = std::max(d.step, step);
    out.push_back(d);
    Decide(d.Change());
    return;
  }
  if (now - mine_->sent < kAnswerTimeout) return;
  Msg w = mine_->msg;
  w.kind = Kind::kWithdrawn;
  out.push_back(w);
  const std::string why = "no answer from predictor " + Text(Missing()) + " to its request to " +
                          Verb(mine_->msg.change) + " within " +
                          std::to_string(kAnswerTimeout.count()) + " s";
  mine_.reset();
  if (joins_ && !shard_.joined()) throw std::runtime_error("cannot join: " + why);
  spdlog::warn("cannot leave: {}; staying", why);
  leave_asked_ = false;
  shard_.Resume();
}

void MembershipAgent::TellJoiners(std::vector<Msg>& out) {
  if (!shard_.joined()) return;
  for (const auto& [epoch, c] : decided_) {
    if (c.kind != MemberChange::Kind::kJoin || c.index == self_ || told_.count(epoch)) continue;
    const auto k = shard_.SplitsBefore(c.step);
    if (!k) continue;
    Msg m;
    m.kind = Kind::kSplitsBefore;
    m.epoch = epoch;
    m.change = c.kind;
    m.subject = c.index;
    m.sender = self_;
    m.step = c.step;
    m.splits = *k;
    told_.insert(epoch);
    out.push_back(m);
  }
}

std::vector<MembershipAgent::Msg> MembershipAgent::Poll(Clock::time_point now) {
  std::vector<Msg> out;
  const bool own_join_decided = std::any_of(decided_.begin(), decided_.end(), [&](const auto& d) {
    return d.second.kind == MemberChange::Kind::kJoin && d.second.index == self_;
  });
  if (joins_ && !mine_ && !own_join_decided && now - start_ >= kListen &&
      shard_.queued_up_to() > 0) {
    Ask(MemberChange::Kind::kJoin, shard_.next_step(), now, out);
  }
  if (leave_asked_ && !mine_ && shard_.joined() && !shard_.left()) {
    Ask(MemberChange::Kind::kLeave, shard_.Pause(), now, out);
    leave_asked_ = false;
  }
  Answer(out);
  Conclude(now, out);
  TellJoiners(out);
  return out;
}

std::optional<std::string> MembershipAgent::Blocker() const {
  if (!mine_ || decided_.count(mine_->msg.epoch)) return std::nullopt;
  return "the answers of predictor " + Text(Missing()) + " to its request to " +
         Verb(mine_->msg.change) + " (change " + std::to_string(mine_->msg.epoch) + ")";
}

}  // namespace iac::svc
