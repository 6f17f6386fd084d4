#include "common/iac/step.h"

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

void SetProgress(RegionValue& v, const ProgressUpdate& u) {
  v.progress = u.progress;
  v.mean_error = u.mean_error;
  v.errors = u.errors;
}

}  // namespace iac
