#include "services/selector/selector.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <set>
#include <stdexcept>

#include "common/dds/convert.h"

namespace iac::svc {

using dds::TopicId;

Selector::Selector(const dds::ServiceOptions& opts, const Experiment& config, Mode mode)
    : Service(dds::Role::kSelector, opts, config),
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
      command_writer_(dds::MakeWriter(participant_, command_topic_)),
      status_reader_(AddReader(status_topic_)) {
  RequireReaders(command_writer_, TopicId::kMotorCommand);
}

void Selector::Poll() {
  TakeSpec();
  TakeStatus();
  TakeSensors();
  TakeSplits();
  TakeProgress();
  TakeStats();
  if (!started_) TryStart();
  if (!started_) return;
  if (mode_ == Mode::kFree) {
    AdvanceFree();
  } else {
    Advance();
  }
}

void Selector::TakeSpec() {
  TakeWorldSpec(spec_reader_, spec_, steps_, [&](WorldSpec spec, std::uint64_t steps) {
    // Seeded as iac::Runner seeds it: Rng(seed, 2).
    policy_ = std::make_unique<Policy>(config_.policy, config_.progress, spec, config_.seed);
    spec_ = std::move(spec);
    steps_ = steps;
    // iac::Learner's table starts with the root's value (zero progress, zero
    // mean outcome).
    table_.Mutable(partition_.root()).mean_outcome.assign(spec_->sensor_dim(), 0.0f);
    sm_.resize(spec_->sm_dim());
    spdlog::info("world spec '{}': deciding {} steps", spec_->name, steps_);
  });
}

void Selector::TakeStatus() {
  status_reader_.TakeAll([&](const iac_msgs_ServiceStatus& m, const dds_sample_info_t&) {
    if (started_ || dds::View(m.run_id) != run_id_ || dds::RoleOf(m) != dds::Role::kWorldBridge)
      return;
    const dds::State state = dds::StateOf(m);
    // The world's step is the command it waits for once the run is on.
    if (state == dds::State::kRunning || state == dds::State::kDone) world_step_ = m.step;
  });
}

void Selector::CheckFits(const SensorIn& in) const {
  try {
    spec_->CheckSensors(in.values);
  } catch (const std::invalid_argument& e) {
    throw dds::SampleError(e.what());
  }
}

void Selector::CheckFits(const StatsIn& in) const {
  const auto& mean = in.s.mean_outcome;
  if (mean.size() != spec_->sensor_dim()) {
    throw dds::SampleError("mean_outcome has " + std::to_string(mean.size()) +
                           " values, the world has " + std::to_string(spec_->sensor_dim()) +
                           " sensors");
  }
}

void Selector::TakeSensors() {
  sensor_reader_.TakeAll([&](const iac_msgs_SensorState& m, const dds_sample_info_t&) {
    CountReceived();
    try {
      dds::CheckRun(m.run_id, run_id_);
      const auto v = dds::Values(m.values);
      SensorIn in{m.step, m.policy_draws, std::vector<float>(v.begin(), v.end())};
      if (!started_) {
        // The S(k) to start at: S(0), or the latest the world kept while the
        // selector was away.
        early_sensors_.push_back(std::move(in));
        return;
      }
      if (in.step < resumed_at_) return;  // history delivered after the resume
      OnSensors(std::move(in));
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kSensorState, m.step, e.what());
    }
  });
}

void Selector::OnSensors(SensorIn in) {
  if (in.step < t_ || (in.step == t_ && in_flight_)) throw dds::SampleError("stale");
  if (in.step > t_ + 1 || (mode_ == Mode::kFree && in.step > t_)) {
    throw dds::SampleError("ahead of the run: the selector is at step " + std::to_string(t_));
  }
  CheckFits(in);
  if (sensors_.count(in.step)) throw dds::SampleError("duplicate sensor state");
  sensors_.emplace(in.step, std::move(in.values));
}

void Selector::CheckInFlight(std::uint64_t step, RegionId region) const {
  if (mode_ == Mode::kFree) {
    if (step >= t_)
      throw dds::SampleError("a step not yet decided (next: " + std::to_string(t_) + ")");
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
      const SplitEvent s = dds::ToSplitEvent(m);
      if (!started_) {
        // The TRANSIENT_LOCAL history of a run this selector resumes
        // (checked against the spec in TryStart).
        early_splits_.push_back(s);
        return;
      }
      if (Historical(s.step)) return;
      OnSplit(s);
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kRegionSplit, m.step, e.what());
    }
  });
}

