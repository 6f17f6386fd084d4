#include "common/iac/resume.h"

#include <algorithm>
#include <optional>
#include <set>
#include <stdexcept>

namespace iac {
namespace {

std::string Str(std::uint64_t v) { return std::to_string(v); }

// The splits of steps up to `last`, in step order, and the leaves they make;
// nullopt (with `missing` set) if a split's parent is not a leaf by then.
std::optional<std::set<RegionId>> Leaves(const RunHistory& h, std::uint64_t last,
                                         std::vector<SplitEvent>& splits, std::string& missing) {
  for (const SplitEvent& s : h.splits) {
    if (s.step <= last) splits.push_back(s);
  }
  std::stable_sort(splits.begin(), splits.end(),
                   [](const SplitEvent& a, const SplitEvent& b) { return a.step < b.step; });
  Partition partition;
  std::set<RegionId> leaves = {partition.root()};
  for (const SplitEvent& s : splits) {
    if (!leaves.count(s.parent)) {
      missing =
          "the split that makes region " + Str(s.parent) + " (split at step " + Str(s.step) + ")";
      return std::nullopt;
    }
    try {
      partition.Apply(s);
    } catch (const std::invalid_argument& e) {
      missing = std::string("a consistent partition: ") + e.what();
      return std::nullopt;
    }
    leaves.erase(s.parent);
    leaves.insert(s.left);
    leaves.insert(s.right);
  }
  return leaves;
}

// Whether step `last` is complete: its region's progress, and after a split
// both children's progress and statistics of that step.
bool LastStepComplete(const RunHistory& h, std::uint64_t last,
                      const std::vector<SplitEvent>& splits, std::string& missing) {
  const ProgressRecord* rec = nullptr;
  RegionId region = 0;
  for (const auto& [id, r] : h.progress) {
    if (r.step == last && id == r.step_region) {
      rec = &r;
      region = id;
    }
  }
  if (!rec) {
    missing = "the learning progress of step " + Str(last);
    return false;
  }
  std::vector<RegionId> touched = {region};
  if (rec->split) {
    const auto s = std::find_if(splits.begin(), splits.end(), [&](const SplitEvent& e) {
      return e.step == last && e.parent == region;
    });
    if (s == splits.end()) {
      missing = "the split of region " + Str(region) + " at step " + Str(last);
      return false;
    }
    touched = {s->left, s->right};
  }
  for (RegionId id : touched) {
    const auto p = h.progress.find(id);
    const auto st = h.stats.find(id);
    if (p == h.progress.end() || p->second.step != last) {
      missing = "the learning progress of region " + Str(id) + " at step " + Str(last);
      return false;
    }
    if (st == h.stats.end() || st->second.step != last) {
      missing = "the statistics of region " + Str(id) + " at step " + Str(last);
      return false;
    }
  }
  return true;
}

// Every leaf's latest value (what Learner::Learn last set in its table).
bool LeafValues(const RunHistory& h, const std::set<RegionId>& leaves,
                std::vector<RegionUpdate>& out, std::string& missing) {
  for (RegionId id : leaves) {
    const auto p = h.progress.find(id);
    if (p == h.progress.end()) {
      missing = "the learning progress of region " + Str(id);
      return false;
    }
    if (p->second.step_region == id && p->second.split) {
      missing = "the split of region " + Str(id) + " at step " + Str(p->second.step);
      return false;
    }
    const auto st = h.stats.find(id);
    if (st == h.stats.end()) {
      missing = "the statistics of region " + Str(id);
      return false;
    }
    out.push_back(RegionUpdate{p->second.value, st->second.mean_outcome});
  }
  return true;
}

}  // namespace

void RunHistory::AddProgress(RegionId region, const ProgressRecord& r) {
  const auto it = progress.find(region);
  if (it != progress.end() && it->second.step >= r.step) {
    throw std::invalid_argument("not newer than the progress of region " + Str(region) +
                                " already in (step " + Str(it->second.step) + ")");
  }
  progress.insert_or_assign(region, r);
}

void RunHistory::AddStats(RegionId region, StatsRecord r) {
  const auto it = stats.find(region);
  if (it != stats.end() && it->second.step >= r.step) {
    throw std::invalid_argument("not newer than the statistics of region " + Str(region) +
                                " already in (step " + Str(it->second.step) + ")");
  }
  stats.insert_or_assign(region, std::move(r));
}

std::variant<ResumePoint, std::string> BuildResumePoint(std::uint64_t k, std::uint64_t draws,
                                                        std::vector<std::uint64_t> visits,
                                                        const RunHistory& h) {
  if (k == 0) throw std::invalid_argument("BuildResumePoint at step 0: nothing to resume");
  ResumePoint p{.step = k,
                .policy_draws = draws,
                .policy_visits = std::move(visits),
                .splits = {},
                .values = {}};
  std::string missing;
  const auto leaves = Leaves(h, k - 1, p.splits, missing);
  if (!leaves) return missing;
  if (!LastStepComplete(h, k - 1, p.splits, missing)) return missing;
  if (!LeafValues(h, *leaves, p.values, missing)) return missing;
  return p;
}

}  // namespace iac
