#include "services/experiments/toy_room.h"

#include <chrono>

#include "services/experiments/format.h"

namespace iac::experiments {

ToyRoomPlan PlanToyRoom(const ToyRoomOptions& o) {
  ToyRoomPlan p;
  const std::vector<std::string> toy{"world=toy_room", "steps=" + std::to_string(o.steps)};
  p.base = Resolve(o, toy);
  for (const std::string& policy : o.policies) {
    std::vector<std::string> sets = toy;
    sets.push_back("policy.kind=" + policy);
    p.policies.emplace_back(policy, Resolve(o, sets));
  }
  p.runs = o.runs;
  p.first_seed = o.seed;
  p.steps = o.steps;
  p.threads = o.threads;
  return p;
}

ToyRoomData RunToyRoom(const ToyRoomPlan& plan, const std::filesystem::path& out) {
  const ToyRules& rules = plan.rules;
  const auto test =
      analysis::MakeZoneTestSet(plan.base.toy_room, rules.test_seed, rules.test_size, 1);
  Log("toy-room", "f2 test set: " + std::to_string(test.size()) +
                      " transitions of a random run (seed " + std::to_string(rules.test_seed) +
                      ")");
  ToyRoomData data{.plan = plan, .test_size = test.size(), .batches = {}};
  for (const auto& [policy, cfg] : plan.policies) {
    Log("toy-room", policy + ": typical run, seed " + std::to_string(plan.first_seed));
    RunToFolder(cfg, plan.first_seed, out / ("typical_" + policy), &test, plan.eval_period);
    const BatchOptions b{.runs = plan.runs,
                         .first_seed = plan.first_seed,
                         .threads = plan.threads,
                         .label = "toy-room " + policy,
                         .test = &test,
                         .eval_period = plan.eval_period};
    const auto t0 = std::chrono::steady_clock::now();
    PolicyBatch batch{.policy = policy, .runs = RunBatch(cfg, b), .wall_seconds = 0};
    batch.wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    data.batches.push_back(std::move(batch));
  }
  return data;
}

}  // namespace iac::experiments
