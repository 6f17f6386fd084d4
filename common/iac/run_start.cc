#include "common/iac/run_start.h"

#include <stdexcept>
#include <variant>

namespace iac {

void RunStart::PickNewest(const WorldSpec& spec, std::vector<Refusal>& refused) {
  // (A late joiner may get more than the latest: the writer also resends
  // what the reader of a selector that died had not acknowledged.)
  for (SensorRecord& s : sensors_) {
    try {
      spec.CheckSensors(s.values);
      if (newest_ && s.step <= newest_->step) continue;  // history
      newest_ = std::move(s);
    } catch (const std::invalid_argument& e) {
      refused.push_back({Refusal::kSensors, s.step, e.what()});
    }
  }
  sensors_.clear();
}

void RunStart::DropUnfit(const WorldSpec& spec, std::vector<Refusal>& refused) {
  std::vector<SplitEvent> kept;
  for (const SplitEvent& s : history_.splits) {
    try {
      CheckSplitFits(s, spec);
      kept.push_back(s);
    } catch (const std::invalid_argument& e) {
      refused.push_back({Refusal::kSplit, s.step, e.what()});
    }
  }
  history_.splits = std::move(kept);
  for (auto it = history_.stats.begin(); it != history_.stats.end();) {
    try {
      CheckOutcomeFits(it->second.mean_outcome, spec);
      ++it;
    } catch (const std::invalid_argument& e) {
      refused.push_back({Refusal::kStats, it->second.step, e.what()});
      it = history_.stats.erase(it);
    }
  }
}

std::optional<StartPoint> RunStart::TryStart(const WorldSpec& spec, bool lockstep,
                                             std::string& waiting, std::vector<Refusal>& refused) {
  waiting.clear();
  PickNewest(spec, refused);
  if (!newest_ || !world_step_) return std::nullopt;
  const std::uint64_t k = newest_->step;
  if (k != *world_step_) {
    // An older S that the writer resent, or a heartbeat older than S(k).
    waiting = "the world waits for step " + std::to_string(*world_step_) +
              ", the newest sensor state in is of step " + std::to_string(k);
    return std::nullopt;
  }
  StartPoint p{*newest_, std::nullopt};
  if (k > 0 && !lockstep) {
    p.resume = ResumePoint{k, newest_->policy_draws, newest_->policy_visits, {}, {}};
  } else if (k > 0) {
    DropUnfit(spec, refused);
    auto point = BuildResumePoint(k, newest_->policy_draws, newest_->policy_visits, history_);
    if (const auto* missing = std::get_if<std::string>(&point)) {
      waiting = "resuming at step " + std::to_string(k) + ": waiting for " + *missing;
      return std::nullopt;
    }
    p.resume = std::move(std::get<ResumePoint>(point));
  }
  newest_.reset();
  return p;
}

}  // namespace iac
