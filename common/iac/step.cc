#include "common/iac/step.h"

#include <cstdio>
#include <stdexcept>
#include <string>

namespace iac {
namespace {

ProgressUpdate ValuesOf(const ProgressAssessor& assessor, RegionId id) {
  const ErrorWindow& w = assessor.at(id);
  return ProgressUpdate{id, w.progress(), w.mean_error(), w.count()};
}

}  // namespace

std::vector<ProgressUpdate> RecordProgress(ProgressAssessor& assessor, RegionId region,
                                           double error, const std::optional<SplitEvent>& split) {
  if (split && split->parent != region) {
    throw std::invalid_argument("split of region " + std::to_string(split->parent) +
                                " with an error made in region " + std::to_string(region));
  }
  assessor.at(region);  // throws before anything changes
  if (split && (assessor.Contains(split->left) || assessor.Contains(split->right))) {
    throw std::invalid_argument("split of region " + std::to_string(region) +
                                " names child ids already in use");
  }
  assessor.Record(region, error);
  std::vector<ProgressUpdate> out{ValuesOf(assessor, region)};
  if (split) {
    assessor.Split(*split);
    out.push_back(ValuesOf(assessor, split->left));
    out.push_back(ValuesOf(assessor, split->right));
  }
  return out;
}

void CheckSplitFits(const SplitEvent& split, const WorldSpec& spec) {
  if (split.dim >= spec.sm_dim()) {
    throw std::invalid_argument("split of region " + std::to_string(split.parent) +
                                " cuts dimension " + std::to_string(split.dim) + ", SM has " +
                                std::to_string(spec.sm_dim()));
  }
  const double lo = spec.sm_lo(split.dim), hi = spec.sm_hi(split.dim);
  if (!(split.cut >= lo && split.cut <= hi)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, " at %.9g, outside [%.9g, %.9g]", split.cut, lo, hi);
    throw std::invalid_argument("split of region " + std::to_string(split.parent) +
                                " cuts dimension " + std::to_string(split.dim) + buf);
  }
}

void CheckOutcomeFits(std::span<const float> mean_outcome, const WorldSpec& spec) {
  if (mean_outcome.size() != spec.sensor_dim()) {
    throw std::invalid_argument("mean_outcome has " + std::to_string(mean_outcome.size()) +
                                " values, the world has " + std::to_string(spec.sensor_dim()) +
                                " sensors");
  }
}

void SetProgress(RegionValue& v, const ProgressUpdate& u) {
  v.progress = u.progress;
  v.mean_error = u.mean_error;
  v.errors = u.errors;
}

}  // namespace iac
