// Predictor shards (docs/distribution.md): N learners that share out the
// leaves of one region tree, each leaf kept by R of them, and that together
// learn exactly what one Learner learns, bit for bit, whatever the order in
// which their messages arrive. DDS-free: the predictor service carries the
// messages (RegionSplit, PredictionError, RegionHandover).
#pragma once

#include <cstdint>
#include <functional>
#include <list>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "common/iac/learner.h"
#include "common/iac/ownership.h"
#include "common/iac/params.h"

namespace iac {

// This instance's place in the set: instance `index` (1-based) of the
// `count` the run starts with, each leaf kept by `replicas` instances. An
// instance that joins later has an index above `count`.
struct ShardLayout {
  std::uint32_t index = 1;
  std::uint32_t count = 1;
  std::uint32_t replicas = 1;
};
// The first field out of range (count outside [1, kMaxInstances], index
// outside [1, count] (or (count, kMaxInstances] for one that joins),
// replicas outside [1, count]), or nothing.
std::optional<ParamError> Invalid(const ShardLayout& layout, bool joins = false);

// A change of the set of instances (docs/distribution.md, "Joining and
// leaving"), decided by all of them: steps from `step` on are learnt with
// the new set. Changes are applied in `epoch` order (1, 2, ...).
struct MemberChange {
  enum class Kind : std::uint8_t { kJoin = 1, kLeave = 2 };
  Kind kind = Kind::kJoin;
  std::uint32_t index = 0;  // the instance that joins or leaves
  std::uint64_t step = 0;
  std::uint32_t epoch = 0;
  bool operator==(const MemberChange&) const = default;
};

// A leaf on its way to the instances that now keep it.
struct Handover {
  std::uint64_t step = 0;  // the step whose split made the leaf
  Owners owners;           // its owners
  Learner::RegionState state;
};

// What a step learnt in a region this instance keeps: what it publishes.
struct ShardOutput {
  LearnResult result;
  StepOutcome outcome;                   // the values of the regions it touched
  std::vector<std::uint64_t> exemplars;  // exemplars of each region of outcome.updates
  Owners left_owners, right_owners;      // with a split
  std::vector<Handover> handovers;       // children given to other instances
};

class Shard {
 public:
  // Throws std::invalid_argument naming the field for a bad layout, or for
  // the monolithic expert with more than one instance.
  Shard(const WorldSpec& spec, const ExpertParams& expert, const RegionParams& regions,
        const ProgressParams& progress, ShardLayout layout);
  // An instance that joins a running set: it takes the transitions from the
  // first one it is given, and learns nothing until its own join is known
  // (AddChange, with every change before it) and so is every split before
  // the join's step (AddSplitsBefore, then AddSplit).
  struct Joining {};
  Shard(const WorldSpec& spec, const ExpertParams& expert, const RegionParams& regions,
        const ProgressParams& progress, ShardLayout layout, Joining);

  // The transitions, every one (for one that joins: from the first it is
  // given), in step order (the world has one writer).
  // Throws std::invalid_argument for another step than the next, or an
  // exemplar that does not fit the spec; nothing is queued then.
  void AddTransition(std::uint64_t step, std::span<const float> sm, std::span<const float> s_next);
  // What the owners of a step published, in any order. A copy of what is
  // already known (a replica's) is ignored; one that differs throws
  // std::invalid_argument, naming the difference.
  void AddOutcome(std::uint64_t step, RegionId region, bool caused_split);
  void AddSplit(const SplitEvent& split, const Owners& left, const Owners& right);
  void AddHandover(Handover h);

  // Membership (docs/distribution.md, "Joining and leaving"). Pause():
  // learns nothing from the returned step on until the next change is
  // known or Resume() is called; the step is the first that this instance
  // has not learnt or located. A change is applied before its step, once
  // this instance has learnt every step before it and knows their outcomes;
  // an instance that leaves then hands over every leaf it keeps
  // (TakeDeparting) and learns nothing more (left()).
  std::uint64_t Pause();
  void Resume() { pause_at_.reset(); }
  void AddChange(const MemberChange& c);
  // For one that joins: the number of splits before step `step` (a
  // member's answer, SplitsBefore).
  void AddSplitsBefore(std::uint64_t step, std::uint64_t count);
  // The number of splits before `step`, once this instance knows every
  // outcome before it (nullopt until then).
  std::optional<std::uint64_t> SplitsBefore(std::uint64_t step) const;
  std::vector<Handover> TakeDeparting() { return std::move(departing_); }
  bool left() const { return left_; }
  bool joined() const { return !joining_; }
  // The changes applied here, in epoch order.
  const std::vector<MemberChange>& changes() const { return applied_; }

  // Learns the queued transitions as far as what is known allows, calling
  // `emit` for each step whose region this instance keeps.
  void Advance(const std::function<void(const ShardOutput&)>& emit);

  // What the next queued step waits for ("the outcome of step 41 from
  // predictor 2"), or nullopt when it does not wait.
  std::optional<std::string> Blocker() const;
  // The lowest step not learnt yet (later ones may be).
  std::uint64_t next_step() const { return queue_.empty() ? queued_ : queue_.front().step; }
  // The step of the next transition to queue.
  std::uint64_t queued_up_to() const { return queued_; }
  std::size_t queued() const { return queue_.size(); }
  const ShardLayout& layout() const { return layout_; }
  const Learner& learner() const { return learner_; }
  const Ownership& ownership() const { return ownership_; }

