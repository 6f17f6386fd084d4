// Predictor shards against one Learner (docs/distribution.md): N shards fed
// the transitions of a real run, their messages delivered in a random order
// (each to every shard, its own included), learn exactly what one learner
// learns, step for step and bit for bit; each exemplar lives with exactly R
// instances; a shard that dies leaves its replicas to finish the run.
#include "common/iac/shard.h"

#include <gtest/gtest.h>

#include <map>

#include "common/config/config.h"
#include "common/iac/rng.h"
#include "common/runner/runner.h"

namespace iac {
namespace {

struct Exemplar {
  std::vector<float> sm, s_next;
};

// The transitions of an in-process IAC run of the toy room.
class Recorder final : public TraceSink {
 public:
  void OnStep(const StepRow& r) override {
    Exemplar x;
    x.sm.assign(r.m.begin(), r.m.end());
    x.sm.insert(x.sm.end(), r.s.begin(), r.s.end());
    x.s_next.assign(r.s_next.begin(), r.s_next.end());
    steps.push_back(std::move(x));
  }
  void OnSplit(const SplitEvent&) override {}
  std::vector<Exemplar> steps;
};

Experiment Config(std::size_t steps) {
  Experiment e;
  e.world = WorldKind::kToyRoom;
  e.steps = steps;
  e.regions.split_threshold = 40;  // many splits, so many hand-overs
  return e;
}

struct Oracle {
  std::vector<LearnResult> results;
  std::vector<StepOutcome> outcomes;
};

Oracle Learn(const Experiment& e, const WorldSpec& spec, const std::vector<Exemplar>& xs) {
  Learner learner(spec, e.expert, e.regions, e.progress);
  Oracle o;
  for (std::size_t t = 0; t < xs.size(); ++t) {
    o.results.push_back(learner.Learn(xs[t].sm, xs[t].s_next, t));
    o.outcomes.push_back(MakeOutcome(learner, o.results.back(), t));
  }
  return o;
}

// Shards on a simulated bus: each output goes to every live shard, one
// random delivery at a time, between random Advance calls.
class Bus {
 public:
  Bus(const Experiment& e, const WorldSpec& spec, std::uint32_t n, std::uint32_t r,
      std::uint64_t seed)
      : rng_(seed) {
    for (std::uint32_t i = 1; i <= n; ++i) {
      shards_.push_back(
          std::make_unique<Shard>(spec, e.expert, e.regions, e.progress, ShardLayout{i, n, r}));
      inbox_.emplace_back();
    }
    alive_.assign(n, true);
  }

  // Runs until every live shard has learnt `xs`; kills shard `victim`
  // (1-based; 0: none) once step `kill_at` is learnt somewhere.
  void Run(const std::vector<Exemplar>& xs, std::uint32_t victim = 0, std::uint64_t kill_at = 0) {
    std::size_t fed = 0;
    for (int round = 0; round < 10'000'000 && !Done(xs.size()); ++round) {
      if (victim && outputs.count(kill_at)) alive_[victim - 1] = false;
      const std::size_t i = rng_.Below(shards_.size());
      if (!alive_[i]) continue;
      switch (rng_.Below(4)) {
        case 0:  // the world writes a few more transitions
          for (std::size_t k = 0; k < 1 + rng_.Below(8) && fed < xs.size(); ++k, ++fed) {
            for (auto& s : shards_) s->AddTransition(fed, xs[fed].sm, xs[fed].s_next);
          }
          break;
        case 1:
          Advance(i);
          break;
        default:
          Deliver(i);
      }
    }
    for (std::size_t i = 0; i < shards_.size(); ++i) {
      ASSERT_TRUE(!alive_[i] || shards_[i]->next_step() == xs.size())
          << "stuck; shard " << i + 1 << " waits for " << shards_[i]->Blocker().value_or("-");
    }
  }

  std::map<std::uint64_t, ShardOutput> outputs;  // the first copy of each step's output
  std::vector<std::unique_ptr<Shard>> shards_;

 private:
  bool Done(std::size_t steps) const {
    for (std::size_t i = 0; i < shards_.size(); ++i) {
      if (alive_[i] && shards_[i]->next_step() < steps) return false;
    }
    return true;
  }
  void Advance(std::size_t i) {
    shards_[i]->Advance([&](const ShardOutput& o) {
      const auto [it, added] = outputs.emplace(o.outcome.step, o);
      if (!added) {  // a replica's: the same, bit for bit
        EXPECT_EQ(it->second.outcome, o.outcome);
        EXPECT_EQ(it->second.exemplars, o.exemplars);
      }
      for (auto& box : inbox_) box.push_back(o);
    });
  }
  void Deliver(std::size_t i) {
    auto& box = inbox_[i];
    if (box.empty()) return;
    const std::size_t k = rng_.Below(box.size());
    const ShardOutput o = std::move(box[k]);
    box.erase(box.begin() + static_cast<std::ptrdiff_t>(k));
    Shard& s = *shards_[i];
    if (o.result.split) s.AddSplit(*o.result.split, o.left_owners, o.right_owners);
    s.AddOutcome(o.outcome.step, o.result.region, o.result.split.has_value());
    for (const Handover& h : o.handovers) s.AddHandover(h);
  }

