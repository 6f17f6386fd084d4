// The step protocol without DDS (common/iac/step.h, decider.h, resume.h,
// step_assembler.h): progress recorded once for learner and assessor, the
// Decider equal to the policy driven on the learner's own table (the runner
// before the protocol existed), a resume at every step of a run equal to the
// uninterrupted run under every policy option, and the assembly of a step
// from its parts in any order.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <variant>

#include "common/config/config.h"
#include "common/iac/decider.h"
#include "common/iac/learner.h"
#include "common/iac/resume.h"
#include "common/iac/step.h"
#include "common/iac/step_assembler.h"

namespace iac {
namespace {

// --- RecordProgress: hand-worked windows ---------------------------------

TEST(RecordProgress, HandWorkedWindowAndSplit) {
  // θ = 1, τ = 1: mean of the last 2 errors, LP = older mean − newer mean
  // once θ+τ+1 = 3 errors are in.
  ProgressParams p;
  p.smoothing = 1;
  p.window = 1;
  ProgressAssessor a(p);
  auto u = RecordProgress(a, 0, 4.0, std::nullopt);
  ASSERT_EQ(u.size(), 1u);
  EXPECT_EQ(u[0], (ProgressUpdate{0, 0.0, 4.0, 1}));
  RecordProgress(a, 0, 2.0, std::nullopt);
  u = RecordProgress(a, 0, 0.0, std::nullopt);
  // newer mean (2+0)/2 = 1, older (4+2)/2 = 3: LP = 2.
  EXPECT_EQ(u[0], (ProgressUpdate{0, 2.0, 1.0, 3}));
  SplitEvent s;
  s.step = 3;
  s.parent = 0;
  s.left = 1;
  s.right = 2;
  u = RecordProgress(a, 0, 1.0, s);
  // The error goes in first (newer (0+1)/2 = 0.5, older (2+0)/2 = 1), then
  // both children inherit the list.
  ASSERT_EQ(u.size(), 3u);
  EXPECT_EQ(u[0], (ProgressUpdate{0, 0.5, 0.5, 4}));
  EXPECT_EQ(u[1], (ProgressUpdate{1, 0.5, 0.5, 4}));
  EXPECT_EQ(u[2], (ProgressUpdate{2, 0.5, 0.5, 4}));
  EXPECT_FALSE(a.Contains(0));
}

TEST(RecordProgress, RefusesWithoutChangingAnything) {
  ProgressAssessor a(ProgressParams{});
  EXPECT_THROW(RecordProgress(a, 7, 1.0, std::nullopt), std::invalid_argument);
  SplitEvent s;
  s.parent = 3;
  s.left = 1;
  s.right = 2;
  EXPECT_THROW(RecordProgress(a, 0, 1.0, s), std::invalid_argument);
  s.parent = 0;
  s.left = 0;  // a child id in use
  EXPECT_THROW(RecordProgress(a, 0, 1.0, s), std::invalid_argument);
  EXPECT_EQ(a.at(0).count(), 0u);
}

// --- A recorded run -------------------------------------------------------

Experiment Config(const std::vector<std::string>& sets) {
  std::vector<std::string> all = {"world=toy_room", "regions.split_threshold=25"};
  all.insert(all.end(), sets.begin(), sets.end());
  return LoadExperiment(std::nullopt, all);
}

// One step as the uninterrupted run made it.
struct Step {
  std::vector<float> s;
  Decision decision;
  StepOutcome outcome;
  std::uint64_t draws = 0;            // once M(t) was chosen
  std::vector<std::uint64_t> visits;  // once M(t) was chosen
};

// Runs `steps` steps with a Decider and a Learner, as iac::Runner does.
std::vector<Step> Record(const Experiment& e, std::uint64_t steps) {
  auto world = MakeWorld(e);
  world->Reset(e.seed);
  Learner learner(world->spec(), e.expert, e.regions, e.progress);
  Decider decider(e.policy, e.progress, world->spec(), e.seed);
  std::vector<Step> out;
  for (std::uint64_t t = 0; t < steps; ++t) {
    Step st;
    st.s.assign(world->sensors().begin(), world->sensors().end());
    st.decision = decider.Decide(t, st.s);
    st.draws = decider.policy().rng().draws();
    st.visits = decider.policy().Visits();
    const std::vector<float> sm(decider.sm().begin(), decider.sm().end());
    world->Act(st.decision.action);
    const std::vector<float> next(world->sensors().begin(), world->sensors().end());
    st.outcome = MakeOutcome(learner, learner.Learn(sm, next, t), t);
    decider.Apply(st.outcome);
    out.push_back(std::move(st));
  }
  return out;
}

bool SameDecision(const Decision& a, const Decision& b) {
  return a.action == b.action && a.greedy == b.greedy && a.region == b.region &&
         a.expected_reward == b.expected_reward;
}

TEST(Decider, EqualsThePolicyOnTheLearnersOwnTable) {
  // The oracle: the runner's loop before the protocol, Policy::Choose on the
  // learner's partition and table, Observe after Learn.
  for (const auto& sets : std::vector<std::vector<std::string>>{
           {},
           {"policy.kind=GLOBAL_PROGRESS"},
           {"policy.stale_halflife=40"},
           {"policy.kind=Q_LEARNING"},
           {"world=door_room", "policy.kind=Q_LEARNING", "regions.balanced_ties=true"}}) {
    const Experiment e = Config(sets);
    const auto run = Record(e, 600);
    auto world = MakeWorld(e);
    world->Reset(e.seed);
    Learner learner(world->spec(), e.expert, e.regions, e.progress);
    Policy policy(e.policy, e.progress, world->spec(), e.seed);
    Decision d;
    std::vector<float> sm(world->spec().sm_dim());
    for (std::uint64_t t = 0; t < run.size(); ++t) {
      const std::vector<float> s(world->sensors().begin(), world->sensors().end());
      policy.Choose(learner.partition(), learner.table(), s, d);
      ASSERT_TRUE(SameDecision(d, run[t].decision)) << "step " << t;
      std::copy(d.action.begin(), d.action.end(), sm.begin());
      std::copy(s.begin(), s.end(), sm.begin() + static_cast<std::ptrdiff_t>(d.action.size()));
      world->Act(d.action);
      const std::vector<float> next(world->sensors().begin(), world->sensors().end());
      const LearnResult r = learner.Learn(sm, next, t);
      policy.Observe(sm, r.error);
      ASSERT_EQ(r.error, run[t].outcome.error) << "step " << t;
    }
  }
}

// --- Resume at every step ---------------------------------------------------

// What the topics would hold for a late joiner once steps < k are made.
RunHistory HistoryBefore(const std::vector<Step>& run, std::uint64_t k) {
  RunHistory h;
  for (std::uint64_t t = 0; t < k; ++t) {
    const StepOutcome& o = run[t].outcome;
    if (o.split) h.splits.push_back(*o.split);
    for (const RegionUpdate& u : o.updates) {
      h.AddProgress(u.value.region,
                    ProgressRecord{t, u.value, o.error, o.region, o.split.has_value()});
      h.AddStats(u.value.region, StatsRecord{t, u.mean_outcome});
    }
    if (t > 0) {  // an older record of a region is refused
      EXPECT_THROW(h.AddStats(o.region, StatsRecord{t - 1, {}}), std::invalid_argument);
    }
  }
  return h;
}

// Resumes at every step of the run and checks each continuation's decisions.
void CheckResumeEverywhere(const Experiment& e, std::uint64_t steps) {
  const auto run = Record(e, steps);
  std::size_t split_steps = 0;
  for (std::uint64_t k = 1; k < steps; ++k) {
    const Step& prev = run[k - 1];
    split_steps += prev.outcome.split.has_value();
    auto point = BuildResumePoint(k, prev.draws, prev.visits, HistoryBefore(run, k));
    ASSERT_TRUE(std::holds_alternative<ResumePoint>(point))
        << "step " << k << ": " << std::get<std::string>(point);
    auto world = MakeWorld(e);
    Decider d(e.policy, e.progress, world->spec(), e.seed);
    d.Resume(std::get<ResumePoint>(point));
    for (std::uint64_t t = k; t < steps; ++t) {
      ASSERT_TRUE(SameDecision(d.Decide(t, run[t].s), run[t].decision))
          << "resumed at " << k << ", step " << t;
      d.Apply(run[t].outcome);
    }
  }
  EXPECT_GE(split_steps, 3u) << "the run must resume just after splits too";
}

TEST(Resume, EveryStepEqualsTheUninterruptedRun) {
  for (const auto& sets : std::vector<std::vector<std::string>>{
           {},
           {"policy.stale_halflife=30"},
           {"policy.stale_halflife=30", "policy.epsilon=0"},
           {"policy.kind=MAX"},
           {"policy.kind=MAX", "policy.stale_halflife=30"},
           {"policy.kind=RANDOM"},
           {"policy.selection=PROPORTIONAL"},
           {"policy.selection=SOFTMAX", "policy.stale_halflife=30"},
           {"policy.absolute_progress=true", "policy.stale_halflife=30"},
           {"policy.sensor_weights=[1.0]", "policy.stale_halflife=30"}}) {
    SCOPED_TRACE(::testing::PrintToString(sets));
    CheckResumeEverywhere(Config(sets), 160);
  }
}

TEST(Resume, RefusesGlobalProgress) {
  const Experiment e = Config({"policy.kind=GLOBAL_PROGRESS"});
  const auto run = Record(e, 40);
  auto point = BuildResumePoint(20, run[19].draws, run[19].visits, HistoryBefore(run, 20));
  ASSERT_TRUE(std::holds_alternative<ResumePoint>(point));
  auto world = MakeWorld(e);
  Decider d(e.policy, e.progress, world->spec(), e.seed);
  EXPECT_THROW(d.Resume(std::get<ResumePoint>(point)), std::runtime_error);
}

TEST(Resume, NamesWhatIsMissing) {
  const auto run = Record(Config({}), 200);
  std::uint64_t k = 0;
  for (std::uint64_t t = 0; t < run.size(); ++t) {
    if (run[t].outcome.split) k = t + 1;  // just after a split
  }
  ASSERT_GT(k, 0u);
  RunHistory h = HistoryBefore(run, k);
  const RegionId right = run[k - 1].outcome.split->right;
  h.stats.erase(right);
  auto p = BuildResumePoint(k, 0, {}, h);
  ASSERT_TRUE(std::holds_alternative<std::string>(p));
  EXPECT_EQ(std::get<std::string>(p), "the statistics of region " + std::to_string(right) +
                                          " at step " + std::to_string(k - 1));
  h = HistoryBefore(run, k);
  h.splits.pop_back();
  p = BuildResumePoint(k, 0, {}, h);
  ASSERT_TRUE(std::holds_alternative<std::string>(p));
  EXPECT_EQ(std::get<std::string>(p), "the split of region " +
                                          std::to_string(run[k - 1].outcome.region) + " at step " +
                                          std::to_string(k - 1));
}

// --- The assembly of a step from its parts --------------------------------

TEST(StepAssembler, AnyOrderGivesTheLearnersOutcome) {
  const auto run = Record(Config({}), 200);
  auto split_at = std::find_if(run.begin(), run.end(),
                               [](const Step& s) { return s.outcome.split.has_value(); });
  ASSERT_NE(split_at, run.end());
  const StepOutcome& o = split_at->outcome;
  Partition before;  // the replica before the step: the root only (first split)
  StepAssembler a;
  a.Begin(o.step, o.region, before);
  std::vector<Refusal> refused;
  // Children first, the split last: complete only once everything is in.
  for (std::size_t i = o.updates.size(); i-- > 0;) {
    const RegionUpdate& u = o.updates[i];
    a.AddStats(u.value.region, StatsRecord{o.step, u.mean_outcome});
    a.AddProgress(u.value.region, ProgressRecord{o.step, u.value, o.error, o.region, true});
    EXPECT_FALSE(a.TryComplete(refused));
  }
  a.AddSplit(*o.split);
  const auto got = a.TryComplete(refused);
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, o);
  EXPECT_TRUE(refused.empty());
  EXPECT_FALSE(a.in_flight());
}

TEST(StepAssembler, RefusesWhatCannotBelongToTheStep) {
  Partition p;
  SplitEvent s;
  s.step = 0;
  s.parent = 0;
  s.left = 1;
  s.right = 2;
  p.Apply(s);  // leaves 1 and 2
  StepAssembler a;
  const ProgressRecord r{5, ProgressUpdate{1, 0.1, 0.2, 3}, 0.2, 1, false};
  EXPECT_THROW(a.AddProgress(1, r), std::invalid_argument);  // nothing in flight
  a.Begin(5, 1, p);
  ProgressRecord other_step = r;
  other_step.step = 4;
  EXPECT_THROW(a.AddProgress(1, other_step), std::invalid_argument);
  EXPECT_THROW(a.AddStats(2, StatsRecord{5, {0.f}}), std::invalid_argument);  // not the step's
  a.AddProgress(1, r);
  EXPECT_THROW(a.AddProgress(1, r), std::invalid_argument);  // duplicate
  a.AddStats(1, StatsRecord{5, {0.5f}});
  a.AddStats(9, StatsRecord{5, {0.5f}});  // a new id: it may be a child, until the step completes
  std::vector<Refusal> refused;
  const auto o = a.TryComplete(refused);
  ASSERT_TRUE(o);
  EXPECT_EQ(o->updates.size(), 1u);
  ASSERT_EQ(refused.size(), 1u);
  EXPECT_EQ(refused[0].part, Refusal::kStats);
  EXPECT_EQ(refused[0].why, "region 9 is not part of the step");
}

TEST(Decider, ApplyRefusesAnOutcomeOfAnotherStepOrRegion) {
  const Experiment e = Config({});
  const auto run = Record(e, 3);
  auto world = MakeWorld(e);
  Decider d(e.policy, e.progress, world->spec(), e.seed);
  EXPECT_THROW(d.Apply(run[0].outcome), std::invalid_argument);  // nothing decided
  d.Decide(0, run[0].s);
  EXPECT_THROW(d.Decide(0, run[0].s), std::logic_error);  // in flight
  StepOutcome wrong = run[0].outcome;
  wrong.step = 1;
  EXPECT_THROW(d.Apply(wrong), std::invalid_argument);
  wrong = run[0].outcome;
  wrong.updates.clear();
  EXPECT_THROW(d.Apply(wrong), std::invalid_argument);
  d.Apply(run[0].outcome);
  EXPECT_EQ(d.next_step(), 1u);
}

}  // namespace
}  // namespace iac
