#include "services/predictor/predictor.h"

#include <spdlog/spdlog.h>

#include "common/dds/convert.h"

namespace iac::svc {

using dds::TopicId;

Predictor::Predictor(const dds::ServiceOptions& opts, const Experiment& config)
    : Service(dds::Role::kPredictor, opts, config),
      spec_topic_(dds::MakeTopic<iac_msgs_WorldSpec>(participant_)),
      spec_reader_(AddReader(spec_topic_)),
      transition_topic_(dds::MakeTopic<iac_msgs_Transition>(participant_)),
      transition_reader_(AddReader(transition_topic_)),
      error_topic_(dds::MakeTopic<iac_msgs_PredictionError>(participant_)),
      error_writer_(dds::MakeWriter(participant_, error_topic_)),
      split_topic_(dds::MakeTopic<iac_msgs_RegionSplit>(participant_)),
      split_writer_(dds::MakeWriter(participant_, split_topic_)),
      stats_topic_(dds::MakeTopic<iac_msgs_RegionStats>(participant_)),
      stats_writer_(dds::MakeWriter(participant_, stats_topic_)) {
  RequireReaders(error_writer_, TopicId::kPredictionError);
  RequireReaders(split_writer_, TopicId::kRegionSplit);
  RequireReaders(stats_writer_, TopicId::kRegionStats);
  // --batch-ms (free-running): many results a packet.
  Defer(split_writer_);
  Defer(error_writer_);
  Defer(stats_writer_);
}

void Predictor::Poll() {
  TakeSpec();
  TakeTransitions();
}

std::optional<dds::Awaited> Predictor::Awaiting() const {
  if (!learner_ || (steps_ != 0 && next_step_ >= steps_)) return std::nullopt;
  return dds::Awaited{dds::Role::kWorldBridge,
                      "the transition of step " + std::to_string(next_step_)};
}

void Predictor::TakeSpec() {
  TakeWorldSpec(spec_reader_, spec_, steps_, [&](WorldSpec spec, std::uint64_t steps) {
    // The config's parameters with the world's dimensions; a parameter that
    // does not fit the spec is a bad config, not a bad sample.
    learner_ = std::make_unique<Learner>(spec, config_.expert, config_.regions, config_.progress);
    spec_ = std::move(spec);
    steps_ = steps;
    spdlog::info("world spec '{}': SM has {} dimensions; learning {} steps", spec_->name,
                 spec_->sm_dim(), steps_);
  });
}

void Predictor::TakeTransitions() {
  transition_reader_.TakeAll([&](const iac_msgs_Transition& m, const dds_sample_info_t&) {
    CountReceived();
    try {
      dds::CheckRun(m.run_id, run_id_);
      if (!learner_) throw dds::SampleError("no world spec yet");
      if (m.step != next_step_) {
        throw dds::SampleError("transition of step " + std::to_string(m.step) +
                               ", the learner expects step " + std::to_string(next_step_));
      }
      dds::CheckTransition(m, *spec_);
      Learn(m);
    } catch (const std::invalid_argument& e) {  // SampleError, or Learn's own refusal
      Refuse(TopicId::kTransition, m.step, e.what());
    }
  });
}

void Predictor::Learn(const iac_msgs_Transition& m) {
  const LearnResult r = learner_->Learn(dds::Values(m.sm), dds::Values(m.s_next), m.step);
  if (state() == dds::State::kReady) SetState(dds::State::kRunning);
  // The split first, so that the assessor, which needs it to apply the error
  // that caused it, rarely has to wait.
  if (r.split) {
    const iac_msgs_RegionSplit s = dds::ToSample(*r.split, run_id_);
    split_writer_.Write(s);
    CountPublished();
  }
  iac_msgs_PredictionError e{};
  e.run_id = dds::Str(run_id_);
  e.step = m.step;
  e.region = r.region;
  e.error = r.error;
  e.progress = r.progress;
  e.mean_error = r.mean_error;
  e.caused_split = r.split.has_value();
  error_writer_.Write(e);
  CountPublished();
  const std::uint32_t samples = r.split ? 3 : 1;
  PublishStats(r.region, m.step, samples);
  if (r.split) {
    PublishStats(r.split->left, m.step, samples);
    PublishStats(r.split->right, m.step, samples);
  }
  ++next_step_;
  set_step(next_step_);
  if (steps_ != 0 && next_step_ == steps_) SetState(dds::State::kDone);
}

void Predictor::PublishStats(RegionId id, std::uint64_t step, std::uint32_t step_samples) {
  const RegionValue& v = learner_->table().at(id);
  iac_msgs_RegionStats s{};
  s.region = id;
  s.run_id = dds::Str(run_id_);
  s.step = step;
  s.exemplars = learner_->exemplars(id).size();
  s.mean_outcome = dds::FloatSeq(v.mean_outcome);
  s.step_samples = step_samples;
  stats_writer_.Write(s);
  CountPublished();
}

}  // namespace iac::svc
