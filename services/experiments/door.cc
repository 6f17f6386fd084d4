#include "services/experiments/door.h"

#include "services/experiments/format.h"

namespace iac::experiments {
namespace {

// The share of ones in labels [begin, end).
double Share(const std::vector<int>& v, std::size_t begin, std::size_t end) {
  if (end <= begin) return 0.0;
  std::size_t ones = 0;
  for (std::size_t i = begin; i < end; ++i) ones += v[i] == 1 ? 1u : 0u;
  return static_cast<double>(ones) / static_cast<double>(end - begin);
}

}  // namespace

std::vector<DoorSetting> DoorSettings() {
  return {
      {"paper", {}},
      {"min_child=50", {"regions.min_child_size=50"}},
      {"balanced ties", {"regions.balanced_ties=true"}},
      {"preset toy-shift",
       {"progress.smoothing=200", "progress.window=100", "policy.epsilon=0.05"}},
  };
}

DoorRun MeasureDoorRun(const RunRecord& r) {
  DoorRun d;
  d.seed = r.seed;
  const std::size_t n = r.area.size();
  d.room = Share(r.area, 0, n);
  d.door_open = Share(r.door, 0, n);
  d.open_room = Share(r.open_room, 0, n);
  for (std::size_t b = 0; b < n; b += 1000) {
    d.open_room_windows.push_back(Share(r.open_room, b, std::min(n, b + 1000)));
  }
  d.mse = r.mse;
  d.final_mse = r.mse.empty() ? 0.0 : r.mse.back();
  d.regions = r.regions;
  d.splits = r.splits;
  d.single_cuts = r.single_cuts;
  return d;
}

DoorPlan PlanDoor(const DoorOptions& o) {
  DoorPlan p;
  const std::vector<std::string> base{"world=door_room", "steps=" + std::to_string(o.steps)};
  for (const DoorSetting& s : DoorSettings()) {
    if (!o.only.empty() && s.name.find(o.only) == std::string::npos) continue;
    std::vector<std::pair<std::string, Experiment>> configs;
    for (const std::string& policy : o.policies) {
      std::vector<std::string> sets = base;
      sets.insert(sets.end(), s.sets.begin(), s.sets.end());
      sets.push_back("policy.kind=" + policy);
      configs.emplace_back(policy, Resolve(o, sets));
    }
    p.configs.emplace_back(s, std::move(configs));
  }
  p.runs = o.runs;
  p.first_seed = o.seed;
  p.steps = o.steps;
  p.threads = o.threads;
  return p;
}

std::vector<DoorBatch> RunDoor(const DoorPlan& plan) {
  std::vector<DoorBatch> out;
  if (plan.configs.empty()) return out;
  const Experiment& first = plan.configs.front().second.front().second;
  const auto test = analysis::MakeOpenRoomTestSet(first.door_room, plan.test_seed, plan.test_size);
  for (const auto& [setting, configs] : plan.configs) {
    for (const auto& [policy, cfg] : configs) {
      const BatchOptions b{.runs = plan.runs,
                           .first_seed = plan.first_seed,
                           .threads = plan.threads,
                           .label = "door " + setting.name + " " + policy,
                           .test = &test,
                           .eval_period = plan.eval_period};
      DoorBatch batch{.setting = setting.name, .policy = policy, .runs = {}};
      for (const RunRecord& r : RunBatch(cfg, b)) batch.runs.push_back(MeasureDoorRun(r));
      out.push_back(std::move(batch));
    }
  }
  return out;
}

}  // namespace iac::experiments
