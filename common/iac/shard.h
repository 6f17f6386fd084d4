// Predictor shards (docs/distribution.md): N learners that share out the
// leaves of one region tree, each leaf kept by R of them, and that together
// learn exactly what one Learner learns, bit for bit, whatever the order in
// which their messages arrive. DDS-free: the predictor service carries the
// messages (RegionSplit, PredictionError, RegionHandover).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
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

// Who keeps each leaf, and how many exemplars each leaf holds, as every
// instance counts them from the transitions it sees.
class Ownership {
 public:
  // The root (region 0) is kept by instances 1 … replicas.
  Ownership(std::uint32_t count, std::uint32_t replicas);

  // The owners of region `id` (empty for an unknown id).
  const Owners& of(RegionId id) const;
  bool Keeps(RegionId id, std::uint32_t index) const;
  // One more exemplar in leaf `leaf`.
  void Count(RegionId leaf);
  // The owners a split of `split.parent` gives its children, from the counts
  // as they are now: the left child keeps the parent's owners, the right one
  // goes to the `replicas` instances that then keep the fewest exemplars
  // (ties: the lower index). The splitter's rule; others apply its answer.
  std::pair<Owners, Owners> Assign(const SplitEvent& split) const;
  // Records a split and its children's owners. Throws std::invalid_argument
  // for owners that are not `replicas` distinct, ascending indices.
  void Apply(const SplitEvent& split, const Owners& left, const Owners& right);
  // Exemplars kept by each instance (index 1 first), replicas counted.
  std::vector<std::uint64_t> Loads() const;

 private:
  void Check(const Owners& o, RegionId id) const;

  std::uint32_t count_;
  std::uint32_t replicas_;
  std::vector<Owners> owners_;            // by region id; parents keep theirs
  std::vector<std::uint64_t> exemplars_;  // by region id; 0 for parents
  std::vector<bool> leaf_;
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
  std::uint64_t next_step() const { return next_; }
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
  bool Step(const Exemplar& x, const std::function<void(const ShardOutput&)>& emit);
  // Locates SM(t) of a step, applying the known splits of the leaves it
  // falls in that are not kept here; false (with what it waits for) while a
  // step before it in such a leaf has no known outcome, which may be a split.
  bool Settle(const Exemplar& x, RegionId& leaf);
  void Apply(std::uint64_t split_step);
  bool Confirmed(std::uint64_t step) const;
  void Confirm(std::uint64_t step);
  ShardOutput Learn(const Exemplar& x, RegionId leaf);
  // True once the outcome (and split) of every step before `step` is known;
  // the splits among them are then applied.
  bool Known(std::uint64_t step);
  void ApplySplitsBefore(std::uint64_t step);
  void MoveFrontier();
  void AdoptPending();
  void Wait(std::string what) { blocker_ = std::move(what); }
  std::string OwnersText(RegionId id) const;

  ShardLayout layout_;
  Learner learner_;
  Ownership ownership_;
  std::deque<Exemplar> queue_;
  std::uint64_t next_ = 0;                     // the step of the next transition to learn
  std::uint64_t queued_ = 0;                   // the step of the next transition to queue
  std::uint64_t frontier_ = 0;                 // outcomes (and splits) known for every step below
  std::map<std::uint64_t, Outcome> outcomes_;  // known, at or above the frontier
  std::map<std::uint64_t, RegionId> foreign_;  // steps learnt elsewhere, above the frontier
  std::map<RegionId, std::set<std::uint64_t>> unconfirmed_;  // by leaf: its steps learnt elsewhere
                                                             // whose outcome is not known yet
  std::map<std::uint64_t, KnownSplit> splits_;               // every split known, by step
  std::set<std::uint64_t> unapplied_;           // the steps of known splits not applied yet
  std::map<RegionId, std::uint64_t> split_of_;  // the parents of unapplied splits
  std::map<RegionId, Handover> pending_;        // handovers for this instance, not yet adopted
  std::optional<std::string> blocker_;
};

}  // namespace iac
