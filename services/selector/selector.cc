#include "services/selector/selector.h"

#include <spdlog/spdlog.h>

#include <stdexcept>
#include <variant>

#include "common/dds/convert.h"

namespace iac::svc {

using dds::TopicId;

namespace {
// The topic of each Refusal::Part.
constexpr TopicId kTopicOf[] = {TopicId::kRegionSplit, TopicId::kLearningProgress,
                                TopicId::kRegionStats, TopicId::kSensorState};
}  // namespace

Selector::Selector(const dds::ServiceOptions& opts, const Experiment& config, Mode mode)
    : Service(dds::Role::kSelector, opts, config),
      mode_(mode),
      spec_in_(Subscribe<iac_msgs_WorldSpec>()),
      sensor_in_(Subscribe<iac_msgs_SensorState>()),
      split_in_(Subscribe<iac_msgs_RegionSplit>()),
      progress_in_(Subscribe<iac_msgs_LearningProgress>()),
      stats_in_(Subscribe<iac_msgs_RegionStats>()),
      command_topic_(dds::MakeTopic<iac_msgs_MotorCommand>(participant_)),
      command_writer_(AddWriter(command_topic_)),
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

std::optional<dds::Awaited> Selector::Awaiting() const {
  if (!decider_ || !started_) return std::nullopt;
  const std::uint64_t t = decider_->next_step();
  const std::string at = " of step " + std::to_string(t);
  if (decider_->in_flight()) {
    const auto m = assembler_.Missing();
    if (!m) return std::nullopt;
    const dds::Role peer =
        m->first == Refusal::kProgress ? dds::Role::kAssessor : dds::Role::kPredictor;
    return dds::Awaited{peer, m->second + at};
  }
  if ((steps_ != 0 && t >= steps_) || sensors_.Has(t)) return std::nullopt;
  return dds::Awaited{dds::Role::kWorldBridge, "the sensor state" + at};
}

void Selector::TakeSpec() {
  TakeWorldSpec(spec_in_.reader, spec_, steps_, [&](WorldSpec spec, std::uint64_t steps) {
    // Seeded as iac::Runner seeds it: Rng(seed, 2).
    decider_ = std::make_unique<Decider>(config_.policy, config_.progress, spec, config_.seed,
                                         mode_ == Mode::kLockstep);
    spec_ = std::move(spec);
    steps_ = steps;
    spdlog::info("world spec '{}': deciding {} steps", spec_->name, steps_);
  });
}

void Selector::TakeStatus() {
  status_reader_.TakeAll([&](const iac_msgs_ServiceStatus& m, const dds_sample_info_t& info) {
    if (!StatusFromRun(status_reader_, info, m)) return;
    if (started_ || dds::RoleOf(m) != dds::Role::kWorldBridge) return;
    const dds::State state = dds::StateOf(m);
    // The world's step is the command it waits for once the run is on.
    if (state == dds::State::kRunning || state == dds::State::kWaiting ||
        state == dds::State::kDone) {
      start_.SetWorldStep(m.step);
    }
  });
}

template <class M, class Early, class On>
void Selector::Intake(Input<M>& in, TopicId topic, Early early, On on) {
  TakeChecked(in, topic, [&](const M& m) {
    if (!started_) {
      early(m);  // kept for the start (a resume needs the history)
    } else if (!Historical(m.step)) {
      on(m);
    }
  });
}

void Selector::TakeSensors() {
  auto in = [](const iac_msgs_SensorState& m) {
    const auto v = dds::Values(m.values);
    const auto visits = dds::Values(m.policy_visits);
    return SensorRecord{m.step, m.policy_draws, std::vector<float>(v.begin(), v.end()),
                        std::vector<std::uint64_t>(visits.begin(), visits.end())};
  };
  Intake(
      sensor_in_, TopicId::kSensorState,
      [&](const iac_msgs_SensorState& m) { start_.AddSensors(in(m)); },
      [&](const iac_msgs_SensorState& m) {
        if (m.step < resumed_at_) return;  // history after the resume
        sensors_.Add(*decider_, mode_ == Mode::kLockstep, m.step, in(m).values);
      });
}

void Selector::TakeSplits() {
  Intake(
      split_in_, TopicId::kRegionSplit,
      [&](const iac_msgs_RegionSplit& m) {
        if (!RepeatsTaken(split_copies_, m))
          start_.history().splits.push_back(dds::ToSplitEvent(m));
      },
      [&](const iac_msgs_RegionSplit& m) {
        if (!RepeatsTaken(split_copies_, m)) OnSplit(dds::ToSplitEvent(m));
      });
}

void Selector::OnSplit(const SplitEvent& s) {
  dds::CheckSplitFits(s, *spec_);
  results_->AddSplit(s);
}

void Selector::TakeProgress() {
  Intake(
      progress_in_, TopicId::kLearningProgress,
      [&](const iac_msgs_LearningProgress& m) {
        start_.history().AddProgress(m.region, dds::ToProgressRecord(m));
      },
      [&](const iac_msgs_LearningProgress& m) {
        results_->AddProgress(m.region, dds::ToProgressRecord(m));
      });
}

void Selector::TakeStats() {
  Intake(
      stats_in_, TopicId::kRegionStats,
      [&](const iac_msgs_RegionStats& m) {
        if (!RepeatsTaken(stats_copies_, m))
          start_.history().AddStats(m.region, dds::ToStatsRecord(m));
      },
      [&](const iac_msgs_RegionStats& m) {
        if (!RepeatsTaken(stats_copies_, m)) OnStats(m.region, dds::ToStatsRecord(m));
      });
}

void Selector::OnStats(RegionId region, StatsRecord r) {
  CheckOutcomeFits(r.mean_outcome, *spec_);
  results_->AddStats(region, std::move(r));
}

void Selector::Advance() {
  if (!decider_ || state() == dds::State::kStarting || state() == dds::State::kDone) return;
  for (;;) {
    const std::uint64_t t = decider_->next_step();
    if (decider_->in_flight()) {
      std::vector<Refusal> refused;
      const auto outcome = assembler_.TryComplete(refused);
      if (!outcome) return;
      decider_->Apply(*outcome);
      RefuseAll(refused);
      set_step(decider_->next_step());
    } else if (steps_ != 0 && t >= steps_) {
      return SetState(dds::State::kDone);
    } else if (auto s = sensors_.Take(t)) {
      assembler_.Begin(t, decider_->Decide(t, *s).region, decider_->partition());
      Publish(decider_->decision(), t, 0);
    } else {
      return;
    }
  }
}

void Selector::AdvanceFree() {
  if (!decider_ || state() == dds::State::kStarting || state() == dds::State::kDone) return;
  std::vector<Refusal> refused;
  free_->ApplySplits(refused);
  RefuseAll(refused);
  const std::uint64_t t = decider_->next_step();
  if (steps_ == 0 || t < steps_) {
    if (auto s = sensors_.Take(t)) {
      Publish(free_->Decide(*s), t, free_->progress_age());
      set_step(decider_->next_step());  // nothing to wait for but S(t+1)
    }
  } else if (free_->Done(steps_)) {
    // deploy/bench-stack reads this line.
    spdlog::info("free-running: {} decisions, progress age mean {:.1f}, max {} steps",
                 free_->decisions(), free_->mean_age(), free_->max_age());
    SetState(dds::State::kDone);
  }
}

void Selector::Publish(const Decision& d, std::uint64_t step, std::uint64_t age) {
  // The policy's state goes with the command: the world echoes it in
  // SensorState(t+1), where a restarted selector resumes from.
  const Policy& policy = decider_->policy();
  const std::vector<std::uint64_t> visits = policy.Visits();
  command_writer_.Write(dds::ToCommand(d, run_id_, step, age, policy.draws(), visits));
  set_progress_age(age);
  CountPublished();
  if (state() == dds::State::kReady) SetState(dds::State::kRunning);
}

void Selector::RefuseAll(const std::vector<Refusal>& refused) {
  for (const Refusal& r : refused) Refuse(kTopicOf[r.part], r.step, r.why);
}

}  // namespace iac::svc
