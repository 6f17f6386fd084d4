#include "services/selector/selector.h"

#include <spdlog/spdlog.h>

#include <stdexcept>
#include <variant>

#include "common/dds/convert.h"

namespace iac::svc {

using dds::TopicId;

namespace {

TopicId TopicOf(Refusal::Part p) {
  switch (p) {
    case Refusal::kSplit:
      return TopicId::kRegionSplit;
    case Refusal::kProgress:
      return TopicId::kLearningProgress;
    case Refusal::kStats:
      return TopicId::kRegionStats;
  }
  return TopicId::kRegionSplit;
}

}  // namespace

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
    decider_ = std::make_unique<Decider>(config_.policy, config_.progress, spec, config_.seed,
                                         mode_ == Mode::kLockstep);
    spec_ = std::move(spec);
    steps_ = steps;
    spdlog::info("world spec '{}': deciding {} steps", spec_->name, steps_);
  });
}

void Selector::TakeStatus() {
  status_reader_.TakeAll([&](const iac_msgs_ServiceStatus& m, const dds_sample_info_t&) {
    if (started_ || dds::View(m.run_id) != run_id_ || dds::View(m.role) != dds::kWorldBridge)
      return;
    const std::string_view state = dds::View(m.state);
    // The world's step is the command it waits for once the run is on.
    if (state == "running" || state == "done") world_step_ = m.step;
  });
}

void Selector::CheckFits(const StatsRecord& r) const {
  if (r.mean_outcome.size() != spec_->sensor_dim()) {
    throw dds::SampleError("mean_outcome has " + std::to_string(r.mean_outcome.size()) +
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
      const auto visits = dds::Values(m.policy_visits);
      SensorIn in{m.step, m.policy_draws, std::vector<float>(v.begin(), v.end()),
                  std::vector<std::uint64_t>(visits.begin(), visits.end())};
      if (!started_) {
        // The S(k) to start at: S(0), or the latest the world kept while the
        // selector was away.
        early_sensors_.push_back(std::move(in));
        return;
      }
      if (in.step < resumed_at_) return;  // history delivered after the resume
      OnSensors(std::move(in));
    } catch (const std::invalid_argument& e) {
      Refuse(TopicId::kSensorState, m.step, e.what());
    }
  });
}

void Selector::OnSensors(SensorIn in) {
  const std::uint64_t t = decider_->next_step();
  const bool in_flight = decider_->in_flight();
  if (in.step < t || (in.step == t && in_flight)) throw dds::SampleError("stale");
  if (in.step > t + 1 || (mode_ == Mode::kFree && in.step > t)) {
    throw dds::SampleError("ahead of the run: the selector is at step " + std::to_string(t));
  }
  spec_->CheckSensors(in.values);
  if (sensors_.count(in.step)) throw dds::SampleError("duplicate sensor state");
  sensors_.emplace(in.step, std::move(in.values));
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
        early_.splits.push_back(s);
        return;
      }
      if (Historical(s.step)) return;
      OnSplit(s);
    } catch (const std::invalid_argument& e) {
      Refuse(TopicId::kRegionSplit, m.step, e.what());
    }
  });
}

void Selector::OnSplit(const SplitEvent& s) {
  dds::CheckSplitFits(s, *spec_);
  if (free_) {
    free_->AddSplit(s);
  } else {
    assembler_.AddSplit(s, decider_->partition());
  }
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
      const ProgressRecord r{m.step, ProgressUpdate{m.region, m.progress, m.mean_error, m.errors},
                             m.step_error, m.step_region, m.split};
      if (!started_) {
        // What a resume rebuilds the table from: the newest of each region.
        if (!early_.AddProgress(m.region, r)) {
          throw dds::SampleError("not newer than the progress of region " +
                                 std::to_string(m.region) + " already in");
        }
        return;
      }
      if (Historical(r.step)) return;
      OnProgress(m.region, r);
    } catch (const std::invalid_argument& e) {
      Refuse(TopicId::kLearningProgress, m.step, e.what());
    }
  });
}

