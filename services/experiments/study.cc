#include "services/experiments/study.h"

#include "services/experiments/batch.h"
#include "services/experiments/format.h"

namespace iac::experiments {

StudyPlan PlanStudy(const StudyOptions& o) {
  StudyPlan p;
  p.common = o;
  p.toy_runs = o.toy_runs;
  p.playground_runs = o.playground_runs;
  p.toy_steps = o.toy_steps;
  p.playground_steps = o.playground_steps;
  p.first_seed = o.seed;
  p.threads = o.threads;
  p.only = o.only;
  p.job_runs = o.job_runs;
  return p;
}

bool Selected(const StudyPlan& plan, const Setting& s) {
  return plan.only.empty() || s.name.find(plan.only) != std::string::npos;
}

void ForEachSetting(const StudyPlan& plan, StudyRunner& runner,
                    const std::function<void(const Setting&, const SettingResult&)>& done) {
  const std::vector<Setting> settings = Settings();
  for (std::size_t i = 0; i < settings.size(); ++i) {
    const Setting& s = settings[i];
    if (!Selected(plan, s)) continue;
    Log("study", "setting " + std::to_string(i + 1) + "/" + std::to_string(settings.size()) + ": " +
                     s.group + ": " + s.name);
    done(s, runner.Run(s));
  }
}

SettingResult StudyRunner::Run(const Setting& s) {
  SettingResult r;
  if (s.toy) r.toy = RunToy(s);
  if (s.playground) r.playground = RunPlayground(s);
  return r;
}

const analysis::TestSet& StudyRunner::TestSetFor(const ToyRoomParams& world) {
  Experiment e;
  e.toy_room = world;
  const std::string key = ToJson(e);
  if (!tests_.count(key)) {
    tests_[key] = analysis::MakeZoneTestSet(world, plan_.rules.test_seed, plan_.rules.test_size, 1);
  }
  return tests_[key];
}

ToyOutcome StudyRunner::RunToy(const Setting& s) {
  std::vector<std::string> sets = s.sets;
  sets.push_back("world=toy_room");
  sets.push_back("steps=" + std::to_string(plan_.toy_steps));
  const Experiment cfg = Resolve(plan_.common, sets);
  BatchOptions b{.runs = plan_.toy_runs,
                 .first_seed = plan_.first_seed,
                 .threads = plan_.threads,
                 .label = "study toy " + s.name,
                 .test = &TestSetFor(cfg.toy_room),
                 .eval_period = plan_.eval_period};
  const double u = cfg.toy_room.unlearnable_share;
  ToyOutcome out;
  out.setting = SummariseToy(s.name, source_.Batch(cfg, b), plan_.rules, u, plan_.eval_period);
  Experiment rc = cfg;
  rc.policy = PolicyParams{};
  rc.policy.kind = PolicyKind::kRandom;
  const std::string key = ToJson(rc);
  if (!randoms_.count(key)) {
    b.label = "study toy RANDOM for " + s.name;
    randoms_[key] = SummariseToy("RANDOM", source_.Batch(rc, b), plan_.rules, u, plan_.eval_period);
  }
  out.random = randoms_[key];
  return out;
}

PlayOutcome StudyRunner::RunPlayground(const Setting& s) {
  std::vector<std::string> sets = s.sets;
  sets.push_back("world=playground");
  sets.push_back("steps=" + std::to_string(plan_.playground_steps));
  const Experiment cfg = Resolve(plan_.common, sets);
  const BatchOptions b{.runs = plan_.playground_runs,
                       .first_seed = plan_.first_seed,
                       .threads = plan_.threads,
                       .label = "study playground " + s.name};
  const auto recs = source_.Batch(cfg, b);
  return {.summary = SummarisePlay(s.name, recs), .regions = Mean(Regions(recs))};
}

}  // namespace iac::experiments
