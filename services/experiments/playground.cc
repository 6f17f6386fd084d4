#include "services/experiments/playground.h"

#include <chrono>

#include "services/experiments/format.h"

namespace iac::experiments {
namespace {

// Runs one batch of the plan and returns its wall time.
double TimedBatch(const Experiment& cfg, const PlaygroundPlan& plan, const std::string& label,
                  std::vector<RunRecord>& recs) {
  const BatchOptions b{
      .runs = plan.runs, .first_seed = plan.first_seed, .threads = plan.threads, .label = label};
  const auto t0 = std::chrono::steady_clock::now();
  recs = RunBatch(cfg, b);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

PlaygroundPlan PlanPlayground(const PlaygroundOptions& o) {
  PlaygroundPlan p;
  p.iac = Resolve(o, {"world=playground", "steps=" + std::to_string(o.steps)});
  p.random = p.iac;
  p.random.policy.kind = PolicyKind::kRandom;
  p.runs = o.runs;
  p.first_seed = o.seed;
  p.steps = o.steps;
  p.threads = o.threads;
  return p;
}

PlaygroundData RunPlayground(const PlaygroundPlan& plan, const std::filesystem::path& out) {
  PlaygroundData d;
  d.plan = plan;
  d.wall_iac = TimedBatch(plan.iac, plan, "playground IAC", d.iac);
  d.wall_random = TimedBatch(plan.random, plan, "playground RANDOM", d.random);
  d.iac_summary = SummarisePlay("IAC", d.iac);
  d.random_summary = SummarisePlay("RANDOM", d.random);
  d.typical_seed = d.iac.empty() ? plan.first_seed : d.iac[TypicalRun(d.iac_summary)].seed;
  Log("playground", "typical run: seed " + std::to_string(d.typical_seed));
  d.typical = RunToFolder(plan.iac, d.typical_seed, out / "typical", nullptr, 0);
  return d;
}

}  // namespace iac::experiments
