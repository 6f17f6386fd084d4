// iac-predictor: the predictor-and-region service (iac::Learner over DDS).
#include "common/dds/service.h"
#include "services/predictor/predictor.h"

int main(int argc, char** argv) {
  return iac::dds::ServiceMain(
      argc, argv, "predictor",
      "iac-predictor: learns every Transition with iac::Learner (regions, experts, paper\n"
      "§4.3-4.5) and publishes PredictionError, RegionSplit and RegionStats.",
      nullptr, [](const iac::dds::ServiceOptions& o, const iac::Experiment& e) {
        return std::make_unique<iac::svc::Predictor>(o, e);
      });
}
