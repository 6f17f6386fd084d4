#include "services/predictor/predictor.h"

#include <spdlog/spdlog.h>

#include "common/config/config.h"
#include "common/dds/convert.h"
#include "common/dds/raw.h"
#include "common/dds/shard_wire.h"
#include "services/recovery/recorded.h"

namespace iac::svc {

using dds::TopicId;

namespace {
// Outputs of the last recorded steps published again after a recovery: the
// recorder may hold a sample a peer missed. Peers drop equal copies.
constexpr std::uint64_t kRepublish = 64;
}  // namespace

Predictor::Predictor(const dds::ServiceOptions& opts, const Experiment& config, ShardLayout layout,
                     bool joins, SnapshotOptions snapshots)
    : Service(dds::Role::kPredictor, opts, config),
      layout_(layout),
      joins_(joins),
      spec_topic_(dds::MakeTopic<iac_msgs_WorldSpec>(participant_)),
      spec_reader_(AddReader(spec_topic_)),
      transition_topic_(dds::MakeTopic<iac_msgs_Transition>(participant_)),
      transition_reader_(AddReader(transition_topic_)),
      error_topic_(dds::MakeTopic<iac_msgs_PredictionError>(participant_)),
      error_writer_(AddWriter(error_topic_)),
      split_topic_(dds::MakeTopic<iac_msgs_RegionSplit>(participant_)),
      split_writer_(AddWriter(split_topic_)),
      stats_topic_(dds::MakeTopic<iac_msgs_RegionStats>(participant_)),
      stats_writer_(AddWriter(stats_topic_)),
      handover_topic_(dds::MakeTopic<iac_msgs_RegionHandover>(participant_)),
      handover_writer_(AddWriter(handover_topic_)),
      membership_topic_(dds::MakeTopic<iac_msgs_PredictorMembership>(participant_)) {
  if (const auto e = Invalid(layout, joins)) throw ConfigError(e->field, e->reason);
  if (layout.count != opts.predictors) {
    throw ConfigError("shard", "a layout of " + std::to_string(layout.count) +
                                   " instances in a run of --predictors " +
                                   std::to_string(opts.predictors));
  }
  if (sharded()) {
    // Only the other instances' samples (the shard knows its own).
    peer_errors_.emplace(AddReader(error_topic_, true));
    peer_splits_.emplace(AddReader(split_topic_, true));
    peer_handovers_.emplace(AddReader(handover_topic_, true));
    membership_reader_.emplace(AddReader(membership_topic_, true));
    membership_writer_.emplace(AddWriter(membership_topic_));
  }
  RequireReaders(error_writer_, TopicId::kPredictionError);
  RequireReaders(split_writer_, TopicId::kRegionSplit);
  RequireReaders(stats_writer_, TopicId::kRegionStats);
  if (sharded()) RequireReaders(handover_writer_, TopicId::kRegionHandover);  // else never written
  // --batch-ms (free-running): many results a packet; but the other
  // instances wait for the errors and splits (docs/distribution.md).
  if (!sharded()) {
    Defer(split_writer_);
    Defer(error_writer_);
  }
  Defer(stats_writer_);
  snap_ = std::move(snapshots);
  StartSnapshots();
}

void Predictor::Poll() {
  TakeSpec();
  if (!shard_) return;  // the peers' samples wait in their readers
  if (!pending_.empty() || !pending_splits_.empty()) {
    if (state() == dds::State::kStarting) return;  // the transitions wait in their reader
    for (const OwnedSplit& sp : pending_splits_) PublishSplit(sp);
    for (const auto& [region, st] : pending_stats_) PublishStats(st);
    for (const ShardOutput& out : pending_) Publish(out);
    pending_.clear();
    pending_splits_.clear();
    pending_stats_.clear();
  }
  TakeTransitions();
  TakePeers();
  Membership();
  shard_->Advance([&](const ShardOutput& out) { Publish(out); });
  Membership();  // a pause or a change applied may have something to say
  if (shard_->left()) return Depart();
  set_step(shard_->next_step());
  MaybeSnapshot();
  Report();
}

void Predictor::Membership() {
  if (!membership_) return;
  if (leave_.exchange(false)) {
    if (!shard_->joined() || state() == dds::State::kDone) {
      spdlog::warn("SIGUSR1: nothing to leave ({})", shard_->joined() ? "done" : "not joined yet");
    } else {
      membership_->RequestLeave();
    }
  }
  Take(*membership_reader_, TopicId::kPredictorMembership,
       [&](const iac_msgs_PredictorMembership& m) { membership_->Take(dds::ToMembership(m)); });
  for (const auto& msg : membership_->Poll(std::chrono::steady_clock::now())) {
    membership_writer_->Write(dds::MembershipSample(msg, run_id_));
    CountPublished();
  }
}

void Predictor::Depart() {
  if (state() == dds::State::kDone) return;
  const std::vector<Handover> gone = shard_->TakeDeparting();
  std::uint64_t rows = 0;
  for (const Handover& h : gone) {
    handover_writer_.Write(dds::HandoverSample(h, run_id_).sample);
    CountPublished();
    rows += h.state.rows.size() / (spec_->sm_dim() + spec_->sensors.size());
  }
  // Once its peers have them: an instance that leaves loses nothing.
  const bool acked = handover_writer_.WaitForAcks(std::chrono::seconds(5)) &&
                     membership_writer_->WaitForAcks(std::chrono::seconds(5));
  if (!acked) spdlog::warn("not every reader acknowledged the hand-overs within 5 s");
  const MemberChange& c = shard_->changes().back();
  spdlog::info("left before step {} (change {}): handed {} regions ({} exemplars) over", c.step,
               c.epoch, gone.size(), rows);
  SetState(dds::State::kDone);
}

void Predictor::Report() {
  const std::uint64_t next = shard_->next_step();
  const Learner& l = shard_->learner();
  if (next / kReportEvery > reported_) {
    reported_ = next / kReportEvery;
    spdlog::info("at step {}: {} exemplars in {} of {} leaf regions, {} bytes of learning state",
                 next, l.exemplar_count(), l.held_leaves(), l.partition().leaf_count(),
                 l.MemoryBytes());
  }
  if (steps_ != 0 && next == steps_ && state() != dds::State::kDone) {
    spdlog::info(
        "learnt {} steps; keeps {} exemplars in {} of {} leaf regions ({} bytes of learning state)",
        steps_, l.exemplar_count(), l.held_leaves(), l.partition().leaf_count(), l.MemoryBytes());
    SetState(dds::State::kDone);
  }
}

std::optional<dds::Awaited> Predictor::Awaiting() const {
  if (!shard_ || (steps_ != 0 && shard_->next_step() >= steps_)) return std::nullopt;
  if (membership_) {
    if (const auto b = membership_->Blocker()) return dds::Awaited{dds::Role::kPredictor, *b};
  }
  if (const auto b = shard_->Blocker()) return dds::Awaited{dds::Role::kPredictor, *b};
  return dds::Awaited{dds::Role::kWorldBridge,
                      "the transition of step " + std::to_string(shard_->next_step())};
}

void Predictor::TakeSpec() {
  TakeWorldSpec(spec_reader_, spec_, steps_, [&](WorldSpec spec, std::uint64_t steps) {
    // The config's parameters with the world's dimensions; a parameter that
    // does not fit the spec is a bad config, not a bad sample.
    shard_ = joins_ ? std::make_unique<Shard>(spec, config_.expert, config_.regions,
                                              config_.progress, layout_, Shard::Joining{})
                    : std::make_unique<Shard>(spec, config_.expert, config_.regions,
                                              config_.progress, layout_);
    if (sharded()) {
      membership_ = std::make_unique<MembershipAgent>(*shard_, layout_.index, layout_.count, joins_,
                                                      std::chrono::steady_clock::now());
    }
    spec_ = std::move(spec);
    steps_ = steps;
    spdlog::info(
        "world spec '{}': SM has {} dimensions; learning {} steps as instance {} of {} ({} "
        "replica(s) a region)",
        spec_->name, spec_->sm_dim(), steps_, layout_.index, layout_.count, layout_.replicas);
    if (!opts_.recover_from.empty()) Recover();
  });
}

void Predictor::Recover() {
  const auto t0 = std::chrono::steady_clock::now();
  const RecordedRun run = ReadRunToRecover(opts_.recover_from, run_id_);
  const double read = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::uint64_t n =
      RecordedRun::RequireContiguous(run.transitions, "transition", opts_.recover_from);
  const std::uint64_t known = run.errors.empty() ? 0 : run.errors.rbegin()->first + 1;
  const std::uint64_t from = known > kRepublish ? known - kRepublish : 0;
  // A snapshot before `from`: the outputs from `from` on are relearnt, to publish again.
  const std::uint64_t start = snap_writer_ ? LoadSnapshot(std::min(from, n)) : 0;
  for (const auto& [step, t] : run.transitions) {
    if (step >= start) shard_->AddTransition(step, t.sm, t.s_next);
    if (step + kTransitionCopies >= n) {
      transition_copies_.Check(step, dds::TransitionDigest(t.sm, t.s_next));
    }
  }
  if (sharded()) FeedRecordedPeers(run);
  std::uint64_t checked = 0;
  const auto keep = [&](const ShardOutput& out) {
    const LearnResult& r = out.result;
    const auto it = run.errors.find(out.outcome.step);
    if (it != run.errors.end()) {
      const RecordedError& e = it->second;
      if (e.region != r.region || e.error != r.error || e.progress != r.progress ||
          e.mean_error != r.mean_error || e.caused_split != r.split.has_value()) {
        throw std::runtime_error("recovery diverged at step " + std::to_string(out.outcome.step) +
                                 ": the relearnt error differs from the recorded one");
      }
      ++checked;
    }
    if (out.outcome.step >= from) {
      pending_.push_back(out);
      return;
    }
    if (r.split) pending_splits_.push_back({*r.split, out.left_owners, out.right_owners});
    for (std::size_t i = 0; i < out.outcome.updates.size(); ++i) {
      Stats st = StatsOf(out, i);
      pending_stats_[st.region] = std::move(st);
    }
  };
  try {
    shard_->Advance(keep);
  } catch (const std::invalid_argument& e) {  // a split's owners differ from the recorded ones
    throw std::runtime_error(std::string("recovery diverged: ") + e.what());
  }
  set_step(shard_->next_step());
  if (snap_.every != 0) next_snapshot_ = (shard_->next_step() / snap_.every + 1) * snap_.every;
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  spdlog::info(
      "recovered from {} in {:.2f} s: relearnt {} transitions, {} errors equal the recorded "
      "ones, from {}; publishing again from step {} ({} steps), and before it {} splits and the "
      "statistics of {} regions (the reading of the recording took {:.2f} s)",
      opts_.recover_from, secs, n - start, checked,
      start == 0 ? std::string("step 0") : "the snapshot before step " + std::to_string(start),
      from, pending_.size(), pending_splits_.size(), pending_stats_.size(), read);
}

void Predictor::FeedRecordedPeers(const RecordedRun& run) {
  // The changes of the instances first: the steps learnt after them depend on them.
  for (const auto& bytes : run.membership) {
    dds::DecodedSample d(&iac_msgs_PredictorMembership_desc, bytes);
    membership_->Take(dds::ToMembership(d.as<iac_msgs_PredictorMembership>()));
  }
  // Splits before outcomes: an outcome that says "split" is known with its split.
  for (const auto& [step, split] : run.splits) {
    const auto& [left, right] = run.split_owners.at(step);
    shard_->AddSplit(split, left, right);
  }
  for (const auto& bytes : run.handovers) {
    dds::DecodedSample d(&iac_msgs_RegionHandover_desc, bytes);
    shard_->AddHandover(dds::ToHandover(d.as<iac_msgs_RegionHandover>(), *spec_));
  }
  for (const auto& [step, e] : run.errors) shard_->AddOutcome(step, e.region, e.caused_split);
}

template <class T, class Fn>
void Predictor::Take(dds::Reader<T>& reader, TopicId topic, Fn fn) {
  reader.TakeAll([&](const T& m, const dds_sample_info_t& info) {
    if (!FromRun(reader, info, topic)) return;
    CountReceived();
    try {
      dds::CheckRun(m.run_id, run_id_);
      fn(m);
    } catch (const std::invalid_argument& e) {  // SampleError, or the shard's own refusal
      Refuse(topic, m.step, e.what());
    }
  });
}

void Predictor::TakeTransitions() {
  Take(transition_reader_, TopicId::kTransition, [&](const iac_msgs_Transition& m) {
    dds::CheckTransition(m, *spec_);
    if (m.step < shard_->queued_up_to()) {
      // A restarted world bridge sends its last transitions again (a peer
      // may lack one the recorder holds): an equal copy is dropped.
      if (transition_copies_.Check(m.step, dds::Digest(m)) == dds::CopyFilter::Seen::kCopy) return;
      throw std::invalid_argument("transition of step " + std::to_string(m.step) +
                                  " differs from the one taken, or is older than the last " +
                                  std::to_string(kTransitionCopies) + " taken");
    }
    shard_->AddTransition(m.step, dds::Values(m.sm), dds::Values(m.s_next));
    transition_copies_.Check(m.step, dds::Digest(m));
  });
}

void Predictor::TakePeers() {
  if (!sharded()) return;
  // Splits before errors: an error that says "split" is known with its split.
  Take(*peer_splits_, TopicId::kRegionSplit, [&](const iac_msgs_RegionSplit& m) {
    const SplitEvent s = dds::ToSplitEvent(m);
    dds::CheckSplitFits(s, *spec_);
    shard_->AddSplit(s, dds::LeftOwners(m), dds::RightOwners(m));
  });
  Take(*peer_handovers_, TopicId::kRegionHandover,
       [&](const iac_msgs_RegionHandover& m) { shard_->AddHandover(dds::ToHandover(m, *spec_)); });
  Take(*peer_errors_, TopicId::kPredictionError, [&](const iac_msgs_PredictionError& m) {
    shard_->AddOutcome(m.step, m.region, m.caused_split);
  });
}

void Predictor::Publish(const ShardOutput& out) {
  const LearnResult& r = out.result;
  const std::uint64_t step = out.outcome.step;
  if (state() == dds::State::kReady) SetState(dds::State::kRunning);
  // The split first, so that the assessor, which needs it to apply the error
  // that caused it, rarely has to wait.
  if (r.split) PublishSplit({*r.split, out.left_owners, out.right_owners});
  for (const Handover& h : out.handovers) {
    handover_writer_.Write(dds::HandoverSample(h, run_id_).sample);
    CountPublished();
  }
  iac_msgs_PredictionError e{};
  e.run_id = dds::Str(run_id_);
  e.step = step;
  e.region = r.region;
  e.error = r.error;
  e.progress = r.progress;
  e.mean_error = r.mean_error;
  e.caused_split = r.split.has_value();
  error_writer_.Write(e);
  CountPublished();
  for (std::size_t i = 0; i < out.outcome.updates.size(); ++i) PublishStats(StatsOf(out, i));
}

void Predictor::PublishSplit(const OwnedSplit& sp) {
  iac_msgs_RegionSplit s = dds::ToSample(sp.event, run_id_);
  if (sharded()) {
    s.left_owners = dds::U32Seq(sp.left);
    s.right_owners = dds::U32Seq(sp.right);
  }
  split_writer_.Write(s);
  CountPublished();
}

Predictor::Stats Predictor::StatsOf(const ShardOutput& out, std::size_t i) {
  const RegionUpdate& u = out.outcome.updates[i];
  return Stats{u.value.region, out.outcome.step, out.exemplars[i],
               std::vector<float>(u.mean_outcome.begin(), u.mean_outcome.end()),
               out.result.split ? 3u : 1u};
}

void Predictor::PublishStats(const Stats& st) {
  if (st.region >= stats_marks_.size()) stats_marks_.resize(st.region + 1, {0, 0, 0});
  stats_marks_[st.region] = {st.region, st.step, st.step_samples};
  iac_msgs_RegionStats s{};
  s.region = st.region;
  s.run_id = dds::Str(run_id_);
  s.step = st.step;
  s.exemplars = st.exemplars;
  s.mean_outcome = dds::FloatSeq(st.mean_outcome);
  s.step_samples = st.step_samples;
  stats_writer_.Write(s);
  CountPublished();
}

}  // namespace iac::svc
