// The selector's start: at S(0), or (restarted after it died) at S(k), the
// step the world waits for, once the history a resume needs is in.
#include <spdlog/spdlog.h>

#include <stdexcept>
#include <variant>

#include "common/dds/convert.h"
#include "services/selector/selector.h"

namespace iac::svc {

using dds::TopicId;

void Selector::LogWaiting(const std::string& what) {
  const auto now = std::chrono::steady_clock::now();
  if (now - last_wait_log_ < std::chrono::seconds(2)) return;
  last_wait_log_ = now;
  spdlog::info("{}", what);
}

void Selector::PickStart() {
  // The newest S(k) that fits the spec is where this selector starts. (A
  // late joiner may get more than the latest: the writer also resends what
  // the reader of a selector that died had not acknowledged.)
  for (SensorIn& in : early_sensors_) {
    try {
      spec_->CheckSensors(in.values);
      if (start_ && in.step <= start_->step) continue;  // history
      start_ = std::move(in);
    } catch (const std::invalid_argument& e) {
      Refuse(TopicId::kSensorState, in.step, e.what());
    }
  }
  early_sensors_.clear();
}

void Selector::TryStart() {
  if (!spec_) return;  // the early samples wait for it
  PickStart();
  if (!start_ || !world_step_) return;
  const std::uint64_t k = start_->step;
  if (k != *world_step_) {
    LogWaiting("the world waits for step " + std::to_string(*world_step_) +
               ", the newest sensor state in is of step " + std::to_string(k));
    return;
  }
  if (k > 0) {
    if (config_.policy.kind == PolicyKind::kGlobalProgress) {
      throw std::runtime_error(
          "cannot resume the run at step " + std::to_string(k) +
          ": the GLOBAL_PROGRESS policy's memory of recent errors is on no topic "
          "(a restarted selector resumes IAC, MAX and RANDOM runs)");
    }
    if (mode_ == Mode::kLockstep && !ResumeLockstep(k)) return;
    if (mode_ == Mode::kFree) {
      decider_->Resume(ResumePoint{.step = k,
                                   .policy_draws = start_->policy_draws,
                                   .policy_visits = start_->policy_visits,
                                   .splits = {},
                                   .values = {}});
    }
    spdlog::info(
        "resuming the run at step {}: {} splits, generator at draw {}", k,
        mode_ == Mode::kLockstep ? decider_->partition().splits().size() : early_.splits.size(),
        start_->policy_draws);
  }
  started_ = true;
  resumed_at_ = k;
  if (mode_ == Mode::kFree) free_ = std::make_unique<FreeRunning>(*decider_, k);
  set_step(k);
  sensors_.emplace(k, std::move(start_->values));
  start_.reset();
  ReplayEarly();
}

bool Selector::ResumeLockstep(std::uint64_t k) {
  // Splits and statistics that do not fit the spec are refused once.
  std::vector<SplitEvent> kept;
  for (const SplitEvent& s : early_.splits) {
    try {
      dds::CheckSplitFits(s, *spec_);
      kept.push_back(s);
    } catch (const std::invalid_argument& e) {
      Refuse(TopicId::kRegionSplit, s.step, e.what());
    }
  }
  early_.splits = std::move(kept);
  for (auto it = early_.stats.begin(); it != early_.stats.end();) {
    try {
      CheckFits(it->second);
      ++it;
    } catch (const std::invalid_argument& e) {
      Refuse(TopicId::kRegionStats, it->second.step, e.what());
      it = early_.stats.erase(it);
    }
  }
  auto point = BuildResumePoint(k, start_->policy_draws, start_->policy_visits, early_);
  if (const auto* missing = std::get_if<std::string>(&point)) {
    LogWaiting("resuming at step " + std::to_string(k) + ": waiting for " + *missing);
    return false;
  }
  decider_->Resume(std::get<ResumePoint>(point));
  return true;  // ReplayEarly passes over what the resume used
}

void Selector::ReplayEarly() {
  // Lockstep: what is left is refused (a fresh start: nothing is in flight),
  // or was used by the resume. Free-running: the results are applied as
  // results of steps already decided.
  for (const SplitEvent& s : early_.splits) {
    try {
      if (!Historical(s.step)) OnSplit(s);
    } catch (const std::invalid_argument& e) {
      Refuse(TopicId::kRegionSplit, s.step, e.what());
    }
  }
  for (const auto& [id, r] : early_.progress) {
    try {
      if (!Historical(r.step)) OnProgress(id, r);
    } catch (const std::invalid_argument& e) {
      Refuse(TopicId::kLearningProgress, r.step, e.what());
    }
  }
  for (auto& [id, r] : early_.stats) {
    try {
      if (!Historical(r.step)) OnStats(id, std::move(r));
    } catch (const std::invalid_argument& e) {
      Refuse(TopicId::kRegionStats, r.step, e.what());
    }
  }
  early_ = RunHistory{};
}

}  // namespace iac::svc
