// iac-selector: the action selector (iac::Policy over DDS), lockstep or free-running.
#include "common/dds/service.h"
#include "services/selector/selector.h"

int main(int argc, char** argv) {
  std::string mode = "lockstep";
  return iac::dds::ServiceMain(
      argc, argv, "selector",
      "iac-selector: chooses each MotorCommand with iac::Policy (paper §4.6) over a replica\n"
      "of the region partition (RegionSplit) and the regions' LearningProgress and\n"
      "RegionStats; in lockstep it decides step t+1 only once step t's results are in.\n"
      "Started again with the same flags after it died, it resumes the run in progress\n"
      "where the world waits (policies IAC, MAX and RANDOM; docs/architecture.md).",
      [&](CLI::App& app) {
        app.add_option("--mode", mode,
                       "lockstep: decide t+1 once step t's progress is in (equals iac-run); "
                       "free: decide as soon as S(t) is in, on the latest progress")
            ->check(CLI::IsMember({"lockstep", "free"}))
            ->capture_default_str();
      },
      [&](const iac::dds::ServiceOptions& o, const iac::Experiment& e) {
        return std::make_unique<iac::svc::Selector>(
            o, e,
            mode == "free" ? iac::svc::Selector::Mode::kFree : iac::svc::Selector::Mode::kLockstep);
      });
}