void Selector::OnSplit(const SplitEvent& s) {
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
      const ProgressIn in{m.region, m.step,
                          Progress{m.progress, m.mean_error, m.step_error, m.errors, m.step_region,
                                   m.split, m.step_samples}};
      if (!started_) {
        // The state a resume rebuilds the table from: the newest of each
        // region (TRANSIENT_LOCAL keeps the latest of each for late joiners).
        const auto it = early_progress_.find(in.region);
        if (it != early_progress_.end() && it->second.step >= in.step) {
          throw dds::SampleError("not newer than the progress of region " +
                                 std::to_string(in.region) + " already in (step " +
                                 std::to_string(it->second.step) + ")");
        }
        early_progress_.insert_or_assign(in.region, in);
        return;
      }
      if (Historical(in.step)) return;
      OnProgress(in);
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kLearningProgress, m.step, e.what());
    }
  });
}

void Selector::OnProgress(const ProgressIn& in) {
  const Progress& p = in.p;
  CheckInFlight(in.step, in.region);
  if (mode_ == Mode::kFree) {
    // The newest value of each region wins; the step's error goes to
    // Observe once, with the record of the region it was made in.
    auto& at = value_step_[in.region];
    if (in.step >= at) {
      at = in.step;
      RegionValue& v = table_.Mutable(in.region);
      v.progress = p.progress;
      v.mean_error = p.mean_error;
      v.errors = p.errors;
    }
    if (in.region != p.step_region) return;
    const auto sm = free_sm_.find(in.step);
    if (sm != free_sm_.end()) {
      policy_->Observe(sm->second, p.step_error);
      free_sm_.erase(sm);
    } else if (in.step >= resumed_at_) {
      return;  // a step this selector did not decide and that is not history
    }
    if (!newest_progress_ || in.step > *newest_progress_) newest_progress_ = in.step;
    return;
  }
  if (p.step_region != decision_.region) {
    throw dds::SampleError("error recorded in region " + std::to_string(p.step_region) +
                           ", the step's SM is in region " + std::to_string(decision_.region));
  }
  if (progress_.count(in.region)) throw dds::SampleError("duplicate progress of the region");
  progress_.emplace(in.region, p);
}

void Selector::TakeStats() {
  stats_reader_.TakeAll([&](const iac_msgs_RegionStats& m, const dds_sample_info_t&) {
    CountReceived();
    try {
      dds::CheckRun(m.run_id, run_id_);
      const auto mean = dds::Values(m.mean_outcome);
      dds::CheckFinite(mean, "mean_outcome");
      if (m.step_samples != 1 && m.step_samples != 3) {
        throw dds::SampleError("step_samples must be 1 or 3");
      }
      StatsIn in{m.region, m.step,
                 Stats{std::vector<float>(mean.begin(), mean.end()), m.step_samples}};
      if (!started_) {
        const auto it = early_stats_.find(in.region);
        if (it != early_stats_.end() && it->second.step >= in.step) {
          throw dds::SampleError("not newer than the statistics of region " +
                                 std::to_string(in.region) + " already in (step " +
                                 std::to_string(it->second.step) + ")");
        }
        early_stats_.insert_or_assign(in.region, std::move(in));
        return;
      }
      if (Historical(in.step)) return;
      OnStats(std::move(in));
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kRegionStats, m.step, e.what());
    }
  });
}

void Selector::OnStats(StatsIn in) {
  CheckFits(in);
  CheckInFlight(in.step, in.region);
  if (mode_ == Mode::kFree) {
    table_.Mutable(in.region).mean_outcome = std::move(in.s.mean_outcome);
    return;
  }
  if (stats_.count(in.region)) throw dds::SampleError("duplicate statistics of the region");
  stats_.emplace(in.region, std::move(in.s));
}

