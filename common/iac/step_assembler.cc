#include "common/iac/step_assembler.h"

#include <stdexcept>

namespace iac {
namespace {
std::string Str(std::uint64_t v) { return std::to_string(v); }
}  // namespace

void StepAssembler::Begin(std::uint64_t step, RegionId region, const Partition& replica) {
  in_flight_ = true;
  replica_ = &replica;
  step_ = step;
  region_ = region;
}

void StepAssembler::CheckInFlight(std::uint64_t step, RegionId region) const {
  if (!in_flight_ || step != step_) {
    throw std::invalid_argument("not the step in flight (" + Str(step_) +
                                (in_flight_ ? ")" : ", not yet decided)"));
  }
  if (region != region_ && replica_->Contains(region)) {
    throw std::invalid_argument("region " + Str(region) +
                                " is neither the region of the step's SM (" + Str(region_) +
                                ") nor a new one");
  }
}

void StepAssembler::AddSplit(const SplitEvent& s) {
  CheckInFlight(s.step, s.parent);
  if (s.parent != region_) {
    throw std::invalid_argument("splits region " + Str(s.parent) + ", the step's SM is in region " +
                                Str(region_));
  }
  if (replica_->Contains(s.left) || replica_->Contains(s.right)) {
    throw std::invalid_argument("child ids already in use");
  }
  if (split_) throw std::invalid_argument("a second split in one step");
  split_ = s;
}

void StepAssembler::AddProgress(RegionId region, const ProgressRecord& r) {
  CheckInFlight(r.step, region);
  if (r.step_region != region_) {
    throw std::invalid_argument("error recorded in region " + Str(r.step_region) +
                                ", the step's SM is in region " + Str(region_));
  }
  if (progress_.count(region)) throw std::invalid_argument("duplicate progress of the region");
  progress_.emplace(region, r);
}

void StepAssembler::AddStats(RegionId region, StatsRecord r) {
  CheckInFlight(r.step, region);
  if (stats_.count(region)) throw std::invalid_argument("duplicate statistics of the region");
  stats_.emplace(region, std::move(r.mean_outcome));
}

std::optional<std::pair<Refusal::Part, std::string>> StepAssembler::Missing() const {
  if (!in_flight_) return std::nullopt;
  std::vector<RegionId> regions = {region_};
  const auto rec = progress_.find(region_);
  if (rec != progress_.end() && rec->second.split) {
    if (!split_) return std::pair{Refusal::kSplit, "the split of region " + Str(region_)};
    regions.push_back(split_->left);
    regions.push_back(split_->right);
  }
  for (RegionId id : regions) {
    if (!progress_.count(id)) {
      return std::pair{Refusal::kProgress, "the learning progress of region " + Str(id)};
    }
    if (!stats_.count(id)) {
      return std::pair{Refusal::kStats, "the statistics of region " + Str(id)};
    }
  }
  return std::nullopt;
}

RegionUpdate StepAssembler::Take(RegionId id) {
  RegionUpdate u{progress_.at(id).value, std::move(stats_.at(id))};
  progress_.erase(id);
  stats_.erase(id);
  return u;
}

std::optional<StepOutcome> StepAssembler::TryComplete(std::vector<Refusal>& refused) {
  if (!in_flight_ || !Has(region_)) return std::nullopt;
  const ProgressRecord rec = progress_.at(region_);
  if (rec.split && (!split_ || !Has(split_->left) || !Has(split_->right))) return std::nullopt;
  StepOutcome o{
      .step = step_, .region = region_, .error = rec.step_error, .split = {}, .updates = {}};
  o.updates.push_back(Take(region_));
  if (rec.split) {
    o.split = split_;
    o.updates.push_back(Take(split_->left));
    o.updates.push_back(Take(split_->right));
  } else if (split_) {
    refused.push_back({Refusal::kSplit, step_, "the step's progress reports no split"});
  }
  for (const auto& [id, p] : progress_) {
    refused.push_back(
        {Refusal::kProgress, step_, "region " + Str(id) + " is not part of the step"});
  }
  for (const auto& [id, s] : stats_) {
    refused.push_back({Refusal::kStats, step_, "region " + Str(id) + " is not part of the step"});
  }
  progress_.clear();
  stats_.clear();
  split_.reset();
  in_flight_ = false;
  return o;
}

}  // namespace iac