  // Snapshots (common/iac/shard_snapshot.cc, docs/distribution.md,
  // "Snapshots"): what this instance has learnt before step `step`.
  struct Snapshot {
    std::uint64_t step = 0;  // the first step not learnt
    Learner::Snapshot learner;
    std::vector<Owners> left_owners, right_owners;  // of each of learner.splits
  };
  // True when what this instance holds depends on the steps before
  // next_step() only: every queued step learnt and every outcome before it
  // known. Only a single instance (--predictors 1) is snapshotted so far.
  bool Snapshottable() const;
  // Throws std::logic_error unless Snapshottable().
  Snapshot Save() const;
  // A new single instance, given nothing yet, takes `s`; it then expects
  // the transition of step s.step. Throws std::invalid_argument naming what
  // does not fit (Learner::Load), or for an instance of several.
  void Load(Snapshot s);

 private:
  struct Exemplar {
    std::uint64_t step;
    std::vector<float> sm, s_next;
  };
  struct Outcome {
    RegionId region;
    bool split;
  };
  struct KnownSplit {
    SplitEvent event;
    Owners left, right;
  };
  Shard(const WorldSpec& spec, const ExpertParams& expert, const RegionParams& regions,
        const ProgressParams& progress, ShardLayout layout, bool joins);
  static const ShardLayout& Checked(const ShardLayout& layout, bool joins);  // aborts if invalid
  // Learns step x if what is known allows; else returns false and sets
  // `leaf` to the leaf it waits in (later steps in it wait behind it).
  bool Step(const Exemplar& x, const std::function<void(const ShardOutput&)>& emit, RegionId& leaf);
  // Locates SM(t), applying the known splits of the leaves it falls in that
  // are not kept here; false while a step before it in such a leaf that may
  // have split it (Grow) has no known outcome, or it falls in a leaf that
  // waits.
  bool Settle(const Exemplar& x, RegionId& leaf);
  // Counts a step located in `leaf`, not kept here: false if that step
  // cannot split it (the leaf then holds at most split_threshold exemplars;
  // a leaf of unknown size may always split).
  bool Grow(RegionId leaf);
  // Records the sizes of a split's children (from sized_from_ on).
  void Sized(const SplitEvent& e);
  ShardOutput Learn(const Exemplar& x, RegionId leaf);
  // True once the outcome (and split) of every step before `step` is known.
  bool Known(std::uint64_t step);
  void Apply(std::uint64_t split_step);
  bool Confirmed(std::uint64_t step) const;
  void Confirm(std::uint64_t step);
  void MoveFrontier();
  void AdoptPending();
  // A hand-over that a leave made (not its region's split) carries the
  // state before its step: adopted only once every step before it is learnt.
  bool Timely(const Handover& h) const;
  // Applies the splits that make `id` a leaf of this instance's tree, where
  // that is safe now; true if it is one.
  bool MakeLeaf(RegionId id);
  // Applies the next known change if step x comes after it and this
  // instance may: true when x may be learnt as to membership.
  bool Members(const Exemplar& x);
  void ApplyChange(const MemberChange& c);
  // A joiner: true once it may learn (its join and the splits before it known).
  bool Joined();
  void Wait(std::string what) {
    if (!blocker_) blocker_ = std::move(what);
  }
  std::string OwnersText(RegionId id) const;

  ShardLayout layout_;
  Learner learner_;
  Ownership ownership_;
  std::list<Exemplar> queue_;                  // not learnt yet, in step order
  std::set<RegionId> waiting_;                 // during Advance: leaves with a step that waits
  std::uint64_t queued_ = 0;                   // the step of the next transition to queue
  std::uint64_t frontier_ = 0;                 // outcomes (and splits) known for every step below
  std::map<std::uint64_t, Outcome> outcomes_;  // known, at or above the frontier
  std::map<std::uint64_t, RegionId> foreign_;  // steps learnt elsewhere, above the frontier
  std::map<RegionId, std::set<std::uint64_t>> unconfirmed_;  // by leaf: its steps learnt
                                                             // elsewhere, outcome unknown
  std::map<std::uint64_t, KnownSplit> splits_;               // every split known, by step
  std::map<RegionId, std::uint64_t> split_of_;  // parents of splits not in the tree yet
  std::multimap<RegionId, Handover> pending_;   // handovers for this instance, not adopted
  std::map<RegionId, std::size_t> sizes_;       // leaves not kept here: exemplars (Grow)
  std::uint64_t sized_from_ = 0;                // splits from this step on are Sized
  std::size_t split_threshold_;
  std::optional<std::string> blocker_;
  // Membership.
  std::uint64_t located_ = 0;                      // 1 + the highest step learnt or located
  std::optional<std::uint64_t> pause_at_;          // Pause()
  std::map<std::uint32_t, MemberChange> changes_;  // known, not applied, by epoch
  std::vector<MemberChange> applied_;
  std::vector<Handover> departing_;
  bool left_ = false;
  bool joining_ = false;           // a joiner not joined yet
  bool first_transition_ = false;  // a joiner: the first transition not queued yet
  std::map<std::uint64_t, std::uint64_t> splits_before_;  // a joiner: AddSplitsBefore
};

}  // namespace iac
