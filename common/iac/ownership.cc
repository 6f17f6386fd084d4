#include "common/iac/ownership.h"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>
#include <tuple>

namespace iac {

std::string Text(const Owners& o) {
  std::string s;
  for (std::uint32_t i : o) s += (s.empty() ? "" : ",") + std::to_string(i);
  return "{" + s + "}";
}

bool Contains(const Owners& o, std::uint32_t index) {
  return std::binary_search(o.begin(), o.end(), index);
}

Ownership::Ownership(std::uint32_t count, std::uint32_t replicas)
    : replicas_(replicas), members_(count) {
  std::iota(members_.begin(), members_.end(), 1u);
  Owners root(replicas);
  std::iota(root.begin(), root.end(), 1u);
  regions_.push_back(Region{std::move(root), 0, 0, std::nullopt});
}

const Owners& Ownership::of(RegionId id) const {
  static const Owners kNone;
  return id < regions_.size() ? regions_[id].owners : kNone;
}

bool Ownership::Keeps(RegionId id, std::uint32_t index) const { return Contains(of(id), index); }

bool Ownership::LeafAt(RegionId id, std::uint64_t at) const {
  const Region& r = regions_[id];
  const bool made = id == 0 || (!r.owners.empty() && r.made < at);
  return made && !(r.split && *r.split < at);
}

std::vector<std::uint64_t> Ownership::Loads(std::uint64_t before) const {
  std::vector<std::uint64_t> load(kMaxInstances, 0);
  for (std::size_t id = 0; id < regions_.size(); ++id) {
    if (!LeafAt(static_cast<RegionId>(id), before)) continue;
    for (std::uint32_t i : regions_[id].owners) load[i - 1] += regions_[id].count;
  }
  return load;
}

void Ownership::Count(std::uint64_t step, RegionId region) {
  ++regions_.at(region).grown;
  counted_.emplace_back(step, region);
}

void Ownership::Forget(std::uint64_t below) {
  while (!counted_.empty() && counted_.front().first < below) counted_.pop_front();
}

std::vector<std::uint64_t> Ownership::Weights(std::uint64_t before) const {
  std::vector<std::uint64_t> later(regions_.size(), 0);  // steps counted at or after `before`
  for (auto it = counted_.rbegin(); it != counted_.rend() && it->first >= before; ++it) {
    ++later[it->second];
  }
  std::vector<std::uint64_t> load(kMaxInstances, 0);
  for (std::size_t id = 0; id < regions_.size(); ++id) {
    if (!LeafAt(static_cast<RegionId>(id), before)) continue;
    const Region& r = regions_[id];
    for (std::uint32_t i : r.owners) load[i - 1] += r.count + r.grown - later[id];
  }
  return load;
}

std::uint32_t Ownership::Lightest(const std::vector<std::uint64_t>& load,
                                  const Owners& except) const {
  std::uint32_t best = 0;
  for (std::uint32_t i : members_) {
    if (Contains(except, i)) continue;
    if (best == 0 || load[i - 1] < load[best - 1]) best = i;
  }
  return best;
}

std::pair<Owners, Owners> Ownership::Assign(const SplitEvent& split) const {
  const Region& parent = regions_.at(split.parent);
  std::vector<std::uint64_t> load = Weights(split.step);
  std::uint64_t counted = parent.count + parent.grown;  // the parent's weight before the step
  for (auto it = counted_.rbegin(); it != counted_.rend() && it->first >= split.step; ++it) {
    counted -= it->second == split.parent;
  }
  for (std::uint32_t i : parent.owners) load[i - 1] = load[i - 1] - counted + split.left_count;
  Owners right;
  while (right.size() < replicas_) {
    right.push_back(Lightest(load, right));
    std::sort(right.begin(), right.end());
  }
  return {parent.owners, right};
}

void Ownership::Check(const Owners& o, RegionId id) const {
  bool ok = o.size() == replicas_ && std::is_sorted(o.begin(), o.end()) &&
            std::adjacent_find(o.begin(), o.end()) == o.end();
  for (std::uint32_t i : o) ok = ok && i >= 1 && i <= kMaxInstances;
  if (!ok) {
    throw std::invalid_argument("owners " + Text(o) + " of region " + std::to_string(id) +
                                " are not " + std::to_string(replicas_) +
                                " distinct instance indices in [1, " +
                                std::to_string(kMaxInstances) + "]");
  }
}

void Ownership::Apply(const SplitEvent& split, const Owners& left, const Owners& right) {
  Check(left, split.left);
  Check(right, split.right);
  // Splits may be recorded in any order: a child's own split may be known first.
  const std::size_t size = std::max<std::size_t>(split.right, split.parent) + 1;
  if (regions_.size() < size) regions_.resize(size);
  for (auto [id, owners, n] : {std::tuple{split.left, &left, split.left_count},
                               std::tuple{split.right, &right, split.right_count}}) {
    Region& r = regions_[id];
    r.owners = *owners;
    r.made = split.step;
    r.count = n;
  }
  regions_[split.parent].split = split.step;
}

void Ownership::Join(std::uint32_t index, std::uint64_t at) {
  if (index < 1 || index > kMaxInstances || Contains(members_, index)) {
    throw std::invalid_argument("predictor " + std::to_string(index) + " cannot join the members " +
                                Text(members_));
  }
  members_.insert(std::upper_bound(members_.begin(), members_.end(), index), index);
  // The one that joins counts the steps from `at` on: so does every member.
  for (Region& r : regions_) r.grown = 0;
  for (auto it = counted_.rbegin(); it != counted_.rend() && it->first >= at; ++it) {
    ++regions_[it->second].grown;
  }
}

std::vector<std::pair<RegionId, Owners>> Ownership::Leave(std::uint32_t index, std::uint64_t at) {
  if (!Contains(members_, index) || members_.size() <= replicas_) {
    throw std::invalid_argument("predictor " + std::to_string(index) +
                                " cannot leave the members " + Text(members_) + " with " +
                                std::to_string(replicas_) + " replica(s) a region");
  }
  std::vector<std::uint64_t> load = Loads(at);
  members_.erase(std::lower_bound(members_.begin(), members_.end(), index));
  std::vector<std::pair<RegionId, Owners>> moved;
  for (std::size_t id = 0; id < regions_.size(); ++id) {
    Region& r = regions_[id];
    if (!LeafAt(static_cast<RegionId>(id), at) || !Contains(r.owners, index)) continue;
    const std::uint32_t to = Lightest(load, r.owners);
    load[index - 1] -= r.count;
    load[to - 1] += r.count;
    r.owners.erase(std::lower_bound(r.owners.begin(), r.owners.end(), index));
    r.owners.insert(std::upper_bound(r.owners.begin(), r.owners.end(), to), to);
    moved.emplace_back(static_cast<RegionId>(id), r.owners);
  }
  return moved;
}

std::vector<RegionId> Ownership::LeavesOf(std::uint32_t index, std::uint64_t at) const {
  std::vector<RegionId> ids;
  for (std::size_t id = 0; id < regions_.size(); ++id) {
    const auto r = static_cast<RegionId>(id);
    if (LeafAt(r, at) && Keeps(r, index)) ids.push_back(r);
  }
  return ids;
}

}  // namespace iac
