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
#include "common/iac/params.h"

namespace iac {

// This instance's place in the set: instance `index` (1-based) of `count`,
// each leaf kept by `replicas` instances.
struct ShardLayout {
  std::uint32_t index = 1;
  std::uint32_t count = 1;
  std::uint32_t replicas = 1;
};
// The first field out of range (count < 1, index outside [1, count],
// replicas outside [1, count]), or nothing.
std::optional<ParamError> Invalid(const ShardLayout& layout);

// Instance indices (1-based), ascending, distinct.
using Owners = std::vector<std::uint32_t>;

// Who keeps each region, and the rule that assigns new leaves. It knows
// every split announced, whether or not the tree of this instance has it yet.
class Ownership {
 public:
  // The root (region 0) is kept by instances 1 … replicas.
  Ownership(std::uint32_t count, std::uint32_t replicas);

  // The owners of region `id` (empty for an unknown id).
  const Owners& of(RegionId id) const;
  bool Keeps(RegionId id, std::uint32_t index) const;
  // The owners a split of `split.parent` gives its children: the left child
  // keeps the parent's owners, the right one goes to the `replicas`
  // instances that keep the fewest exemplars (ties: the lower index). A
  // leaf's exemplars are counted as it was made (its split's child count):
  // a figure every instance knows exactly from the splits before the step,
  // whatever order it learns them in. The splitter's rule; others apply its
  // answer. Every split before `split.step` must have been recorded.
  std::pair<Owners, Owners> Assign(const SplitEvent& split) const;
  // Records a split and its children's owners. Throws std::invalid_argument
  // for owners that are not `replicas` distinct, ascending indices.
  void Apply(const SplitEvent& split, const Owners& left, const Owners& right);
  // Exemplars kept by each instance (index 1 first), counted as above, in
  // the leaves of the tree just before step `before`.
  std::vector<std::uint64_t> Loads(std::uint64_t before) const;
  std::size_t regions() const { return regions_.size(); }

 private:
  struct Region {
    Owners owners;
    std::uint64_t made = 0;              // the step of the split that made it (root: 0)
    std::uint64_t count = 0;             // its exemplars then
    std::optional<std::uint64_t> split;  // the step of its own split
  };
  void Check(const Owners& o, RegionId id) const;

  std::uint32_t count_;
  std::uint32_t replicas_;
  std::vector<Region> regions_;  // by region id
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

  // The transitions, every one, in step order (the world has one writer).
  // Throws std::invalid_argument for another step than the next, or an
  // exemplar that does not fit the spec; nothing is queued then.
  void AddTransition(std::uint64_t step, std::span<const float> sm, std::span<const float> s_next);
  // What the owners of a step published, in any order. A copy of what is
  // already known (a replica's) is ignored; one that differs throws
  // std::invalid_argument, naming the difference.
  void AddOutcome(std::uint64_t step, RegionId region, bool caused_split);
  void AddSplit(const SplitEvent& split, const Owners& left, const Owners& right);
  void AddHandover(Handover h);

  // Learns the queued transitions as far as what is known allows, calling
  // `emit` for each step whose region this instance keeps.
  void Advance(const std::function<void(const ShardOutput&)>& emit);

  // What the next queued step waits for ("the outcome of step 41 from
  // predictor 2"), or nullopt when it does not wait.
  std::optional<std::string> Blocker() const;
  // The lowest step not learnt yet (later ones may be).
  std::uint64_t next_step() const { return queue_.empty() ? queued_ : queue_.front().step; }
  std::size_t queued() const { return queue_.size(); }
  const ShardLayout& layout() const { return layout_; }
  const Learner& learner() const { return learner_; }
  const Ownership& ownership() const { return ownership_; }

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
  static const ShardLayout& Checked(const ShardLayout& layout);  // aborts if invalid
  // Learns step x if what is known allows; else returns false and sets
  // `leaf` to the leaf it waits in (later steps in it wait behind it).
  bool Step(const Exemplar& x, const std::function<void(const ShardOutput&)>& emit, RegionId& leaf);
  // Locates SM(t), applying the known splits of the leaves it falls in that
  // are not kept here; false while a step before it in such a leaf has no
  // known outcome (it may be a split), or it falls in a leaf that waits.
  bool Settle(const Exemplar& x, RegionId& leaf);
  ShardOutput Learn(const Exemplar& x, RegionId leaf);
  // True once the outcome (and split) of every step before `step` is known.
  bool Known(std::uint64_t step);
  void Apply(std::uint64_t split_step);
  bool Confirmed(std::uint64_t step) const;
  void Confirm(std::uint64_t step);
  void MoveFrontier();
  void AdoptPending();
  // Applies the splits that make `id` a leaf of this instance's tree, where
  // that is safe now; true if it is one.
  bool MakeLeaf(RegionId id);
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
  std::map<RegionId, Handover> pending_;        // handovers for this instance, not adopted
  std::optional<std::string> blocker_;
};

}  // namespace iac
