#include "common/iac/shard.h"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>

namespace iac {
namespace {

std::string Text(const Owners& o) {
  std::string s;
  for (std::uint32_t i : o) s += (s.empty() ? "" : ",") + std::to_string(i);
  return "{" + s + "}";
}

bool Contains(const Owners& o, std::uint32_t index) {
  return std::binary_search(o.begin(), o.end(), index);
}

}  // namespace

std::optional<ParamError> Invalid(const ShardLayout& l) {
  if (l.count < 1) return ParamError{"predictors", "must be at least 1, got 0"};
  if (l.index < 1 || l.index > l.count) {
    return ParamError{
        "shard", "must be in [1, " + std::to_string(l.count) + "], got " + std::to_string(l.index)};
  }
  if (l.replicas < 1 || l.replicas > l.count) {
    return ParamError{"replicas", "must be in [1, " + std::to_string(l.count) + "], got " +
                                      std::to_string(l.replicas)};
  }
  return std::nullopt;
}

// ---- Ownership ------------------------------------------------------------

Ownership::Ownership(std::uint32_t count, std::uint32_t replicas)
    : count_(count), replicas_(replicas) {
  Owners root(replicas);
  std::iota(root.begin(), root.end(), 1u);
  owners_.push_back(std::move(root));
  exemplars_.push_back(0);
  leaf_.push_back(true);
}

const Owners& Ownership::of(RegionId id) const {
  static const Owners kNone;
  return id < owners_.size() ? owners_[id] : kNone;
}

bool Ownership::Keeps(RegionId id, std::uint32_t index) const { return Contains(of(id), index); }

void Ownership::Count(RegionId leaf) { ++exemplars_.at(leaf); }

std::vector<std::uint64_t> Ownership::Loads() const {
  std::vector<std::uint64_t> load(count_, 0);
  for (std::size_t id = 0; id < owners_.size(); ++id) {
    if (!leaf_[id]) continue;
    for (std::uint32_t i : owners_[id]) load[i - 1] += exemplars_[id];
  }
  return load;
}

std::pair<Owners, Owners> Ownership::Assign(const SplitEvent& split) const {
  const Owners& parent = owners_.at(split.parent);
  std::vector<std::uint64_t> load = Loads();
  for (std::uint32_t i : parent) load[i - 1] -= exemplars_[split.parent] - split.left_count;
  std::vector<std::uint32_t> order(count_);
  std::iota(order.begin(), order.end(), 1u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return load[a - 1] < load[b - 1]; });
  Owners right(order.begin(), order.begin() + replicas_);
  std::sort(right.begin(), right.end());
  return {parent, right};
}

void Ownership::Check(const Owners& o, RegionId id) const {
  bool ok = o.size() == replicas_ && std::is_sorted(o.begin(), o.end()) &&
            std::adjacent_find(o.begin(), o.end()) == o.end();
  for (std::uint32_t i : o) ok = ok && i >= 1 && i <= count_;
  if (!ok) {
    throw std::invalid_argument("owners " + Text(o) + " of region " + std::to_string(id) +
                                " are not " + std::to_string(replicas_) +
                                " distinct instances of " + std::to_string(count_));
  }
}

void Ownership::Apply(const SplitEvent& split, const Owners& left, const Owners& right) {
  Check(left, split.left);
  Check(right, split.right);
  if (split.right >= owners_.size()) {
    owners_.resize(split.right + 1);
    exemplars_.resize(split.right + 1, 0);
    leaf_.resize(split.right + 1, false);
  }
  owners_[split.left] = left;
  owners_[split.right] = right;
  exemplars_[split.left] = split.left_count;
  exemplars_[split.right] = split.right_count;
  exemplars_[split.parent] = 0;
  leaf_[split.left] = leaf_[split.right] = true;
  leaf_[split.parent] = false;
}

// ---- Shard: inputs ----------------------------------------------------------

const ShardLayout& Shard::Checked(const ShardLayout& layout) {
  AssertValid(Invalid(layout), "shard layout");
  return layout;
}

Shard::Shard(const WorldSpec& spec, const ExpertParams& expert, const RegionParams& regions,
             const ProgressParams& progress, ShardLayout layout)
    : layout_(layout),
      learner_(spec, expert, regions, progress),
      ownership_(Checked(layout).count, layout.replicas) {
  if (expert.monolithic && layout.count > 1) {
    throw std::invalid_argument(
        "expert.monolithic: one expert over every exemplar cannot be shared out over " +
        std::to_string(layout.count) + " predictors");
  }
  if (!ownership_.Keeps(0, layout_.index)) learner_.Release(0);
}

