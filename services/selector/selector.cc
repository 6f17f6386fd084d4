#include "services/selector/selector.h"

#include <spdlog/spdlog.h>

#include "common/dds/convert.h"
#include "common/dds/json.h"

namespace iac::svc {

using dds::TopicId;

Selector::Selector(const dds::ServiceOptions& opts, const Experiment& config, Mode mode)
    : Service(std::string(dds::kSelector), opts, config),
      mode_(mode),
      spec_topic_(dds::MakeTopic<iac_msgs_WorldSpec>(participant_)),
      spec_reader_(AddReader(spec_topic_)),
      sensor_topic_(dds::MakeTopic<iac_msgs_SensorState>(participant_)),
      sensor_reader_(AddReader(sensor_topic_)),
      split_topic_(dds::MakeTopic<iac_msgs_RegionSplit>(participant_)),
      split_reader_(AddReader(split_topic_)),
      progress_topic_(dds::MakeTopic<iac_msgs_LearningProgress>(participant_)),
      progress_reader_(AddReader(progress_topic_)),
      stats_topic_(dds::MakeTopic<iac_msgs_RegionStats>(participant_)),
      stats_reader_(AddReader(stats_topic_)),
      command_topic_(dds::MakeTopic<iac_msgs_MotorCommand>(participant_)),
      command_writer_(dds::MakeWriter(participant_, command_topic_)) {
  RequireReaders(command_writer_, TopicId::kMotorCommand);
}

void Selector::Poll() {
  TakeSpec();
  TakeSensors();
  TakeSplits();
  TakeProgress();
  TakeStats();
  if (mode_ == Mode::kFree) {
    AdvanceFree();
  } else {
    Advance();
  }
}

void Selector::TakeSpec() {
  spec_reader_.TakeAll([&](const iac_msgs_WorldSpec& m, const dds_sample_info_t&) {
    CountReceived();
    try {
      dds::CheckRun(m.run_id, run_id_);
      WorldSpec spec = dds::ToWorldSpec(m);
      if (spec_) {
        if (dds::ToJson(m) != dds::ToJson(dds::WorldSpecSample(*spec_, run_id_, steps_).get())) {
          throw dds::SampleError("a second, different world spec for this run");
        }
        return;
      }
      // Seeded as iac::Runner seeds it: Rng(seed, 2).
      policy_ = std::make_unique<Policy>(config_.policy, config_.progress, spec, config_.seed);
      spec_ = std::move(spec);
      steps_ = m.steps;
      // iac::Learner's table starts with the root's value (zero progress,
      // zero mean outcome).
      table_.Mutable(partition_.root()).mean_outcome.assign(spec_->sensor_dim(), 0.0f);
      sm_.resize(spec_->sm_dim());
      spdlog::info("world spec '{}': deciding {} steps", spec_->name, steps_);
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kWorldSpec, m.step, e.what());
    }
  });
}

void Selector::TakeSensors() {
  sensor_reader_.TakeAll([&](const iac_msgs_SensorState& m, const dds_sample_info_t&) {
    CountReceived();
    try {
      dds::CheckRun(m.run_id, run_id_);
      if (!spec_) throw dds::SampleError("no world spec yet");
      if (m.step < t_ || (m.step == t_ && in_flight_)) throw dds::SampleError("stale");
      if (m.step > t_ + 1 || (mode_ == Mode::kFree && m.step > t_)) {
        throw dds::SampleError("ahead of the run: the selector is at step " + std::to_string(t_));
      }
      const auto s = dds::Values(m.values);
      try {
        spec_->CheckSensors(s);
      } catch (const std::invalid_argument& e) {
        throw dds::SampleError(e.what());
      }
      if (sensors_.count(m.step)) throw dds::SampleError("duplicate sensor state");
      sensors_.emplace(m.step, std::vector<float>(s.begin(), s.end()));
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kSensorState, m.step, e.what());
    }
  });
}

void Selector::CheckInFlight(std::uint64_t step, RegionId region) const {
  if (mode_ == Mode::kFree) {
    if (step >= t_) throw dds::SampleError("a step not yet decided (next: " + std::to_string(t_) + ")");
    return;
  }
  if (!in_flight_ || step != t_) {
    throw dds::SampleError("not the step in flight (" + std::to_string(t_) +
                           (in_flight_ ? ")" : ", not yet decided)"));
  }
  if (region != decision_.region && partition_.Contains(region)) {
    throw dds::SampleError("region " + std::to_string(region) +
                           " is neither the region of the step's SM (" +
                           std::to_string(decision_.region) + ") nor a new one");
  }
}