void Selector::OnProgress(RegionId region, const ProgressRecord& r) {
  if (free_) {
    free_->AddProgress(region, r);
  } else {
    assembler_.AddProgress(region, r, decider_->partition());
  }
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
      StatsRecord r{m.step, std::vector<float>(mean.begin(), mean.end())};
      if (!started_) {
        if (!early_.AddStats(m.region, std::move(r))) {
          throw dds::SampleError("not newer than the statistics of region " +
                                 std::to_string(m.region) + " already in");
        }
        return;
      }
      if (Historical(r.step)) return;
      OnStats(m.region, std::move(r));
    } catch (const std::invalid_argument& e) {
      Refuse(TopicId::kRegionStats, m.step, e.what());
    }
  });
}

void Selector::OnStats(RegionId region, StatsRecord r) {
  CheckFits(r);
  if (free_) {
    free_->AddStats(region, r.step, std::move(r.mean_outcome));
  } else {
    assembler_.AddStats(region, r.step, std::move(r.mean_outcome), decider_->partition());
  }
}

void Selector::Advance() {
  if (!decider_ || state() == "starting" || state() == "done") return;
  for (;;) {
    const std::uint64_t t = decider_->next_step();
    if (!decider_->in_flight()) {
      if (steps_ != 0 && t >= steps_) {
        SetState("done");
        return;
      }
      if (!sensors_.count(t)) return;
      Decide();
      continue;
    }
    std::vector<Refusal> refused;
    const auto outcome = assembler_.TryComplete(refused);
    if (!outcome) return;
    decider_->Apply(*outcome);
    RefuseAll(refused);
    set_step(decider_->next_step());
  }
}

void Selector::AdvanceFree() {
  if (!decider_ || state() == "starting" || state() == "done") return;
  std::vector<Refusal> refused;
  free_->ApplySplits(refused);
  RefuseAll(refused);
  const std::uint64_t t = decider_->next_step();
  if (steps_ != 0 && t >= steps_) {
    if (free_->Done(steps_)) {
      // deploy/bench-stack reads this line.
      spdlog::info("free-running: {} decisions, progress age mean {:.1f}, max {} steps",
                   free_->decisions(), free_->mean_age(), free_->max_age());
      SetState("done");
    }
    return;
  }
  if (sensors_.count(t)) Decide();
}

void Selector::Decide() {
  const std::uint64_t t = decider_->next_step();
  const std::vector<float> s = std::move(sensors_.at(t));
  sensors_.erase(t);
  if (free_) {
    const Decision& d = free_->Decide(s);
    Publish(d, t, free_->progress_age());
    set_step(decider_->next_step());  // nothing to wait for but S(t+1)
  } else {
    const Decision& d = decider_->Decide(t, s);
    assembler_.Begin(t, d.region);
    Publish(d, t, 0);
  }
  if (state() == "ready") SetState("running");
}

void Selector::Publish(const Decision& d, std::uint64_t step, std::uint64_t age) {
  // What a restarted selector resumes its policy from (the world echoes both
  // in SensorState(t+1)).
  const std::vector<std::uint64_t> visits = decider_->policy().Visits();
  iac_msgs_MotorCommand m{};
  m.run_id = dds::Str(run_id_);
  m.step = step;
  m.values = dds::FloatSeq(d.action);
  m.greedy = d.greedy;
  m.region = d.region;
  m.expected_reward = d.expected_reward;
  m.progress_age = age;  // completed steps whose progress the decision did not see
  m.policy_draws = decider_->policy().rng().draws();
  m.policy_visits = dds::U64Seq(visits);
  set_progress_age(age);
  command_writer_.Write(m);
  CountPublished();
}

void Selector::RefuseAll(const std::vector<Refusal>& refused) {
  for (const Refusal& r : refused) Refuse(TopicOf(r.part), r.step, r.why);
}

}  // namespace iac::svc
