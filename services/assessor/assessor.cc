#include "services/assessor/assessor.h"

#include <spdlog/spdlog.h>

#include "common/dds/convert.h"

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
      progress_writer_(dds::MakeWriter(participant_, progress_topic_)),
      assessor_(config.progress) {
  RequireReaders(progress_writer_, TopicId::kLearningProgress);
  Defer(progress_writer_);  // --batch-ms (free-running): many a packet
}

void Assessor::Poll() {
  TakeSplits();
  TakeErrors();
  Process();
}

void Assessor::TakeSplits() {
  split_reader_.TakeAll([&](const iac_msgs_RegionSplit& m, const dds_sample_info_t&) {
    CountReceived();
    try {
      dds::CheckRun(m.run_id, run_id_);
      const SplitEvent s = dds::ToSplitEvent(m);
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
  error_reader_.TakeAll([&](const iac_msgs_PredictionError& m, const dds_sample_info_t&) {
    CountReceived();
    try {
      dds::CheckRun(m.run_id, run_id_);
      dds::CheckFinite(m.error, "error");
      if (m.error < 0) throw dds::SampleError("negative error");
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

void Assessor::Process() {
  for (;;) {
    auto head = errors_.find(next_step_);
    if (head == errors_.end()) return;
    std::vector<Pending>& candidates = head->second;
    const SplitEvent* split = nullptr;
    std::size_t chosen = candidates.size();
    for (std::size_t i = 0; i < candidates.size();) {
      const SplitEvent* s = nullptr;
      if (Usable(next_step_, candidates[i], &s)) {
        chosen = i;
        split = s;
        break;
      }
      if (split_regions_.count(candidates[i].region)) {
        candidates.erase(candidates.begin() + static_cast<std::ptrdiff_t>(i));
        continue;
      }
      ++i;
    }
    if (chosen == candidates.size()) {
      // Nothing usable yet: give up on candidates that waited too long.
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
      if (candidates.empty()) errors_.erase(head);
      return;
    }
    const Pending p = candidates[chosen];
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      if (i != chosen) Refuse(TopicId::kPredictionError, next_step_, "a second error for the step");
    }
    assessor_.Record(p.region, p.error);
    Publish(p.region, next_step_, p.error, p.region, split != nullptr);
    if (split) {
      const SplitEvent s = *split;
      assessor_.Split(s);
      split_regions_.insert(s.parent);
      Publish(s.left, next_step_, p.error, p.region, true);
      Publish(s.right, next_step_, p.error, p.region, true);
      for (auto [it, end] = splits_.equal_range(s.parent); it != end;) {
        if (it->second.step != s.step) {
          Refuse(TopicId::kRegionSplit, it->second.step, "a second split of the region");
        }
        it = splits_.erase(it);
      }
    }
    errors_.erase(head);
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
}

void Assessor::Publish(RegionId region, std::uint64_t step, double error, RegionId step_region,
                       bool split) {
  const ErrorWindow& w = assessor_.at(region);
  iac_msgs_LearningProgress m{};
  m.region = region;
  m.run_id = dds::Str(run_id_);
  m.step = step;
  m.progress = w.progress();
  m.mean_error = w.mean_error();
  m.errors = w.count();
  m.step_error = error;
  m.step_region = step_region;
  m.split = split;
  m.step_samples = split ? 3 : 1;
  progress_writer_.Write(m);
  CountPublished();
}

}  // namespace iac::svc
