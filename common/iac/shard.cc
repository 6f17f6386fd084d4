#include "common/iac/shard.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <tuple>

namespace iac {

std::optional<ParamError> Invalid(const ShardLayout& l, bool joins) {
  if (l.count < 1 || l.count > kMaxInstances) {
    return ParamError{"predictors", "must be in [1, " + std::to_string(kMaxInstances) + "], got " +
                                        std::to_string(l.count)};
  }
  const std::uint32_t lo = joins ? l.count + 1 : 1, hi = joins ? kMaxInstances : l.count;
  if (l.index < lo || l.index > hi) {
    return ParamError{"shard", std::string(joins ? "of an instance that joins " : "") +
                                   "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                   "], got " + std::to_string(l.index)};
  }
  if (l.replicas < 1 || l.replicas > l.count) {
    return ParamError{"replicas", "must be in [1, " + std::to_string(l.count) + "], got " +
                                      std::to_string(l.replicas)};
  }
  return std::nullopt;
}

// ---- Shard: inputs ----------------------------------------------------------

const ShardLayout& Shard::Checked(const ShardLayout& layout, bool joins) {
  AssertValid(Invalid(layout, joins), "shard layout");
  return layout;
}

Shard::Shard(const WorldSpec& spec, const ExpertParams& expert, const RegionParams& regions,
             const ProgressParams& progress, ShardLayout layout)
    : Shard(spec, expert, regions, progress, layout, false) {}

Shard::Shard(const WorldSpec& spec, const ExpertParams& expert, const RegionParams& regions,
             const ProgressParams& progress, ShardLayout layout, Joining)
    : Shard(spec, expert, regions, progress, layout, true) {}

Shard::Shard(const WorldSpec& spec, const ExpertParams& expert, const RegionParams& regions,
             const ProgressParams& progress, ShardLayout layout, bool joins)
    : layout_(layout),
      learner_(spec, expert, regions, progress),
      ownership_(Checked(layout, joins).count, layout.replicas),
      split_threshold_(regions.split_threshold),
      joining_(joins),
      first_transition_(joins) {
  if (expert.monolithic && (layout.count > 1 || joins)) {
    throw std::invalid_argument(
        "expert.monolithic: one expert over every exemplar cannot be shared out over " +
        std::to_string(layout.count) + " predictors");
  }
  if (!ownership_.Keeps(0, layout_.index)) learner_.Release(0);
  // A joiner knows the size of no leaf made before its join.
  if (joins) sized_from_ = std::numeric_limits<std::uint64_t>::max();
  if (!joins) sizes_[0] = 0;
}

void Shard::AddTransition(std::uint64_t step, std::span<const float> sm,
                          std::span<const float> s_next) {
  if (first_transition_) queued_ = step;  // a joiner starts anywhere
  first_transition_ = false;
  if (step != queued_) {
    throw std::invalid_argument("transition of step " + std::to_string(step) +
                                ", the predictor expects step " + std::to_string(queued_));
  }
  learner_.CheckExemplar(sm, s_next);
  queue_.push_back(Exemplar{step, {sm.begin(), sm.end()}, {s_next.begin(), s_next.end()}});
  ++queued_;
}

void Shard::AddOutcome(std::uint64_t step, RegionId region, bool caused_split) {
  if (step < frontier_) return;  // known already
  const auto [it, added] = outcomes_.emplace(step, Outcome{region, caused_split});
  if (!added && (it->second.region != region || it->second.split != caused_split)) {
    throw std::invalid_argument("outcome of step " + std::to_string(step) + " in region " +
                                std::to_string(region) + ", a copy says region " +
                                std::to_string(it->second.region));
  }
  Confirm(step);
  MoveFrontier();
}

void Shard::AddSplit(const SplitEvent& split, const Owners& left, const Owners& right) {
  const auto [it, added] = splits_.emplace(split.step, KnownSplit{split, left, right});
  if (!added) {
    if (!(it->second.event == split && it->second.left == left && it->second.right == right)) {
      const KnownSplit& k = it->second;
      throw std::invalid_argument(
          "split of region " + std::to_string(split.parent) + " at step " +
          std::to_string(split.step) + " into " + std::to_string(split.left) + " " + Text(left) +
          " and " + std::to_string(split.right) + " " + Text(right) +
          " differs from the copy known: into " + std::to_string(k.event.left) + " " +
          Text(k.left) + " and " + std::to_string(k.event.right) + " " + Text(k.right));
    }
    return;  // a replica's copy, or this instance's own
  }
  ownership_.Apply(split, left, right);
  if (!learner_.Holds(split.parent)) split_of_[split.parent] = split.step;  // for Settle
  Confirm(split.step);
  MoveFrontier();
}

void Shard::AddHandover(Handover h) {
  if (!Contains(h.owners, layout_.index)) return;  // for other instances
  if (learner_.Holds(h.state.region)) return;      // a replica's copy
  pending_.emplace(h.state.region, std::move(h));
  AdoptPending();
}

// ---- Shard: learning ----------------------------------------------------------

void Shard::Advance(const std::function<void(const ShardOutput&)>& emit) {
  // In step order, except that a step that waits holds up only the later
  // steps of its leaf: a step in another leaf cannot belong to it.
  constexpr std::size_t kAhead = 1024;  // steps looked at past the first that waits
  blocker_.reset();
  waiting_.clear();
  if (left_ || (joining_ && !Joined())) return;
  std::size_t ahead = 0;
  for (auto it = queue_.begin(); it != queue_.end() && ahead < kAhead;) {
    RegionId leaf = 0;
    if (Step(*it, emit, leaf)) {
      located_ = std::max(located_, it->step + 1);
      it = queue_.erase(it);
    } else {
      waiting_.insert(leaf);
      ++it;
    }
    if (!waiting_.empty()) ++ahead;
  }
  AdoptPending();
  ownership_.Forget(next_step());  // no step before it is learnt, nor a change made
}

bool Shard::Step(const Exemplar& x, const std::function<void(const ShardOutput&)>& emit,
                 RegionId& leaf) {
  if (!Members(x)) {
    leaf = std::numeric_limits<RegionId>::max();  // no leaf: every later step waits
    return false;
  }
  if (!Settle(x, leaf)) return false;
  if (!ownership_.Keeps(leaf, layout_.index)) {
    if (x.step >= frontier_) foreign_.emplace(x.step, leaf);
    if (Grow(leaf) && !Confirmed(x.step)) unconfirmed_[leaf].insert(x.step);
    return true;
  }
  if (!learner_.Holds(leaf)) AdoptPending();
  if (!learner_.Holds(leaf)) {
    Wait("region " + std::to_string(leaf) + " from its owners " + OwnersText(leaf));
    return false;
  }
  // A split takes the next ids of the whole tree, and the owners of its
  // right child depend on every leaf: every split before must be known.
  if (learner_.SearchesSplitNext(leaf) && !Known(x.step)) return false;
  emit(Learn(x, leaf));
  return true;
}

ShardOutput Shard::Learn(const Exemplar& x, RegionId leaf) {
  if (learner_.SearchesSplitNext(leaf)) {
    const auto before =
        static_cast<RegionId>(std::distance(splits_.begin(), splits_.lower_bound(x.step)));
    learner_.SetNextSplitIds(1 + 2 * before);
  }
  ShardOutput out;
  out.result = learner_.Learn(x.sm, x.s_next, x.step);
  MakeOutcome(learner_, out.result, x.step, out.outcome);
  for (const RegionUpdate& u : out.outcome.updates) {
    out.exemplars.push_back(learner_.exemplars(u.value.region).size());
  }
  const std::optional<SplitEvent>& split = out.result.split;
  if (split) {
    std::tie(out.left_owners, out.right_owners) = ownership_.Assign(*split);
    // Every owner of the parent sends a child that has new owners, so that
    // one of them is enough; those not among its owners let it go.
    const Owners parent = ownership_.of(split->parent);
    for (auto [child, owners] :
         {std::pair{split->left, out.left_owners}, std::pair{split->right, out.right_owners}}) {
      if (std::includes(parent.begin(), parent.end(), owners.begin(), owners.end())) continue;
      Handover h{x.step, owners, {}};
      if (Contains(owners, layout_.index)) {
        h.state = learner_.State(child);
      } else {
        h.state = learner_.Release(child);
      }
      out.handovers.push_back(std::move(h));
    }
    AddSplit(*split, out.left_owners, out.right_owners);  // throws if a replica's copy differs
    split_of_.erase(split->parent);                       // in the tree already
    Sized(*split);
  }
  AddOutcome(x.step, out.result.region, split.has_value());
  return out;
}

bool Shard::Known(std::uint64_t step) {
  if (frontier_ >= step) return true;
  const auto it = foreign_.find(frontier_);
  const bool split = outcomes_.count(frontier_) != 0;  // its split is missing
  Wait(std::string(split ? "the split" : "the outcome") + " of step " + std::to_string(frontier_) +
       (it == foreign_.end() ? ""
                             : " from the owners " + OwnersText(it->second) + " of region " +
                                   std::to_string(it->second)));
  return false;
}

bool Shard::Settle(const Exemplar& x, RegionId& leaf) {
  // Only the owners split a leaf, and they learn its steps in order: the
  // leaf holds SM(t) unless one of its steps before t split it.
  for (;;) {
    leaf = learner_.partition().Locate(x.sm);
    if (waiting_.count(leaf)) return false;  // behind a step of its own leaf
    if (ownership_.Keeps(leaf, layout_.index)) return true;
    const auto split = split_of_.find(leaf);
    if (split != split_of_.end() && split->second < x.step) {
      Apply(split->second);
      continue;
    }
    const auto u = unconfirmed_.find(leaf);
    if (u == unconfirmed_.end() || u->second.empty()) return true;
    Wait("the outcome of step " + std::to_string(*u->second.begin()) + " from the owners " +
         OwnersText(leaf) + " of region " + std::to_string(leaf));
    return false;
  }
}

void Shard::Apply(std::uint64_t split_step) {
  const SplitEvent& e = splits_.at(split_step).event;
  learner_.ApplyRemoteSplit(e);
  split_of_.erase(e.parent);
  Sized(e);
}

bool Shard::Grow(RegionId leaf) {
  // Exact: a leaf's size is known from its split, and Settle locates in it
  // every later step that it holds (and no other) before it can split.
  const auto s = sizes_.find(leaf);
  return s == sizes_.end() || ++s->second > split_threshold_;
}

void Shard::Sized(const SplitEvent& e) {
  sizes_.erase(e.parent);
  if (e.step < sized_from_) return;
  sizes_[e.left] = e.left_count;
  sizes_[e.right] = e.right_count;
}

bool Shard::Confirmed(std::uint64_t step) const {
  if (step < frontier_) return true;
  const auto o = outcomes_.find(step);
  return o != outcomes_.end() && (!o->second.split || splits_.count(step));
}

void Shard::Confirm(std::uint64_t step) {
  const auto f = foreign_.find(step);
  if (f == foreign_.end() || !Confirmed(step)) return;
  const auto u = unconfirmed_.find(f->second);
  if (u == unconfirmed_.end()) return;
  u->second.erase(step);
  if (u->second.empty()) unconfirmed_.erase(u);
}

void Shard::MoveFrontier() {
  for (auto it = outcomes_.begin(); it != outcomes_.end() && it->first == frontier_;) {
    if (it->second.split && !splits_.count(frontier_)) return;
    Confirm(frontier_);
    foreign_.erase(frontier_);
    ownership_.Count(frontier_, it->second.region);
    it = outcomes_.erase(it);
    ++frontier_;
  }
}

bool Shard::MakeLeaf(RegionId id) {
  if (learner_.partition().Contains(id)) return learner_.partition().IsLeaf(id);
  for (const auto& [step, k] : splits_) {
    if (k.event.left != id && k.event.right != id) continue;
    // Safe once every step up to the split is learnt here: none of them can
    // then be located in the parent after the split is applied.
    if (step >= next_step() || !MakeLeaf(k.event.parent)) return false;
    Apply(step);
    return true;
  }
  return false;
}

void Shard::AdoptPending() {
  for (auto it = pending_.begin(); it != pending_.end();) {
    const RegionId id = it->first;
    if (learner_.Holds(id)) {
      it = pending_.erase(it);
    } else if (ownership_.Keeps(id, layout_.index) && Timely(it->second) && MakeLeaf(id)) {
      learner_.Adopt(std::move(it->second.state));
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
}

bool Shard::Timely(const Handover& h) const {
  // An owner of the leaf from before a leave takes it from its split's hand-over.
  return h.step == ownership_.made(h.state.region) || h.step <= next_step();
}

std::optional<std::string> Shard::Blocker() const {
  if (queue_.empty()) return std::nullopt;
  return blocker_;
}

std::string Shard::OwnersText(RegionId id) const { return "predictor " + Text(ownership_.of(id)); }

}  // namespace iac
