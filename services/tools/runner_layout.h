// What `iac-tool export --runner-layout` takes from a recording (docs/tools.md):
// the samples of one run collected step by step, then written as iac-run's
// trace and splits (docs/runner.md) into any TraceSink.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/config/config.h"
#include "common/iac/partition.h"
#include "common/iac/spec.h"
#include "common/runner/runner.h"
#include "common/worlds/world.h"
#include "idl/iac.h"

namespace iac::mcap {
class McapReader;
}  // namespace iac::mcap

namespace iac::tools {

class RecordedRun {
 public:
  // The first world spec counts; later ones are ignored.
  void OnWorldSpec(const iac_msgs_WorldSpec& m);
  // The first sample of each kind for a step counts (a replayed or resent
  // sample does not overwrite it).
  void OnTransition(const iac_msgs_Transition& m);
  void OnMotorCommand(const iac_msgs_MotorCommand& m);
  void OnPredictionError(const iac_msgs_PredictionError& m);
  // Every split counts, in any order.
  void OnRegionSplit(const iac_msgs_RegionSplit& m);

  const std::optional<WorldSpec>& spec() const { return spec_; }
  const std::string& world_name() const { return world_name_; }
  std::size_t splits() const { return splits_.size(); }

  struct Written {
    std::uint64_t steps = 0;       // rows written
    std::uint64_t incomplete = 0;  // steps left out: no transition, no error, or a wrong size
  };
  // Writes into `sink`, in step order, each step that has its transition
  // (of spec()'s SM size) and its prediction error, with the greedy flag of
  // its motor command (true without one) and the labels of `labeller` (-1
  // where it throws; no labels without it); each split (in step order, stably)
  // right after the last step at or before its step, the rest at the end.
  // Requires spec().
  Written WriteTo(TraceSink& sink, const World* labeller) const;

 private:
  struct Step {
    std::vector<float> sm, s_next;
    bool have_transition = false, have_error = false;
    std::optional<bool> greedy;
    RegionId region = 0;
    double error = 0, progress = 0;
  };
  std::optional<WorldSpec> spec_;
  std::string world_name_;
  std::map<std::uint64_t, Step> steps_;
  std::vector<SplitEvent> splits_;
  std::set<RegionId> split_parents_;  // a split per parent (replicas publish copies)
};

// The world that labels a recording's steps: the one `config` (the
// recording's experiment.json, if any) configures, when it is the recorded
// world `world_name`; null when the tools do not simulate it.
std::unique_ptr<World> LabelWorld(const std::optional<Experiment>& config,
                                  const std::string& world_name);

// The experiment.json attachment of a recording, if it has a valid one (a
// refused one: a warning on stderr, and nullopt).
std::optional<Experiment> RecordedConfig(mcap::McapReader& r);

// The names of the values of the world's first label, the paper's figures 4
// and 8: the toy room's zones f1, f2, f3, the playground's action kinds look,
// bite, bash; empty for another world.
std::vector<std::string> LabelValueNames(const std::string& world_name);

}  // namespace iac::tools