void Selector::TryStart() {
  if (!spec_) return;  // the early samples wait for it
  // The newest S(k) that fits the spec is where this selector starts: the
  // world waits for the command of step k. (A late joiner may get more than
  // the latest: the writer also resends what a reader that is gone, the
  // selector that died, had not acknowledged.)
  for (SensorIn& in : early_sensors_) {
    try {
      CheckFits(in);
      if (start_ && in.step <= start_->step) continue;  // history
      start_ = std::move(in);
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kSensorState, in.step, e.what());
    }
  }
  early_sensors_.clear();
  if (!start_ || !world_step_) return;
  const std::uint64_t k = start_->step;
  if (k != *world_step_) {
    // An older S that the writer resent (it also resends what the reader of
    // a selector that died had not acknowledged), or a heartbeat older than
    // S(k): wait for the newer one.
    const auto now = std::chrono::steady_clock::now();
    if (now - last_resume_log_ > std::chrono::seconds(2)) {
      last_resume_log_ = now;
      spdlog::info("the world waits for step {}, the newest sensor state in is of step {}",
                   *world_step_, k);
    }
    return;
  }
  if (k > 0) {
    if (config_.policy.kind == PolicyKind::kGlobalProgress) {
      throw std::runtime_error(
          "cannot resume the run at step " + std::to_string(k) +
          ": the GLOBAL_PROGRESS policy's memory of recent errors is on no topic "
          "(a restarted selector resumes IAC, MAX and RANDOM runs)");
    }
    if (mode_ == Mode::kLockstep) {
      std::string missing;
      if (!RebuildFromHistory(k, missing)) {
        const auto now = std::chrono::steady_clock::now();
        if (now - last_resume_log_ > std::chrono::seconds(2)) {
          last_resume_log_ = now;
          spdlog::info("resuming at step {}: waiting for {}", k, missing);
        }
        return;
      }
    }
    // Where the generator was once M(k-1) was chosen.
    policy_->rng().Discard(start_->policy_draws);
    spdlog::info("resuming the run at step {}: {} splits, generator at draw {}", k,
                 mode_ == Mode::kLockstep ? partition_.splits().size() : early_splits_.size(),
                 start_->policy_draws);
  }
  started_ = true;
  resumed_at_ = k;
  t_ = k;
  set_step(t_);
  sensors_.emplace(k, std::move(start_->values));
  start_.reset();
  ReplayEarly();
}

bool Selector::RebuildFromHistory(std::uint64_t k, std::string& missing) {
  const std::uint64_t last = k - 1;  // the last step the world made
  // The splits, parents first.
  // (Results of a step the world has not made are left for ReplayEarly to
  // refuse.)
  std::vector<SplitEvent> splits, kept;
  for (const SplitEvent& s : early_splits_) {
    try {
      dds::CheckSplitFits(s, *spec_);
      kept.push_back(s);
      if (s.step <= last) splits.push_back(s);
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kRegionSplit, s.step, e.what());
    }
  }
  early_splits_ = std::move(kept);  // each refused once
  for (auto it = early_stats_.begin(); it != early_stats_.end();) {
    try {
      CheckFits(it->second);
      ++it;
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kRegionStats, it->second.step, e.what());
      it = early_stats_.erase(it);
    }
  }
  std::stable_sort(splits.begin(), splits.end(),
                   [](const SplitEvent& a, const SplitEvent& b) { return a.step < b.step; });
  Partition partition;
  std::set<RegionId> leaves = {partition.root()};
  for (const SplitEvent& s : splits) {
    if (!leaves.count(s.parent)) {
      missing = "the split that makes region " + std::to_string(s.parent) + " (split at step " +
                std::to_string(s.step) + ")";
      return false;
    }
    try {
      partition.Apply(s);
    } catch (const std::invalid_argument& e) {
      missing = std::string("a consistent partition: ") + e.what();
      return false;
    }
    leaves.erase(s.parent);
    leaves.insert(s.left);
    leaves.insert(s.right);
  }
  // The last step is complete: its region's progress, and after a split the
  // children's, with their statistics.
  const ProgressIn* step_rec = nullptr;
  for (const auto& [id, in] : early_progress_) {
    if (in.step == last && id == in.p.step_region) step_rec = &in;
  }
  if (!step_rec) {
    missing = "the learning progress of step " + std::to_string(last);
    return false;
  }
  std::vector<RegionId> touched = {step_rec->region};
  if (step_rec->p.split) {
    const auto s = std::find_if(splits.begin(), splits.end(), [&](const SplitEvent& e) {
      return e.step == last && e.parent == step_rec->region;
    });
    if (s == splits.end()) {
      missing = "the split of region " + std::to_string(step_rec->region) + " at step " +
                std::to_string(last);
      return false;
    }
    touched = {s->left, s->right};
  }
  for (RegionId id : touched) {
    const auto p = early_progress_.find(id);
    const auto st = early_stats_.find(id);
    if (p == early_progress_.end() || p->second.step != last) {
      missing = "the learning progress of region " + std::to_string(id) + " at step " +
                std::to_string(last);
      return false;
    }
    if (st == early_stats_.end() || st->second.step != last) {
      missing =
          "the statistics of region " + std::to_string(id) + " at step " + std::to_string(last);
      return false;
    }
  }
  // Every region's latest value: what Learner::Learn last set in its table.
  for (RegionId id : leaves) {
    const auto p = early_progress_.find(id);
    if (p == early_progress_.end()) {
      missing = "the learning progress of region " + std::to_string(id);
      return false;
    }
    if (p->second.region == p->second.p.step_region && p->second.p.split) {
      missing = "the split of region " + std::to_string(id) + " at step " +
                std::to_string(p->second.step);
      return false;
    }
    if (!early_stats_.count(id)) {
      missing = "the statistics of region " + std::to_string(id);
      return false;
    }
  }
  ProgressTable table;
  for (RegionId id : leaves) {
    const Progress& p = early_progress_.at(id).p;
    RegionValue& v = table.Mutable(id);
    v.progress = p.progress;
    v.mean_error = p.mean_error;
    v.errors = p.errors;
    v.mean_outcome = early_stats_.at(id).s.mean_outcome;
  }
  partition_ = std::move(partition);
  table_ = std::move(table);
  return true;  // ReplayEarly passes over what the rebuild used
}

