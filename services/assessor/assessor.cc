#include "services/assessor/assessor.h"

#include <spdlog/spdlog.h>

#include "common/dds/convert.h"
#include "common/iac/step.h"
#include "services/recovery/recorded.h"

namespace iac::svc {

using dds::TopicId;

namespace {
// How long an error may wait for a split or region that does not come.
constexpr auto kPatience = std::chrono::seconds(10);
// Steps whose progress is published again after a recovery (peers drop copies).
constexpr std::uint64_t kRepublish = 64;
}  // namespace

Assessor::Assessor(const dds::ServiceOptions& opts, const Experiment& config)
    : Service(dds::Role::kAssessor, opts, config),
      error_topic_(dds::MakeTopic<iac_msgs_PredictionError>(participant_)),
      error_reader_(AddReader(error_topic_)),
      split_topic_(dds::MakeTopic<iac_msgs_RegionSplit>(participant_)),
      split_reader_(AddReader(split_topic_)),
      progress_topic_(dds::MakeTopic<iac_msgs_LearningProgress>(participant_)),
      progress_writer_(AddWriter(progress_topic_)),
      assessor_(config.progress) {
  RequireReaders(progress_writer_, TopicId::kLearningProgress);
  Defer(progress_writer_);  // --batch-ms (free-running): many a packet
  if (!opts.recover_from.empty()) Recover();
}

void Assessor::Recover() {
  const auto t0 = std::chrono::steady_clock::now();
  const RecordedRun run = ReadRunToRecover(opts_.recover_from, run_id_);
  RecordedRun::RequireContiguous(run.errors, "error", opts_.recover_from);
  const std::uint64_t known = run.progress.empty() ? 0 : run.progress.rbegin()->first.first + 1;
  hold_from_ = known > kRepublish ? known - kRepublish : 0;
  holding_ = true;
  recorded_ = &run.progress;
  const auto now = std::chrono::steady_clock::now();
  for (const auto& [step, e] : run.errors) {
    const Pending p{e.region, e.error, e.caused_split, now};
    const auto split = run.splits.find(step);
    if (e.caused_split && split == run.splits.end()) {
      errors_[step].push_back(p);  // its split comes with the latched history
      continue;
    }
    if (!errors_.empty()) {
      errors_[step].push_back(p);
      continue;
    }
    ApplyStep(p, e.caused_split ? std::optional<SplitEvent>(split->second) : std::nullopt);
  }
  recorded_ = nullptr;
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  spdlog::info(
      "recovered from {} in {:.2f} s: applied {} errors again, their progress equal to the "
      "recorded one; publishing again from step {} ({} samples), and before it the latest of "
      "{} regions",
      opts_.recover_from, secs, next_step_, hold_from_, held_.size(), latest_.size());
}

void Assessor::Poll() {
  if (holding_) {
    if (state() == dds::State::kStarting) return;  // the samples wait in their readers
    holding_ = false;
    for (const auto& [region, h] : latest_) Publish(h.u, h.step, h.error, h.step_region, h.split);
    for (const Held& h : held_) Publish(h.u, h.step, h.error, h.step_region, h.split);
    held_.clear();
    latest_.clear();
  }
  TakeSplits();
  TakeErrors();
  Process();
}

std::optional<dds::Awaited> Assessor::Awaiting() const {
  if (config_.steps != 0 && next_step_ >= config_.steps) return std::nullopt;
  const auto head = errors_.find(next_step_);
  const bool split =
      head != errors_.end() && !head->second.empty() && head->second.front().caused_split;
  return dds::Awaited{dds::Role::kPredictor, std::string(split ? "the split" : "the error") +
                                                 " of step " + std::to_string(next_step_)};
}

void Assessor::TakeSplits() {
  split_reader_.TakeAll([&](const iac_msgs_RegionSplit& m, const dds_sample_info_t& info) {
    if (!FromRun(split_reader_, info, TopicId::kRegionSplit)) return;
    CountReceived();
    try {
      dds::CheckRun(m.run_id, run_id_);
      const SplitEvent s = dds::ToSplitEvent(m);
      if (RepeatsTaken(split_copies_, m)) return;
      if (const auto a = applied_splits_.find(s.parent);
          a != applied_splits_.end() && a->second == s)
        return;  // one applied before a restart, again from the latched history
      if (split_regions_.count(s.parent)) {
        throw dds::SampleError("region " + std::to_string(s.parent) + " is already split");
      }
      if (s.step < next_step_)
        throw dds::SampleError("stale: the assessor is at step " + std::to_string(next_step_));
      for (auto [it, end] = splits_.equal_range(s.parent); it != end; ++it) {
        if (it->second.step == s.step) throw dds::SampleError("duplicate split");
      }
      splits_.emplace(s.parent, s);
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kRegionSplit, m.step, e.what());
    }
  });
}

