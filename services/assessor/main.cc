// iac-assessor: the learning-progress assessor (iac::ProgressAssessor over DDS).
#include "common/dds/service.h"
#include "services/assessor/assessor.h"

int main(int argc, char** argv) {
  return iac::dds::ServiceMain(
      argc, argv, "assessor",
      "iac-assessor: keeps each region's error list (paper §4.5), records every\n"
      "PredictionError, applies each RegionSplit after the error that caused it, and\n"
      "publishes LearningProgress.",
      nullptr, [](const iac::dds::ServiceOptions& o, const iac::Experiment& e) {
        return std::make_unique<iac::svc::Assessor>(o, e);
      });
}