void Selector::ReplayEarly() {
  // Lockstep: what is left is refused (a fresh start: nothing is in flight),
  // or was used by the rebuild. Free-running: the results are applied as
  // results of steps already decided.
  for (const SplitEvent& s : early_splits_) {
    try {
      if (Historical(s.step)) continue;
      OnSplit(s);
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kRegionSplit, s.step, e.what());
    }
  }
  for (const auto& [id, in] : early_progress_) {
    try {
      if (Historical(in.step)) continue;
      OnProgress(in);
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kLearningProgress, in.step, e.what());
    }
  }
  for (auto& [id, in] : early_stats_) {
    try {
      if (Historical(in.step)) continue;
      OnStats(std::move(in));
    } catch (const dds::SampleError& e) {
      Refuse(TopicId::kRegionStats, in.step, e.what());
    }
  }
  early_splits_.clear();
  early_progress_.clear();
  early_stats_.clear();
}

void Selector::Advance() {
  if (!policy_ || state() == dds::State::kStarting || state() == dds::State::kDone) return;
  for (;;) {
    if (!in_flight_) {
      if (steps_ != 0 && t_ >= steps_) {
        SetState(dds::State::kDone);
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
                   : newest_progress_       ? t_ - 1 - *newest_progress_
                                            : t_;
  // A restarted selector resumes its generator here (the world echoes it in
  // SensorState(t+1)).
  m.policy_draws = policy_->rng().draws();
  set_progress_age(m.progress_age);
  age_sum_ += m.progress_age;
  age_max_ = std::max(age_max_, m.progress_age);
  ++decisions_;
  if (mode_ == Mode::kFree) free_sm_.emplace(t_, sm_);
  command_writer_.Write(m);
  CountPublished();
  if (mode_ == Mode::kFree) {
    ++t_;  // nothing to wait for but S(t+1)
    set_step(t_);
  } else {
    in_flight_ = true;
  }
  if (state() == dds::State::kReady) SetState(dds::State::kRunning);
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
    Refuse(TopicId::kLearningProgress, t_,
           "region " + std::to_string(id) + " is not part of the step");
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
  if (!policy_ || state() == dds::State::kStarting || state() == dds::State::kDone) return;
  ApplyFreeSplits();
  if (steps_ != 0 && t_ >= steps_) {
    // Done once the progress of the last step is in.
    if (newest_progress_ && *newest_progress_ + 1 >= steps_) {
      // deploy/bench-stack reads this line.
      spdlog::info(
          "free-running: {} decisions, progress age mean {:.1f}, max {} steps", decisions_,
          decisions_ ? static_cast<double>(age_sum_) / static_cast<double>(decisions_) : 0.0,
          age_max_);
      SetState(dds::State::kDone);
    }
    return;
  }
  if (sensors_.count(t_)) Decide();
}

}  // namespace iac::svc
