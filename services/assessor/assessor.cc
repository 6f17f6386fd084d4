#include "services/assessor/assessor.h"

#include <spdlog/spdlog.h>

#include "common/dds/convert.h"
#include "common/iac/step.h"

namespace iac::svc {

using dds::TopicId;

namespace {
// How long an error may wait for a split or region that does not come.
constexpr auto kPatience = std::chrono::seconds(10);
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
}

void Assessor::Poll() {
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
