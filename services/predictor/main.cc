// iac-predictor: the predictor-and-region service (iac::Learner over DDS), or
// one instance of N that share the regions out (docs/distribution.md).
#include "common/dds/service.h"
#include "services/predictor/predictor.h"

int main(int argc, char** argv) {
  iac::ShardLayout layout;
  bool joins = false;
  iac::svc::SnapshotOptions snapshots;
  std::string snapshot_dir;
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
        app.add_option("--snapshot-dir", snapshot_dir,
                       "write a snapshot of the learning state into DIR every --snapshot-every "
                       "steps, keeping the newest two; with --recover-from, start from the "
                       "newest whole one (docs/distribution.md, \"Snapshots\"; a single "
                       "predictor only so far)");
        app.add_option("--snapshot-every", snapshots.every, "steps between two snapshots (0: none)")
            ->capture_default_str();
      },
      [&](const iac::dds::ServiceOptions& o, const iac::Experiment& e) {
        iac::dds::ServiceOptions opts = o;
        layout.count = opts.predictors;
        if ((opts.name.empty() || opts.name == "predictor") && (layout.count > 1 || joins)) {
          opts.name = "predictor-" + std::to_string(layout.index);
        }
        snapshots.dir = snapshot_dir;
        return std::make_unique<iac::svc::Predictor>(opts, e, layout, joins, snapshots);
      });
}