void Assessor::TakeErrors() {
  error_reader_.TakeAll([&](const iac_msgs_PredictionError& m, const dds_sample_info_t& info) {
    if (!FromRun(error_reader_, info, TopicId::kPredictionError)) return;
    CountReceived();
    try {
      dds::CheckRun(m.run_id, run_id_);
      dds::CheckFinite(m.error, "error");
      if (m.error < 0) throw dds::SampleError("negative error");
      if (RepeatsTaken(error_copies_, m)) return;
      if (m.step < next_step_)
        throw dds::SampleError("stale: the assessor is at step " + std::to_string(next_step_));
      if (split_regions_.count(m.region)) {
        throw dds::SampleError("region " + std::to_string(m.region) + " is no longer a leaf");
      }
      errors_[m.step].push_back(
          Pending{m.region, m.error, m.caused_split, std::chrono::steady_clock::now()});
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kPredictionError, m.step, e.what());
    }
  });
}

bool Assessor::Usable(std::uint64_t step, const Pending& p, const SplitEvent** split) {
  *split = nullptr;
  if (split_regions_.count(p.region)) {
    Refuse(TopicId::kPredictionError, step,
           "region " + std::to_string(p.region) + " is no longer a leaf");
    return false;
  }
  if (!assessor_.Contains(p.region)) return false;  // its region may still be announced
  if (!p.caused_split) return true;
  for (auto [it, end] = splits_.equal_range(p.region); it != end; ++it) {
    if (it->second.step == step) {
      *split = &it->second;
      return true;
    }
  }
  return false;  // the split is on its way
}

std::size_t Assessor::Choose(std::vector<Pending>& candidates, const SplitEvent** split) {
  for (std::size_t i = 0; i < candidates.size();) {
    if (Usable(next_step_, candidates[i], split)) return i;
    if (split_regions_.count(candidates[i].region)) {
      candidates.erase(candidates.begin() + static_cast<std::ptrdiff_t>(i));
      continue;
    }
    ++i;
  }
  return candidates.size();
}

void Assessor::Expire(std::vector<Pending>& candidates) {
  const auto now = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < candidates.size();) {
    if (now - candidates[i].since > kPatience) {
      Refuse(TopicId::kPredictionError, next_step_,
             "region " + std::to_string(candidates[i].region) +
                 (candidates[i].caused_split ? " or its split" : "") + " never arrived");
      candidates.erase(candidates.begin() + static_cast<std::ptrdiff_t>(i));
    } else {
      ++i;
    }
  }
}

void Assessor::Process() {
  for (;;) {
    auto head = errors_.find(next_step_);
    if (head == errors_.end()) return;
    std::vector<Pending>& candidates = head->second;
    const SplitEvent* split = nullptr;
    const std::size_t chosen = Choose(candidates, &split);
    if (chosen == candidates.size()) {
      Expire(candidates);  // nothing usable yet
      if (candidates.empty()) errors_.erase(head);
      return;
    }
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      if (i != chosen) Refuse(TopicId::kPredictionError, next_step_, "a second error for the step");
    }
    const Pending p = candidates[chosen];
    const std::optional<SplitEvent> step_split =
        split ? std::optional<SplitEvent>(*split) : std::nullopt;
    errors_.erase(head);
    ApplyStep(p, step_split);
  }
}

void Assessor::ApplyStep(const Pending& p, const std::optional<SplitEvent>& split) {
  // The step's progress, as the learner records it in one process.
  for (const ProgressUpdate& u : RecordProgress(assessor_, p.region, p.error, split)) {
    Publish(u, next_step_, p.error, p.region, split.has_value());
  }
  if (split) {
    split_regions_.insert(split->parent);
    applied_splits_.emplace(split->parent, *split);
    for (auto [it, end] = splits_.equal_range(split->parent); it != end;) {
      if (it->second.step != split->step) {
        Refuse(TopicId::kRegionSplit, it->second.step, "a second split of the region");
      }
      it = splits_.erase(it);
    }
  }
  if (state() == dds::State::kReady) SetState(dds::State::kRunning);
  ++next_step_;
  set_step(next_step_);
  // Splits whose step is over were never claimed by an error.
  for (auto it = splits_.begin(); it != splits_.end();) {
    if (it->second.step < next_step_) {
      Refuse(TopicId::kRegionSplit, it->second.step, "no error of its step caused it");
      it = splits_.erase(it);
    } else {
      ++it;
    }
  }
  if (config_.steps != 0 && next_step_ == config_.steps) SetState(dds::State::kDone);
}

void Assessor::Publish(const ProgressUpdate& u, std::uint64_t step, double error,
                       RegionId step_region, bool split) {
  if (recorded_) {  // recovering
    const auto it = recorded_->find({step, u.region});
    if (it != recorded_->end() && it->second != u.progress) {
      throw std::runtime_error("recovery diverged at step " + std::to_string(step) +
                               ": the progress of region " + std::to_string(u.region) +
                               " differs from the recorded one");
    }
  }
  if (holding_) {
    const Held h{u, step, error, step_region, split};
    if (step >= hold_from_) {
      held_.push_back(h);
    } else {
      latest_.insert_or_assign(u.region, h);
    }
    return;
  }
  iac_msgs_LearningProgress m{};
  m.region = u.region;
  m.run_id = dds::Str(run_id_);
  m.step = step;
  m.progress = u.progress;
  m.mean_error = u.mean_error;
  m.errors = u.errors;
  m.step_error = error;
  m.step_region = step_region;
  m.split = split;
  m.step_samples = split ? 3 : 1;
  progress_writer_.Write(m);
  CountPublished();
}

}  // namespace iac::svc