  Rng rng_;
  std::vector<std::vector<ShardOutput>> inbox_;
  std::vector<bool> alive_;
};

class ShardTest : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = Config(1500);
    Runner runner(config_, 7);
    runner.Run(&run_);
    spec_ = MakeWorld(config_)->spec();
    oracle_ = Learn(config_, spec_, run_.steps);
  }
  // Every step's output equals the one learner's.
  void ExpectOracle(const Bus& bus) {
    ASSERT_EQ(bus.outputs.size(), run_.steps.size());
    std::size_t splits = 0;
    for (const auto& [t, o] : bus.outputs) {
      ASSERT_EQ(o.outcome, oracle_.outcomes[t]) << "step " << t;
      EXPECT_EQ(o.result.region, oracle_.results[t].region);
      EXPECT_EQ(o.result.progress, oracle_.results[t].progress);
      EXPECT_EQ(o.result.mean_error, oracle_.results[t].mean_error);
      splits += o.result.split.has_value();
    }
    EXPECT_GT(splits, 20u);
  }
  Experiment config_;
  Recorder run_;
  WorldSpec spec_;
  Oracle oracle_;
};

TEST_F(ShardTest, OneShardIsTheLearner) {
  Bus bus(config_, spec_, 1, 1, 1);
  bus.Run(run_.steps);
  ExpectOracle(bus);
}

TEST_F(ShardTest, ThreeShardsLearnWhatOneLearnerLearnsInAnyDeliveryOrder) {
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    Bus bus(config_, spec_, 3, 1, seed);
    bus.Run(run_.steps);
    ExpectOracle(bus);
    // Each exemplar lives with exactly one instance, and every instance keeps some.
    std::uint64_t held = 0;
    for (const auto& s : bus.shards_) {
      held += s->learner().exemplar_count();
      EXPECT_GT(s->learner().exemplar_count(), run_.steps.size() / 10);
    }
    EXPECT_EQ(held, run_.steps.size());
  }
}

TEST_F(ShardTest, ReplicasKeepEachExemplarTwiceAndAgreeOnOwners) {
  Bus bus(config_, spec_, 3, 2, 4);
  bus.Run(run_.steps);
  ExpectOracle(bus);
  std::uint64_t held = 0;
  for (const auto& s : bus.shards_) held += s->learner().exemplar_count();
  EXPECT_EQ(held, 2 * run_.steps.size());
  const Ownership& a = bus.shards_[0]->ownership();
  for (const auto& s : bus.shards_) {
    for (RegionId id = 0; id < a.regions() + 20; ++id) EXPECT_EQ(s->ownership().of(id), a.of(id));
  }
}

TEST_F(ShardTest, FourShardsWithTwoReplicasInManyDeliveryOrders) {
  for (std::uint64_t seed = 20; seed < 28; ++seed) {
    Bus bus(config_, spec_, 4, 2, seed);
    bus.Run(run_.steps);
    ExpectOracle(bus);
  }
}

TEST_F(ShardTest, ALostReplicaLeavesTheOthersToFinish) {
  for (std::uint64_t kill_at : {0u, 300u, 900u}) {
    Bus bus(config_, spec_, 3, 2, 10 + kill_at);
    bus.Run(run_.steps, 1, kill_at);
    ExpectOracle(bus);
  }
}

TEST_F(ShardTest, AWaitingShardNamesWhatItWaitsFor) {
  // Shard 2 of 2 gets the transitions but none of shard 1's messages: it
  // must stop at the first step it cannot know, and say which.
  Shard s(spec_, config_.expert, config_.regions, config_.progress, ShardLayout{2, 2, 1});
  for (std::size_t t = 0; t < 100; ++t) s.AddTransition(t, run_.steps[t].sm, run_.steps[t].s_next);
  s.Advance([](const ShardOutput&) { ADD_FAILURE() << "shard 2 keeps nothing yet"; });
  EXPECT_EQ(s.next_step(), 1u);  // step 0 is the root's, then step 1 must know step 0
  EXPECT_EQ(s.Blocker().value_or(""),
            "the outcome of step 0 from the owners predictor {1} of region 0");
  EXPECT_THROW(s.AddTransition(7, run_.steps[7].sm, run_.steps[7].s_next), std::invalid_argument);
  s.AddOutcome(50, 3, false);
  EXPECT_THROW(s.AddOutcome(50, 4, false), std::invalid_argument);  // a copy that differs
}

}  // namespace
}  // namespace iac
