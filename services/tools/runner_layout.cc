#include "services/tools/runner_layout.h"

#include <algorithm>
#include <span>

#include "common/dds/convert.h"

namespace iac::tools {

void RecordedRun::OnWorldSpec(const iac_msgs_WorldSpec& m) {
  if (spec_) return;
  spec_ = dds::ToWorldSpec(m);
  world_name_ = std::string(dds::View(m.world));
}

void RecordedRun::OnTransition(const iac_msgs_Transition& m) {
  Step& x = steps_[m.step];
  if (x.have_transition) return;
  x.have_transition = true;
  x.sm.assign(dds::Values(m.sm).begin(), dds::Values(m.sm).end());
  x.s_next.assign(dds::Values(m.s_next).begin(), dds::Values(m.s_next).end());
}

void RecordedRun::OnMotorCommand(const iac_msgs_MotorCommand& m) {
  Step& x = steps_[m.step];
  if (!x.greedy) x.greedy = m.greedy;
}

void RecordedRun::OnPredictionError(const iac_msgs_PredictionError& m) {
  Step& x = steps_[m.step];
  if (x.have_error) return;
  x.have_error = true;
  x.region = m.region;
  x.error = m.error;
  x.progress = m.progress;
}

void RecordedRun::OnRegionSplit(const iac_msgs_RegionSplit& m) {
  // With predictor replicas every owner publishes the split (docs/distribution.md).
  const SplitEvent s = dds::ToSplitEvent(m);
  if (split_parents_.insert(s.parent).second) splits_.push_back(s);
}

RecordedRun::Written RecordedRun::WriteTo(TraceSink& sink, const World* labeller) const {
  std::vector<SplitEvent> splits = splits_;
  std::stable_sort(splits.begin(), splits.end(),
                   [](const SplitEvent& a, const SplitEvent& b) { return a.step < b.step; });
  const std::size_t md = spec_->motor_dim();
  std::vector<int> lab(labeller ? labeller->LabelNames().size() : 0);
  Written n;
  std::size_t next_split = 0;
  for (const auto& [step, x] : steps_) {
    if (!x.have_transition || !x.have_error || x.sm.size() != spec_->sm_dim()) {
      ++n.incomplete;
      continue;
    }
    const std::span<const float> sm(x.sm);
    const std::span<const float> m = sm.subspan(0, md), s = sm.subspan(md);
    if (labeller) {
      try {
        labeller->Label(m, x.s_next, lab);
      } catch (const std::exception&) {
        std::fill(lab.begin(), lab.end(), -1);
      }
    }
    sink.OnStep(StepRow{.step = step,
                        .m = m,
                        .s = s,
                        .s_next = x.s_next,
                        .region = x.region,
                        .error = x.error,
                        .progress = x.progress,
                        .greedy = x.greedy.value_or(true),
                        .labels = lab});
    ++n.steps;
    while (next_split < splits.size() && splits[next_split].step <= step)
      sink.OnSplit(splits[next_split++]);
  }
  while (next_split < splits.size()) sink.OnSplit(splits[next_split++]);
  return n;
}

std::unique_ptr<World> LabelWorld(const std::optional<Experiment>& config,
                                  const std::string& world_name) {
  try {
    Experiment e = config.value_or(Experiment{});
    if (!config) e.world = ParseWorldKind(world_name);
    if (e.world == ParseWorldKind(world_name)) return MakeWorld(e);
  } catch (const std::exception&) {
  }
  return nullptr;
}

std::vector<std::string> LabelValueNames(const std::string& world_name) {
  if (world_name == "toy_room") return {"f1", "f2", "f3"};
  if (world_name == "playground") return {"look", "bite", "bash"};
  return {};
}

}  // namespace iac::tools
