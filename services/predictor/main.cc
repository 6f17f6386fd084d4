// iac-predictor: the predictor-and-region service (iac::Learner over DDS), or
// one instance of N that share the regions out (docs/distribution.md).
#include "common/dds/service.h"
#include "services/predictor/predictor.h"

int main(int argc, char** argv) {
  iac::ShardLayout layout;
  bool joins = false;
  return iac::dds::ServiceMain(
      argc, argv, "predictor",
      "iac-predictor: learns every Transition with iac::Learner (regions, experts, paper\n"
      "§4.3-4.5) and publishes PredictionError, RegionSplit and RegionStats. With\n"
      "--predictors N, instance --shard K keeps its share of the regions, each kept\n"
      "by --replicas instances (docs/distribution.md).",
      [&](CLI::App& app) {
        app.add_option("--shard", layout.index,
                       "this instance's index K in 1..N (named predictor-K with N > 1)")
            ->capture_default_str();
        app.add_option("--replicas", layout.replicas,
                       "instances that keep each region (1..N); with 2 or more, a lost "
                       "instance leaves the others to go on")
            ->capture_default_str();
        app.add_flag("--join", joins,
                     "join a running set of --predictors N instances as instance --shard K > N "
                     "(docs/distribution.md, \"Joining and leaving\"); SIGUSR1 makes an "
                     "instance leave, handing its regions over");
      },
      [&](const iac::dds::ServiceOptions& o, const iac::Experiment& e) {
        iac::dds::ServiceOptions opts = o;
        layout.count = opts.predictors;
        if ((opts.name.empty() || opts.name == "predictor") && (layout.count > 1 || joins)) {
          opts.name = "predictor-" + std::to_string(layout.index);
        }
        return std::make_unique<iac::svc::Predictor>(opts, e, layout, joins);
      });
}
