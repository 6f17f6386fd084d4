// The predictor-and-region service (docs/architecture.md): wraps iac::Shard,
// one Learner's share of the regions (all of them with one instance; see
// docs/distribution.md for N instances with R replicas). For each Transition
// (SM(t), S(t+1)) in a region it keeps, it measures the error of the region's
// expert, learns the exemplar, and publishes the RegionSplit if criterion C1
// split the region, the RegionHandover of a child that goes to other
// instances, the PredictionError, and the RegionStats of the regions it
// changed. Region ids are global to the run.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "common/dds/service.h"
#include "common/iac/shard.h"
#include "common/snapshot/writer.h"
#include "services/predictor/membership.h"

namespace iac::svc {

struct RecordedRun;

// --snapshot-dir and --snapshot-every (docs/distribution.md, "Snapshots").
struct SnapshotOptions {
  // Steps between two snapshots: each costs a copy of the learning state
  // on the step loop (about 5 ms at 200,000 exemplars) and a write off it;
  // a restart relearns at most twice as many steps (docs/distribution.md).
  static constexpr std::uint64_t kDefaultEvery = 10000;
  std::filesystem::path dir;  // empty: no snapshots
  std::uint64_t every = kDefaultEvery;
};

class Predictor final : public dds::Service {
 public:
  // Throws ConfigError for a layout that does not fit --predictors. With
  // `joins`, an instance that joins the running set (docs/distribution.md,
  // "Joining and leaving").
  Predictor(const dds::ServiceOptions& opts, const Experiment& config, ShardLayout layout,
            bool joins = false, SnapshotOptions snapshots = {});

  // The learner, once the world spec is known (null before).
  const Learner* learner() const { return shard_ ? &shard_->learner() : nullptr; }

 protected:
  void Poll() override;
  // SIGUSR1: an instance of several leaves the set, handing its regions over.
  void OnUserSignal() override { leave_.store(true); }
  // What the run waits for from a peer now (docs/architecture.md, "No silent hang").
  std::optional<dds::Awaited> Awaiting() const override;
  bool Prepared() const override { return shard_ != nullptr; }

 private:
  // Takes every sample of `reader`, refusing (with its reason) one of
  // another run or one that `fn` throws std::invalid_argument for.
  template <class T, class Fn>
  void Take(dds::Reader<T>& reader, dds::TopicId topic, Fn fn);
  void TakeSpec();
  void TakeTransitions();
  void TakePeers();
  // The membership protocol's samples, both ways; the hand-overs of an
  // instance that leaves, and its end.
  void Membership();
  void Depart();
  // --recover-from: relearns the run so far from the recording (checking
  // each error against the recorded one) and keeps the outputs of its last
  // kRepublish recorded steps, and of any later one, to publish once ready;
  // of the earlier steps, every split and each region's latest statistics,
  // so that the latched history a restarted selector resumes from is whole.
  void Recover();
  // Recover(), with --snapshot-dir: loads the newest whole snapshot before
  // step `limit` or at it, naming each one it passes over and why; returns
  // its step, or 0 (the shard untouched) when there is none.
  std::uint64_t LoadSnapshot(std::uint64_t limit);
  // Hands a snapshot to the writer once --snapshot-every steps are learnt
  // since the last one (and the writer is idle).
  void MaybeSnapshot();
  void StartSnapshots();
  void Publish(const ShardOutput& out);
  // The RegionStats of one region after a step.
  struct Stats {
    RegionId region = 0;
    std::uint64_t step = 0, exemplars = 0;
    std::vector<float> mean_outcome;
    std::uint32_t step_samples = 1;
  };
  static Stats StatsOf(const ShardOutput& out, std::size_t i);
  void PublishStats(const Stats& st);
  // A split with the owners of its children (empty with one instance).
  struct OwnedSplit {
    SplitEvent event;
    Owners left, right;
  };
  void PublishSplit(const OwnedSplit& s);
  // Recover(), sharded: every split (with its owners), hand-over and
  // outcome that the recording holds, as the peers' messages would come.
  void FeedRecordedPeers(const RecordedRun& run);
  bool sharded() const { return layout_.count > 1 || joins_; }
  // Logs what the learner keeps at each multiple of kReportEvery steps
  // learnt, and once the run's last step is learnt.
  void Report();

  ShardLayout layout_;
  bool joins_;
  std::atomic<bool> leave_{false};
  dds::Topic<iac_msgs_WorldSpec> spec_topic_;
  dds::Reader<iac_msgs_WorldSpec> spec_reader_;
  dds::Topic<iac_msgs_Transition> transition_topic_;
  dds::Reader<iac_msgs_Transition> transition_reader_;
  dds::Topic<iac_msgs_PredictionError> error_topic_;
  dds::Writer<iac_msgs_PredictionError> error_writer_;
  dds::Topic<iac_msgs_RegionSplit> split_topic_;
  dds::Writer<iac_msgs_RegionSplit> split_writer_;
  dds::Topic<iac_msgs_RegionStats> stats_topic_;
  dds::Writer<iac_msgs_RegionStats> stats_writer_;
  dds::Topic<iac_msgs_RegionHandover> handover_topic_;
  dds::Writer<iac_msgs_RegionHandover> handover_writer_;
  // The other instances' messages (only with more than one instance).
  std::optional<dds::Reader<iac_msgs_PredictionError>> peer_errors_;
  std::optional<dds::Reader<iac_msgs_RegionSplit>> peer_splits_;
  std::optional<dds::Reader<iac_msgs_RegionHandover>> peer_handovers_;
  dds::Topic<iac_msgs_PredictorMembership> membership_topic_;
  std::optional<dds::Reader<iac_msgs_PredictorMembership>> membership_reader_;
  std::optional<dds::Writer<iac_msgs_PredictorMembership>> membership_writer_;
  std::unique_ptr<MembershipAgent> membership_;
  // Digests of the last transitions taken, to drop a restarted world
  // bridge's copies of them.
  static constexpr std::size_t kTransitionCopies = 1024;
  dds::CopyFilter transition_copies_{kTransitionCopies};

  std::optional<WorldSpec> spec_;
  std::unique_ptr<Shard> shard_;
  std::uint64_t steps_ = 0;                  // steps the world will make (0: unbounded)
  std::vector<ShardOutput> pending_;         // recovered outputs, published once ready
  std::vector<OwnedSplit> pending_splits_;   // ... and the earlier steps' splits
  std::map<RegionId, Stats> pending_stats_;  // ... and each region's latest statistics
  // Steps between two lines of Report() (deploy/bench-soak reads them).
  static constexpr std::uint64_t kReportEvery = 100000;
  std::uint64_t reported_ = 0;  // the last multiple of kReportEvery logged
  // Snapshots.
  SnapshotOptions snap_;
  std::unique_ptr<snapshot::Writer> snap_writer_;  // null: none written
  std::uint64_t next_snapshot_ = 0;                // the step of the next one
  std::vector<snapshot::StatsMark> stats_marks_;   // by region: its last RegionStats
};

}  // namespace iac::svc
