// The IAC learner (paper §4.3-4.5): the memory of exemplars split into
// regions, one expert per region, and each region's learning progress. It
// knows nothing of DDS: the in-process runner and the predictor service both
// drive it.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "common/iac/expert.h"
#include "common/iac/partition.h"
#include "common/iac/progress.h"
#include "common/iac/split.h"
#include "common/iac/step.h"

namespace iac {

// What learning one exemplar did.
struct LearnResult {
  RegionId region = 0;              // the region whose expert made the prediction
  double error = 0.0;               // e_n(t+1) = ||S(t+1) − S̃(t+1)||², before learning
  double progress = 0.0;            // the region's LP once the error is in its list
  double mean_error = 0.0;          // the region's ⟨e_n(t+1)⟩
  std::optional<SplitEvent> split;  // set when the exemplar made the region split
};

class Learner {
 public:
  // Throws std::invalid_argument naming the field if the spec or a parameter
  // is invalid.
  Learner(const WorldSpec& spec, const ExpertParams& expert, const RegionParams& regions,
          const ProgressParams& progress);
  ~Learner();
  Learner(const Learner&) = delete;
  Learner& operator=(const Learner&) = delete;

  // Predicts S(t+1) for SM(t) with the expert of the region covering it.
  // Throws std::invalid_argument on a wrong size or a non-finite value.
  void Predict(std::span<const float> sm, std::span<float> out) const;

  // Learns the exemplar (SM(t), S(t+1)) made at `step`: measures the error of
  // the prediction made before learning, appends it to the region's error
  // list, stores the exemplar, and splits the region if criterion C1 holds.
  // Throws std::invalid_argument naming the channel for a wrong size, a NaN
  // or a value out of the declared ranges; nothing is changed then.
  LearnResult Learn(std::span<const float> sm, std::span<const float> s_next, std::uint64_t step);

  const WorldSpec& spec() const { return spec_; }
  const Partition& partition() const { return partition_; }
  const ProgressAssessor& assessor() const { return assessor_; }
  // Per-region values for a selector (progress, mean error, mean outcome).
  const ProgressTable& table() const { return table_; }
  // The exemplars of leaf region `id`.
  const ExemplarBlock& exemplars(RegionId id) const { return regions_.at(id).block; }
  std::uint64_t exemplar_count() const { return exemplar_count_; }
  // Bytes held by exemplars, tree, error lists and experts.
  std::size_t MemoryBytes() const;

  // Checks SM(t) against the spec: motors, primitives and sensors.
  void CheckSm(std::span<const float> sm) const;
  // Checks an exemplar as Learn does, without learning it.
  void CheckExemplar(std::span<const float> sm, std::span<const float> s_next) const;

  // A learner that keeps only some leaves, as a predictor shard does
  // (docs/distribution.md). It knows the whole tree, so that its region ids
  // stay those of one learner, but holds exemplars, expert and error list
  // only for the leaves it holds; Learn must only be given exemplars of
  // those. The monolithic variant cannot be shared out.

  // What a leaf is made of, exactly, to hand it to another learner.
  struct RegionState {
    RegionId region = 0;
    std::vector<float> rows;  // the exemplar rows, oldest first: SM(t) then S(t+1)
    ErrorWindow::State errors;
    std::size_t retry_at = 0;
  };
  // True if `id` is a leaf whose exemplars and expert are here.
  bool Holds(RegionId id) const;
  // The leaves held here.
  std::size_t held_leaves() const;
  // True if learning one more exemplar in held leaf `id` runs criterion C1's
  // split search (the caller must then know every split made before).
  bool SearchesSplitNext(RegionId id) const;
  // Applies a split that another learner made of a leaf this one does not
  // hold; splits of different leaves may come in any order. Throws
  // std::invalid_argument if the parent is held or not a leaf, or the child
  // ids are in use. A split made here takes the next two ids after the
  // highest known: the caller applies every split made before it first.
  void ApplyRemoteSplit(const SplitEvent& split);
  // The state of held leaf `id` (a copy).
  RegionState State(RegionId id) const;
  // The ids the next split made here takes (`left` and `left` + 1) instead
  // of the two after the highest id known: for a shard that knows every
  // split before the step, though not all are applied.
  void SetNextSplitIds(RegionId left) { next_left_ = left; }
  // Gives held leaf `id` away: returns its state and keeps only the tree.
  RegionState Release(RegionId id);
  // Takes a leaf that this learner does not hold; the expert is rebuilt from
  // the rows as a split builds a new child's. Throws std::invalid_argument
  // for an unknown or held region, or rows that do not fit the spec.
  void Adopt(RegionState state);

