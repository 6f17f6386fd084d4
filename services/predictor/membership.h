// A predictor instance's part in a change of the instances (docs/
// distribution.md, "Joining and leaving"): it answers the others' requests,
// makes its own (a join at start with --join, a leave when asked), decides
// them once every member has answered, and tells an instance that joins how
// many splits came before its step. DDS-free: the service carries the
// messages (iac/predictor_membership) and calls it after each sample.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/dds/shard_wire.h"
#include "common/iac/shard.h"

namespace iac::svc {

class MembershipAgent {
 public:
  using Clock = std::chrono::steady_clock;
  using Msg = dds::MembershipMsg;
  // How long a request waits for the answers of every member.
  static constexpr std::chrono::seconds kAnswerTimeout{10};
  // How long one that joins listens to the latched history before it asks.
  static constexpr std::chrono::milliseconds kListen{1000};

  // `shard` (instance `self`) outlives it; `initial`: the instances the run
  // started with (--predictors).
  MembershipAgent(Shard& shard, std::uint32_t self, std::uint32_t initial, bool joins,
                  Clock::time_point now);

  // A sample of another instance.
  void Take(const Msg& m);
  // Asks to leave (once joined); the request goes out with the next Poll.
  void RequestLeave() { leave_asked_ = true; }
  // The samples to send now; decisions it makes are applied to the shard
  // here. Throws std::runtime_error when its join got no answer in time.
  std::vector<Msg> Poll(Clock::time_point now);
  // Its request's wait ("the answers of predictor {2} to its request to
  // join (change 3)"), or nullopt.
  std::optional<std::string> Blocker() const;
  // The members once the changes decided so far are made.
  Owners Members(std::uint32_t before_epoch) const;

 private:
  struct Request {
    Msg msg;  // as sent
    Clock::time_point sent;
    std::map<std::uint32_t, std::uint64_t> answers;  // by member
  };
  std::uint32_t NextEpoch() const { return static_cast<std::uint32_t>(decided_.size()) + 1; }
  void Decide(const MemberChange& c);
  void Ask(MemberChange::Kind change, std::uint64_t step, Clock::time_point now,
           std::vector<Msg>& out);
  void Answer(std::vector<Msg>& out);
  void Conclude(Clock::time_point now, std::vector<Msg>& out);
  void TellJoiners(std::vector<Msg>& out);
  Owners Missing() const;

  Shard& shard_;
  std::uint32_t self_, initial_;
  bool joins_;
  Clock::time_point start_;
  bool leave_asked_ = false;
  std::map<std::uint32_t, MemberChange> decided_;   // by epoch, 1, 2, ... without a gap
  std::map<std::uint32_t, std::vector<Msg>> asks_;  // others' requests, by epoch
  std::set<std::uint32_t> answered_;                // epochs it answered a request of
  std::set<std::uint32_t> told_;                    // join epochs it sent the splits of
  std::optional<Request> mine_;
};

}  // namespace iac::svc