void Shard::AddTransition(std::uint64_t step, std::span<const float> sm,
                          std::span<const float> s_next) {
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
  if (!added &&
      !(it->second.event == split && it->second.left == left && it->second.right == right)) {
    throw std::invalid_argument("split of region " + std::to_string(split.parent) + " at step " +
                                std::to_string(split.step) + " differs from the copy known");
  }
  if (added && !learner_.Holds(split.parent)) {  // a split made here is applied already
    unapplied_.insert(split.step);
    split_of_[split.parent] = split.step;
  }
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
  blocker_.reset();
  while (!queue_.empty()) {
    if (!Step(queue_.front(), emit)) return;
    queue_.pop_front();
    ++next_;
  }
}

bool Shard::Step(const Exemplar& x, const std::function<void(const ShardOutput&)>& emit) {
  ApplySplitsBefore(x.step);
  RegionId leaf = 0;
  if (!Settle(x, leaf)) return false;
  if (!ownership_.Keeps(leaf, layout_.index)) {
    ownership_.Count(leaf);
    if (x.step >= frontier_) foreign_.emplace(x.step, leaf);
    if (!Confirmed(x.step)) unconfirmed_[leaf].insert(x.step);
    return true;
  }
  if (!learner_.Holds(leaf)) {
    Wait("region " + std::to_string(leaf) + " from its owners " + OwnersText(leaf));
    return false;
  }
  // A split takes the next ids of the whole tree: every split before must be known.
  if (learner_.SearchesSplitNext(leaf) && !Known(x.step)) return false;
  emit(Learn(x, leaf));
  return true;
}

ShardOutput Shard::Learn(const Exemplar& x, RegionId leaf) {
  ShardOutput out;
  out.result = learner_.Learn(x.sm, x.s_next, x.step);
  ownership_.Count(leaf);
  MakeOutcome(learner_, out.result, x.step, out.outcome);
  for (const RegionUpdate& u : out.outcome.updates) {
    out.exemplars.push_back(learner_.exemplars(u.value.region).size());
  }
  const std::optional<SplitEvent>& split = out.result.split;
  if (split) {
    std::tie(out.left_owners, out.right_owners) = ownership_.Assign(*split);
    ownership_.Apply(*split, out.left_owners, out.right_owners);
    // Every owner of the parent sends a child that has new owners, so that
    // one of them is enough; those not among its owners let it go.
    const Owners& parent = ownership_.of(split->parent);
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
    unapplied_.erase(x.step);                             // a replica's copy may have come first
    split_of_.erase(split->parent);
  }
  AddOutcome(x.step, out.result.region, split.has_value());
  return out;
}

bool Shard::Known(std::uint64_t step) {
  if (frontier_ < step) {
    const auto it = foreign_.find(frontier_);
    const bool split = outcomes_.count(frontier_) != 0;  // its split is missing
    Wait(std::string(split ? "the split" : "the outcome") + " of step " +
         std::to_string(frontier_) +
         (it == foreign_.end() ? ""
                               : " from the owners " + OwnersText(it->second) + " of region " +
                                     std::to_string(it->second)));
    return false;
  }
  ApplySplitsBefore(step);
  return true;
}

bool Shard::Settle(const Exemplar& x, RegionId& leaf) {
  // Only the owners split a leaf, and they learn its steps in order: the
  // leaf holds SM(t) unless one of its steps before t split it.
  for (;;) {
    leaf = learner_.partition().Locate(x.sm);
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

void Shard::ApplySplitsBefore(std::uint64_t step) {
  // Below the frontier no split is missing: those not applied yet go in
  // step order, so that a split made here takes the next ids of the tree.
  const std::uint64_t bound = std::min(step, frontier_);
  while (!unapplied_.empty() && *unapplied_.begin() < bound) Apply(*unapplied_.begin());
}

void Shard::Apply(std::uint64_t split_step) {
  const KnownSplit& k = splits_.at(split_step);
  learner_.ApplyRemoteSplit(k.event);
  ownership_.Apply(k.event, k.left, k.right);
  unapplied_.erase(split_step);
  split_of_.erase(k.event.parent);
  AdoptPending();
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
    it = outcomes_.erase(it);
    ++frontier_;
  }
}

void Shard::AdoptPending() {
  for (auto it = pending_.begin(); it != pending_.end();) {
    const RegionId id = it->first;
    if (learner_.Holds(id)) {
      it = pending_.erase(it);
    } else if (learner_.partition().Contains(id) && learner_.partition().IsLeaf(id) &&
               ownership_.Keeps(id, layout_.index)) {
      learner_.Adopt(std::move(it->second.state));
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
}

std::optional<std::string> Shard::Blocker() const {
  if (queue_.empty()) return std::nullopt;
  return blocker_;
}

std::string Shard::OwnersText(RegionId id) const { return "predictor " + Text(ownership_.of(id)); }

}  // namespace iac