  // Everything this learner has learnt, exactly (a snapshot's content,
  // common/iac/learner_snapshot.cc, docs/distribution.md "Snapshots"): a
  // learner of the same spec and parameters that loads it and learns on
  // learns, bit for bit, what this one does. Experts are memory-based, so
  // the exemplars are their whole state.
  struct Snapshot {
    std::vector<SplitEvent> splits;      // as applied to the tree, in order
    std::vector<RegionState> held;       // the held leaves, ascending ids
    std::vector<RegionValue> table;      // table(), by region id
    std::uint64_t exemplars = 0;         // exemplar_count()
    std::optional<RegionId> next_left;   // SetNextSplitIds, not used yet
    std::vector<float> monolithic_rows;  // footnote 2's expert: every exemplar, oldest first
  };
  Snapshot Save() const;
  // Replaces everything learnt by `s`. Throws std::invalid_argument naming
  // what does not fit this learner's spec and parameters (a split, a
  // region, a row, a count); the learner is then unchanged.
  void Load(Snapshot s);

 private:
  struct Region {
    ExemplarBlock block;
    std::unique_ptr<Expert> expert;
    std::vector<double> outcome_sum;  // Σ S(t+1) over the block's rows
    std::size_t retry_at = 0;         // size at which a failed C2 search is retried
  };
  void PredictUnchecked(RegionId id, std::span<const float> sm, std::span<float> out) const;
  std::optional<SplitEvent> MaybeSplit(RegionId id, std::uint64_t step);
  // Appends the exemplar to region `id`, teaches its expert (and the
  // monolithic one) and refreshes the region's mean outcome.
  void Insert(RegionId id, std::span<const float> sm, std::span<const float> s_next);
  // Sets the table's mean outcome of region `id` from its exemplars.
  void RefreshOutcome(RegionId id);
  // Load(): the held leaves of `held` into `regions` and `assessor`, checked;
  // returns their exemplars.
  std::uint64_t LoadHeld(std::vector<RegionState>& held, const Partition& tree,
                         std::vector<Region>& regions, ProgressAssessor& assessor) const;
  std::unique_ptr<Region> LoadMonolithic(const Snapshot& s) const;

  WorldSpec spec_;
  RegionParams region_params_;
  ExpertFactory experts_;
  Partition partition_;
  ProgressAssessor assessor_;
  ProgressTable table_;
  std::vector<Region> regions_;  // by region id; split regions are emptied
  // Footnote 2's monolithic variant: one expert over every exemplar.
  std::unique_ptr<Region> global_;
  SplitScratch scratch_;
  std::vector<float> prediction_;
  std::uint64_t exemplar_count_ = 0;
  std::optional<RegionId> next_left_;  // SetNextSplitIds
};

// The StepOutcome of `r`, the result of learner.Learn at `step`: the values
// of the touched regions as the learner's table now holds them.
StepOutcome MakeOutcome(const Learner& learner, const LearnResult& r, std::uint64_t step);
// The same into `out`, reusing its storage (the runner's hot path).
void MakeOutcome(const Learner& learner, const LearnResult& r, std::uint64_t step,
                 StepOutcome& out);

}  // namespace iac
