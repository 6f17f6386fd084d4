// The world bridge (docs/architecture.md): hosts a simulated world (the toy room or the
// playground, as the experiment config says), declares its WorldSpec, and in
// lockstep executes one MotorCommand per step: on M(t) it acts, then
// publishes the Transition (SM(t), S(t+1)) and the next SensorState. It starts
// the run (publishes S(0)) only once every service of the stack reports ready.
//
// SensorState is TRANSIENT_LOCAL (the latest kept for late joiners) and
// echoes the policy_draws and policy_visits of the command just executed: a
// selector that was
// killed and started again learns from it which command the world waits for
// and where its generator was. The world simply keeps waiting meanwhile; a
// command for a step already executed is refused and counted.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/dds/service.h"
#include "common/worlds/world.h"

namespace iac::svc {

class WorldBridge final : public dds::Service {
 public:
  // Hosts MakeWorld(config), Reset(config.seed).
  WorldBridge(const dds::ServiceOptions& opts, const Experiment& config);
  // Hosts `world` (not yet Reset): tests and robot adapters bring their own.
  WorldBridge(const dds::ServiceOptions& opts, const Experiment& config,
              std::unique_ptr<World> world);

  // The next step to execute.
  std::uint64_t step() const { return t_; }

 protected:
  void Poll() override;
  // What the run waits for from a peer now (docs/architecture.md, "No silent hang").
  std::optional<dds::Awaited> Awaiting() const override;

 private:
  void TakeStatus();
  // Takes every command: executes the one for step t_, refuses the others.
  void TakeCommands();
  // Throws SampleError unless `m` is this run's command for step t_ with an
  // action the world's spec accepts.
  void CheckCommand(const iac_msgs_MotorCommand& m) const;
  // Acts (SM(t) kept for the transition); the world may refuse the action
  // (std::invalid_argument) before it changes.
  void Execute(const iac_msgs_MotorCommand& m);
  void Execute(std::span<const float> action, std::uint64_t policy_draws,
               std::span<const std::uint64_t> policy_visits);
  // --recover-from: executes the recorded commands again, checking each
  // transition against the recorded one; the transitions not recorded and
  // the current sensor state are published once ready.
  void Recover();
  // Publishes the Transition (SM(t), S(t+1)) of step t_.
  void PublishTransition();
  void WriteTransition(std::uint64_t step, const std::vector<float>& sm,
                       const std::vector<float>& s_next);
  // Logs the run's rate and reports done.
  void FinishRun();
  void MaybeStart();
  void PublishSensors();
  bool PeersReady() const;

  std::unique_ptr<World> world_;
  std::uint64_t steps_;
  dds::Topic<iac_msgs_WorldSpec> spec_topic_;
  dds::Writer<iac_msgs_WorldSpec> spec_writer_;
  dds::Topic<iac_msgs_SensorState> sensor_topic_;
  dds::Writer<iac_msgs_SensorState> sensor_writer_;
  dds::Topic<iac_msgs_Transition> transition_topic_;
  dds::Writer<iac_msgs_Transition> transition_writer_;
  dds::Topic<iac_msgs_MotorCommand> command_topic_;
  dds::Reader<iac_msgs_MotorCommand> command_reader_;
  dds::Reader<iac_msgs_ServiceStatus> status_reader_;

  std::map<dds::Role, dds::State> peer_state_;        // role -> its latest state
  std::map<std::string, dds::State> instance_state_;  // "predictor-K" -> its latest state
  std::map<std::string, std::int32_t> peer_pid_;      // service name -> its process id
  bool started_ = false;
  std::chrono::steady_clock::time_point run_start_{};
  std::uint64_t t_ = 0;
  std::vector<float> s_, sm_, s_next_;
  bool recovered_ = false;  // publishes republish_ once ready
  // The last kRepublish transitions (sm, s_next) of a recovery, sent again:
  // the recorder may hold one a peer missed; the predictor drops equal copies.
  static constexpr std::size_t kRepublish = 64;
  std::deque<std::pair<std::vector<float>, std::vector<float>>> republish_;
  std::uint64_t republish_from_ = 0;          // the step of republish_[0]
  std::uint64_t policy_draws_ = 0;            // of the last command executed
  std::vector<std::uint64_t> policy_visits_;  // of the last command executed
};

}  // namespace iac::svc