void Selector::TakeSplits() {
  split_reader_.TakeAll([&](const iac_msgs_RegionSplit& m, const dds_sample_info_t&) {
    CountReceived();
    try {
      dds::CheckRun(m.run_id, run_id_);
      if (!spec_) throw dds::SampleError("no world spec yet");
      const SplitEvent s = dds::ToSplitEvent(m);
      dds::CheckSplitFits(s, *spec_);
      CheckInFlight(s.step, s.parent);
      if (mode_ == Mode::kFree) {
        if (free_splits_.count(s.step)) throw dds::SampleError("a second split in one step");
        free_splits_.emplace(s.step, s);
        return;
      }
      if (s.parent != decision_.region) {
        throw dds::SampleError("splits region " + std::to_string(s.parent) +
                               ", the step's SM is in region " + std::to_string(decision_.region));
      }
      if (partition_.Contains(s.left) || partition_.Contains(s.right)) {
        throw dds::SampleError("child ids already in use");
      }
      if (split_) throw dds::SampleError("a second split in one step");
      split_ = s;
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kRegionSplit, m.step, e.what());
    }
  });
}

void Selector::TakeProgress() {
  progress_reader_.TakeAll([&](const iac_msgs_LearningProgress& m, const dds_sample_info_t&) {
    CountReceived();
    try {
      dds::CheckRun(m.run_id, run_id_);
      dds::CheckFinite(m.progress, "progress");
      dds::CheckFinite(m.mean_error, "mean_error");
      dds::CheckFinite(m.step_error, "step_error");
      if (m.step_samples != (m.split ? 3u : 1u)) {
        throw dds::SampleError("step_samples " + std::to_string(m.step_samples) +
                               " does not fit split=" + (m.split ? "true" : "false"));
      }
      CheckInFlight(m.step, m.region);
      if (mode_ == Mode::kFree) {
        // The newest value of each region wins; the step's error goes to
        // Observe once, with the record of the region it was made in.
        auto& at = value_step_[m.region];
        if (m.step >= at) {
          at = m.step;
          RegionValue& v = table_.Mutable(m.region);
          v.progress = m.progress;
          v.mean_error = m.mean_error;
          v.errors = m.errors;
        }
        const auto sm = free_sm_.find(m.step);
        if (m.region == m.step_region && sm != free_sm_.end()) {
          policy_->Observe(sm->second, m.step_error);
          free_sm_.erase(sm);
          if (!newest_progress_ || m.step > *newest_progress_) newest_progress_ = m.step;
        }
        return;
      }
      if (m.step_region != decision_.region) {
        throw dds::SampleError("error recorded in region " + std::to_string(m.step_region) +
                               ", the step's SM is in region " + std::to_string(decision_.region));
      }
      if (progress_.count(m.region)) throw dds::SampleError("duplicate progress of the region");
      progress_.emplace(m.region, Progress{m.progress, m.mean_error, m.step_error, m.errors,
                                           m.step_region, m.split, m.step_samples});
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kLearningProgress, m.step, e.what());
    }
  });
}

void Selector::TakeStats() {
  stats_reader_.TakeAll([&](const iac_msgs_RegionStats& m, const dds_sample_info_t&) {
    CountReceived();
    try {
      dds::CheckRun(m.run_id, run_id_);
      if (!spec_) throw dds::SampleError("no world spec yet");
      const auto mean = dds::Values(m.mean_outcome);
      if (mean.size() != spec_->sensor_dim()) {
        throw dds::SampleError("mean_outcome has " + std::to_string(mean.size()) +
                               " values, the world has " + std::to_string(spec_->sensor_dim()) +
                               " sensors");
      }
      dds::CheckFinite(mean, "mean_outcome");
      if (m.step_samples != 1 && m.step_samples != 3) {
        throw dds::SampleError("step_samples must be 1 or 3");
      }
      CheckInFlight(m.step, m.region);
      if (mode_ == Mode::kFree) {
        table_.Mutable(m.region).mean_outcome.assign(mean.begin(), mean.end());
        return;
      }
      if (stats_.count(m.region)) throw dds::SampleError("duplicate statistics of the region");
      stats_.emplace(m.region, Stats{std::vector<float>(mean.begin(), mean.end()), m.step_samples});
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kRegionStats, m.step, e.what());
    }
  });
}

