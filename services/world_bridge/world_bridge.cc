#include "services/world_bridge/world_bridge.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "common/dds/convert.h"
#include "services/recovery/recorded.h"

namespace iac::svc {

using dds::TopicId;

WorldBridge::WorldBridge(const dds::ServiceOptions& opts, const Experiment& config)
    : WorldBridge(opts, config, MakeWorld(config)) {}

WorldBridge::WorldBridge(const dds::ServiceOptions& opts, const Experiment& config,
                         std::unique_ptr<World> world)
    : Service(dds::Role::kWorldBridge, opts, config),
      world_(std::move(world)),
      steps_(config.steps),
      spec_topic_(dds::MakeTopic<iac_msgs_WorldSpec>(participant_)),
      spec_writer_(AddWriter(spec_topic_)),
      sensor_topic_(dds::MakeTopic<iac_msgs_SensorState>(participant_)),
      sensor_writer_(AddWriter(sensor_topic_)),
      transition_topic_(dds::MakeTopic<iac_msgs_Transition>(participant_)),
      transition_writer_(AddWriter(transition_topic_)),
      command_topic_(dds::MakeTopic<iac_msgs_MotorCommand>(participant_)),
      command_reader_(AddReader(command_topic_)),
      status_reader_(AddReader(status_topic_)) {
  world_->Reset(config.seed);
  const WorldSpec& spec = world_->spec();
  s_.resize(spec.sensor_dim());
  s_next_.resize(spec.sensor_dim());
  sm_.resize(spec.sm_dim());
  RequireReaders(sensor_writer_, TopicId::kSensorState);
  RequireReaders(transition_writer_, TopicId::kTransition);
  Defer(transition_writer_);  // --batch-ms: the selector does not wait for it
  // TRANSIENT_LOCAL: the predictor and the selector get it whenever they join.
  const dds::WorldSpecSample sample(spec, run_id_, steps_);
  spec_writer_.Write(sample.get());
  CountPublished();
  spdlog::info("world '{}' (seed {}): {} motors, {} sensors, {} steps", spec.name, config.seed,
               spec.motor_dim(), spec.sensor_dim(), steps_);
  if (!opts.recover_from.empty()) Recover();
}

void WorldBridge::Poll() {
  TakeStatus();
  if (recovered_ && state() == dds::State::kReady) {  // once the readers are matched
    SetState(dds::State::kRunning);
    for (std::size_t i = 0; i < republish_.size(); ++i) {
      WriteTransition(republish_from_ + i, republish_[i].first, republish_[i].second);
    }
    republish_.clear();
    if (t_ == steps_) {
      FinishRun();
    } else {
      PublishSensors();
    }
  }
  MaybeStart();
  TakeCommands();
}

void WorldBridge::TakeStatus() {
  status_reader_.TakeAll([&](const iac_msgs_ServiceStatus& m, const dds_sample_info_t& info) {
    if (!StatusFromRun(status_reader_, info, m)) return;  // another run's, or a stranger's
    const dds::Role role = dds::RoleOf(m);
    peer_state_[role] = dds::StateOf(m);
    if (role == dds::Role::kPredictor)
      instance_state_[std::string(dds::View(m.service))] = dds::StateOf(m);
    auto [pid, fresh] = peer_pid_.try_emplace(std::string(dds::View(m.service)), m.pid);
    if (!fresh && pid->second != m.pid) {
      // E.g. a selector that was killed and started again: it resumes from
      // the latest SensorState, the world just waits for its command.
      spdlog::info(
          "{} '{}' is a new process (pid {}, was {}), state {}; the world waits for "
          "the command of step {}",
          dds::ToString(role), dds::View(m.service), m.pid, pid->second,
          dds::ToString(dds::StateOf(m)), t_);
      pid->second = m.pid;
    }
  });
}

namespace {
bool Started(dds::State s) {
  return s == dds::State::kReady || s == dds::State::kRunning || s == dds::State::kDone;
}
}  // namespace

bool WorldBridge::PeersReady() const {
  for (const dds::Role role : stack()) {
    if (role == dds::Role::kWorldBridge) continue;
    const auto it = peer_state_.find(role);
    if (it == peer_state_.end() || !Started(it->second)) return false;
  }
  if (!InStack(dds::Role::kPredictor) || opts_.predictors < 2) return true;
  // Every instance of the set, not only the first heard: one that starts
  // learning before another's readers match it would leave that one without
  // its errors (docs/distribution.md).
  for (std::uint32_t k = 1; k <= opts_.predictors; ++k) {
    const auto it = instance_state_.find(std::string(dds::kPredictor) + "-" + std::to_string(k));
    if (it == instance_state_.end() || !Started(it->second)) return false;
  }
  return true;
}

void WorldBridge::MaybeStart() {
  if (started_ || state() != dds::State::kReady || !PeersReady()) return;
  started_ = true;
  SetState(dds::State::kRunning);
  if (steps_ == 0) {
    SetState(dds::State::kDone);
    return;
  }
  spdlog::info("every service of the stack is ready: starting the run");
  run_start_ = std::chrono::steady_clock::now();
  PublishSensors();
}

void WorldBridge::PublishSensors() {
  const auto now = world_->sensors();
  std::copy(now.begin(), now.end(), s_.begin());
  iac_msgs_SensorState m{};
  m.run_id = dds::Str(run_id_);
  m.step = t_;
  m.values = dds::FloatSeq(s_);
  m.policy_draws = policy_draws_;
  m.policy_visits = dds::U64Seq(policy_visits_);
  sensor_writer_.Write(m);
  CountPublished();
}

void WorldBridge::CheckCommand(const iac_msgs_MotorCommand& m) const {
  dds::CheckRun(m.run_id, run_id_);
  if (!started_) throw dds::SampleError("the run has not started");
  if (t_ >= steps_) throw dds::SampleError("the run is over");
  if (m.step < t_) {
    throw dds::SampleError("a second command for step " + std::to_string(m.step) +
                           ", already executed (the world waits for step " + std::to_string(t_) +
                           ")");
  }
  if (m.step != t_) {
    throw dds::SampleError("command for step " + std::to_string(m.step) +
                           ", the world waits for step " + std::to_string(t_));
  }
  try {
    world_->spec().CheckAction(dds::Values(m.values));
  } catch (const std::invalid_argument& e) {
    throw dds::SampleError(e.what());
  }
}

void WorldBridge::Execute(const iac_msgs_MotorCommand& m) {
  Execute(dds::Values(m.values), m.policy_draws, dds::Values(m.policy_visits));
}

void WorldBridge::Execute(std::span<const float> action, std::uint64_t policy_draws,
                          std::span<const std::uint64_t> policy_visits) {
  std::copy(action.begin(), action.end(), sm_.begin());
  std::copy(s_.begin(), s_.end(),
            sm_.begin() + static_cast<std::ptrdiff_t>(world_->spec().motor_dim()));
  world_->Act(action);
  policy_draws_ = policy_draws;
  policy_visits_.assign(policy_visits.begin(), policy_visits.end());
}

void WorldBridge::Recover() {
  const auto t0 = std::chrono::steady_clock::now();
  const RecordedRun run = ReadRunToRecover(opts_.recover_from, run_id_);
  const std::uint64_t n =
      RecordedRun::RequireContiguous(run.commands, "command", opts_.recover_from);
  std::uint64_t checked = 0, unrecorded = 0;
  for (const auto& [step, c] : run.commands) {
    if (step >= steps_) break;
    const auto now = world_->sensors();
    std::copy(now.begin(), now.end(), s_.begin());
    Execute(c.values, c.policy_draws, c.policy_visits);
    const auto next = world_->sensors();
    s_next_.assign(next.begin(), next.end());
    const auto t = run.transitions.find(step);
    if (t == run.transitions.end()) {
      ++unrecorded;
    } else if (t->second.sm != sm_ || t->second.s_next != s_next_) {
      throw std::runtime_error("recovery diverged at step " + std::to_string(step) +
                               ": the world's transition differs from the recorded one");
    } else {
      ++checked;
    }
    // The last ones, recorded or not, go out again: a writer killed in the
    // middle of a delivery may have reached the recorder and not a peer.
    republish_.emplace_back(sm_, s_next_);
    if (republish_.size() > kRepublish) republish_.pop_front();
    t_ = step + 1;
  }
  republish_from_ = t_ - republish_.size();
  started_ = true;
  recovered_ = true;
  set_step(t_);
  run_start_ = std::chrono::steady_clock::now();
  const double secs = std::chrono::duration<double>(run_start_ - t0).count();
  spdlog::info(
      "recovered from {} in {:.2f} s: executed {} commands again, {} transitions equal the "
      "recorded ones; publishing again the last {} transition(s) ({} unrecorded) and the sensor "
      "state of step {}",
      opts_.recover_from, secs, n, checked, republish_.size(), unrecorded, t_);
}

void WorldBridge::PublishTransition() {
  const auto next = world_->sensors();
  std::copy(next.begin(), next.end(), s_next_.begin());
  WriteTransition(t_, sm_, s_next_);
}

void WorldBridge::WriteTransition(std::uint64_t step, const std::vector<float>& sm,
                                  const std::vector<float>& s_next) {
  iac_msgs_Transition tr{};
  tr.run_id = dds::Str(run_id_);
  tr.step = step;
  tr.sm = dds::FloatSeq(sm);
  tr.s_next = dds::FloatSeq(s_next);
  transition_writer_.Write(tr);
  CountPublished();
}

void WorldBridge::FinishRun() {
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start_).count();
  // deploy/bench-stack reads this line.
  spdlog::info("run complete: {} steps in {:.3f} s, {:.1f} steps/s", t_, secs,
               secs > 0 ? static_cast<double>(t_) / secs : 0.0);
  SetState(dds::State::kDone);
}

std::optional<dds::Awaited> WorldBridge::Awaiting() const {
  if (!started_ || t_ >= steps_) return std::nullopt;
  return dds::Awaited{dds::Role::kSelector, "the motor command of step " + std::to_string(t_)};
}

void WorldBridge::TakeCommands() {
  command_reader_.TakeAll([&](const iac_msgs_MotorCommand& m, const dds_sample_info_t& info) {
    if (!FromRun(command_reader_, info, TopicId::kMotorCommand)) return;
    CountReceived();
    try {
      CheckCommand(m);
      Execute(m);
    } catch (const std::invalid_argument& e) {  // SampleError, or the world's own refusal
      Refuse(TopicId::kMotorCommand, m.step, e.what());
      return;
    }
    PublishTransition();
    ++t_;
    set_step(t_);
    PublishSensors();
    if (t_ == steps_) FinishRun();
  });
}

}  // namespace iac::svc