void Selector::Advance() {
  if (!policy_ || state() == "starting" || state() == "done") return;
  for (;;) {
    if (!in_flight_) {
      if (steps_ != 0 && t_ >= steps_) {
        SetState("done");
        return;
      }
      if (!sensors_.count(t_)) return;
      Decide();
    } else if (!ApplyStep()) {
      return;
    }
  }
}

void Selector::Decide() {
  const std::vector<float> s = std::move(sensors_.at(t_));
  sensors_.erase(t_);
  policy_->Choose(partition_, table_, s, decision_);
  const std::size_t md = spec_->motor_dim();
  std::copy(decision_.action.begin(), decision_.action.end(), sm_.begin());
  std::copy(s.begin(), s.end(), sm_.begin() + static_cast<std::ptrdiff_t>(md));
  iac_msgs_MotorCommand m{};
  m.run_id = dds::Str(run_id_);
  m.step = t_;
  m.values = dds::FloatSeq(decision_.action);
  m.greedy = decision_.greedy;
  m.region = decision_.region;
  m.expected_reward = decision_.expected_reward;
  // Completed steps whose progress this decision did not see (lockstep: 0).
  m.progress_age = mode_ == Mode::kLockstep ? 0
                   : newest_progress_         ? t_ - 1 - *newest_progress_
                                              : t_;
  set_progress_age(m.progress_age);
  if (mode_ == Mode::kFree) free_sm_.emplace(t_, sm_);
  command_writer_.Write(m);
  CountPublished();
  if (mode_ == Mode::kFree) {
    ++t_;  // nothing to wait for but S(t+1)
    set_step(t_);
  } else {
    in_flight_ = true;
  }
  if (state() == "ready") SetState("running");
}

bool Selector::ApplyStep() {
  const RegionId region = decision_.region;
  const auto rec = progress_.find(region);
  if (rec == progress_.end()) return false;
  const bool split = rec->second.split;
  if (!stats_.count(region)) return false;
  if (split) {
    if (!split_) return false;
    if (!progress_.count(split_->left) || !progress_.count(split_->right)) return false;
    if (!stats_.count(split_->left) || !stats_.count(split_->right)) return false;
  }

  // The order of iac::Learner::Learn: the region's value, then the split,
  // then both children's values.
  auto apply = [&](RegionId id) {
    const Progress& p = progress_.at(id);
    RegionValue& v = table_.Mutable(id);
    v.progress = p.progress;
    v.mean_error = p.mean_error;
    v.errors = p.errors;
    v.mean_outcome = stats_.at(id).mean_outcome;
    progress_.erase(id);
    stats_.erase(id);
  };
  const double step_error = rec->second.step_error;
  apply(region);
  if (split) {
    partition_.Apply(*split_);
    apply(split_->left);
    apply(split_->right);
  } else if (split_) {
    Refuse(TopicId::kRegionSplit, t_, "the step's progress reports no split");
  }
  for (const auto& [id, p] : progress_) {
    Refuse(TopicId::kLearningProgress, t_, "region " + std::to_string(id) + " is not part of the step");
  }
  for (const auto& [id, s] : stats_) {
    Refuse(TopicId::kRegionStats, t_, "region " + std::to_string(id) + " is not part of the step");
  }
  progress_.clear();
  stats_.clear();
  split_.reset();
  policy_->Observe(sm_, step_error);
  in_flight_ = false;
  ++t_;
  set_step(t_);
  return true;
}

}  // namespace iac::svc

namespace iac::svc {

void Selector::ApplyFreeSplits() {
  // In step order, each once its parent is a leaf of the replica.
  for (auto it = free_splits_.begin(); it != free_splits_.end();) {
    const SplitEvent& s = it->second;
    if (!partition_.Contains(s.parent) || !partition_.IsLeaf(s.parent)) return;
    try {
      partition_.Apply(s);
    } catch (const std::invalid_argument& e) {
      Refuse(TopicId::kRegionSplit, s.step, e.what());
    }
    it = free_splits_.erase(it);
  }
}

void Selector::AdvanceFree() {
  if (!policy_ || state() == "starting" || state() == "done") return;
  ApplyFreeSplits();
  if (steps_ != 0 && t_ >= steps_) {
    // Done once the progress of the last step is in.
    if (newest_progress_ && *newest_progress_ + 1 >= steps_) SetState("done");
    return;
  }
  if (sensors_.count(t_)) Decide();
}

}  // namespace iac::svc
