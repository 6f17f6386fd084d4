// Predictor shards against one Learner (docs/distribution.md): N shards fed
// the transitions of a real run, their messages delivered in a random order
// (each to every shard, its own included), learn exactly what one learner
// learns, step for step and bit for bit; each exemplar lives with exactly R
// instances; a shard that dies leaves its replicas to finish the run.
#include "common/iac/shard.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <optional>
#include <random>

#include "common/config/config.h"
#include "common/iac/rng.h"
#include "common/runner/runner.h"
#include "tests/unit/run_transitions.h"

namespace iac {
namespace {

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

// A change of the instances during a Bus run: `index` joins (index > n) or
// leaves once the world has written the transition of step `at`.
struct Change {
  MemberChange::Kind kind;
  std::uint32_t index;
  std::uint64_t at;
};

// Shards on a simulated bus: each output goes to every live shard, one
// random delivery at a time, between random Advance calls. A joiner hears
// the splits made before it (they are latched on the wire) in a random
// order, and every other message from its start.
class Bus {
 public:
  Bus(const Experiment& e, const WorldSpec& spec, std::uint32_t n, std::uint32_t r,
      std::uint64_t seed)
      : e_(e), spec_(spec), n_(n), r_(r), rng_(seed) {
    for (std::uint32_t i = 1; i <= n; ++i) {
      shards_.push_back(
          std::make_unique<Shard>(spec, e.expert, e.regions, e.progress, ShardLayout{i, n, r}));
    }
    inbox_.resize(n);
    alive_.assign(n, true);
  }

  // Runs until every live shard has learnt `xs`; kills shard `victim`
  // (1-based; 0: none) once step `kill_at` is learnt somewhere, and makes
  // the `changes`, one at a time, in their order.
  void Run(const std::vector<Exemplar>& xs, std::uint32_t victim = 0, std::uint64_t kill_at = 0,
           std::vector<Change> changes = {}) {
    for (int round = 0; round < 10'000'000 && !Done(xs.size()); ++round) {
      if (victim && outputs.count(kill_at)) alive_[victim - 1] = false;
      if (!changes.empty() && !change_ && fed_ >= changes.front().at) {
        Begin(changes.front());
        changes.erase(changes.begin());
      }
      Membership();
      const std::size_t i = rng_.Below(shards_.size());
      if (!alive_[i]) continue;
      switch (rng_.Below(4)) {
        case 0:  // the world writes a few more transitions, at most 256 ahead
          for (std::size_t k = 0;
               k < 1 + rng_.Below(8) && fed_ < std::min(xs.size(), Slowest() + 256); ++k, ++fed_) {
            for (auto& s : shards_) s->AddTransition(fed_, xs[fed_].sm, xs[fed_].s_next);
          }
          break;
        case 1:
          Advance(i);
          break;
        default:
          Deliver(i);
      }
    }
    // What is still on the wire arrives (a last split's hand-over, say).
    for (std::size_t i = 0; i < shards_.size(); ++i) {
      while (alive_[i] && !inbox_[i].empty()) Deliver(i);
      if (alive_[i]) Advance(i);
    }
    ASSERT_TRUE(changes.empty() && !change_) << "a change was not made";
    for (std::size_t i = 0; i < shards_.size(); ++i) {
      ASSERT_TRUE(!alive_[i] || shards_[i]->next_step() == xs.size())
          << "stuck; shard " << i + 1 << " waits for " << shards_[i]->Blocker().value_or("-")
          << State();
    }
  }

  std::map<std::uint64_t, ShardOutput> outputs;  // the first copy of each step's output
  std::uint64_t deliver_percent = 100;           // the chance that a delivery is made
  std::vector<std::unique_ptr<Shard>> shards_;
  std::vector<bool> alive_;  // false: killed, or left

 private:
  struct Msg {
    std::optional<ShardOutput> out;
    std::vector<Handover> handovers;
  };
  // The protocol of docs/distribution.md: every member pauses and answers
  // with the step it paused before; the change's step is the largest answer
  // (and a joiner's first transition); the decision comes some rounds later.
  void Begin(const Change& c) {
    std::uint64_t step = fed_;  // a joiner's first transition
    if (c.kind == MemberChange::Kind::kJoin) {
      shards_.push_back(std::make_unique<Shard>(spec_, e_.expert, e_.regions, e_.progress,
                                                ShardLayout{c.index, n_, r_}, Shard::Joining{}));
      inbox_.emplace_back();
      alive_.push_back(true);
      std::vector<ShardOutput> latched;
      for (const auto& [t, o] : outputs) {
        if (o.result.split) latched.push_back(o);
      }
      std::shuffle(latched.begin(), latched.end(), std::mt19937_64(rng_.Below(1000)));
      for (const ShardOutput& o : latched) {
        shards_.back()->AddSplit(*o.result.split, o.left_owners, o.right_owners);
      }
      for (const MemberChange& d : decided_) shards_.back()->AddChange(d);  // latched too
    }
    for (std::size_t i = 0; i + (c.kind == MemberChange::Kind::kJoin) < shards_.size(); ++i) {
      if (alive_[i]) step = std::max(step, shards_[i]->Pause());
    }
    change_ = MemberChange{c.kind, c.index, step, ++epoch_};

    decide_in_ = 1 + rng_.Below(200);
    joiner_told_ = c.kind != MemberChange::Kind::kJoin;
  }
  void Membership() {
    if (!change_) return;
    if (decide_in_ > 0 && --decide_in_ == 0) {
      for (std::size_t i = 0; i < shards_.size(); ++i) {
        if (alive_[i]) shards_[i]->AddChange(*change_);
      }
      decided_.push_back(*change_);
    }
    if (decide_in_ > 0) return;
    for (std::size_t i = 0; i + 1 < shards_.size() && !joiner_told_; ++i) {
      if (const auto k = shards_[i]->SplitsBefore(change_->step); k && alive_[i]) {
        shards_.back()->AddSplitsBefore(change_->step, *k);
        joiner_told_ = true;
      }
    }
    const bool leaves = change_->kind == MemberChange::Kind::kLeave;
    Shard& subject = *shards_[change_->index - 1];
    if (leaves && subject.left()) {
      alive_[change_->index - 1] = false;
      const std::vector<Handover> departing = subject.TakeDeparting();
      for (auto& box : inbox_) box.push_back(Msg{std::nullopt, departing});
    }
    if (joiner_told_ && (leaves ? subject.left() : subject.joined())) change_.reset();
  }
  std::string State() const {
    std::string out;
    for (std::size_t i = 0; i < shards_.size(); ++i) {
      const Shard& s = *shards_[i];
      out += "\n  shard " + std::to_string(i + 1) + (alive_[i] ? "" : " (gone)") + ": next step " +
             std::to_string(s.next_step()) + ", " + std::to_string(s.changes().size()) +
             " change(s) applied" + (s.left() ? ", left" : "") + "; waits for " +
             s.Blocker().value_or("-");
    }
    return out;
  }
  std::size_t Slowest() const {
    std::size_t slowest = fed_;
    for (std::size_t i = 0; i < shards_.size(); ++i) {
      if (alive_[i] && shards_[i]->joined()) slowest = std::min(slowest, shards_[i]->next_step());
    }
    return slowest;
  }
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
        EXPECT_EQ(it->second.outcome, o.outcome)
            << "step " << o.outcome.step << ", shard " << i + 1;
        EXPECT_EQ(it->second.exemplars, o.exemplars)
            << "step " << o.outcome.step << ", shard " << i + 1;
      }
      for (auto& box : inbox_) box.push_back(Msg{o, o.handovers});
    });
  }
  void Deliver(std::size_t i) {
    auto& box = inbox_[i];
    if (box.empty() || rng_.Below(100) >= deliver_percent) return;
    const std::size_t k = rng_.Below(box.size());
    const Msg m = std::move(box[k]);
    box.erase(box.begin() + static_cast<std::ptrdiff_t>(k));
    Shard& s = *shards_[i];
    if (m.out) {
      const ShardOutput& o = *m.out;
      if (o.result.split) s.AddSplit(*o.result.split, o.left_owners, o.right_owners);
      s.AddOutcome(o.outcome.step, o.result.region, o.result.split.has_value());
    }
    for (const Handover& h : m.handovers) s.AddHandover(h);
  }

  const Experiment& e_;
  const WorldSpec& spec_;
  std::uint32_t n_, r_;
  Rng rng_;
  std::size_t fed_ = 0;
  std::vector<std::vector<Msg>> inbox_;
  std::optional<MemberChange> change_;  // being made
  std::vector<MemberChange> decided_;
  std::uint32_t epoch_ = 0;
  std::uint64_t decide_in_ = 0;
  bool joiner_told_ = false;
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
  RunTransitions run_;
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

// Exemplars held over the live shards, and the owners they agree on.
void ExpectHeldAndAgreed(const Bus& bus, std::uint64_t steps, std::uint32_t r) {
  std::uint64_t held = 0;
  const Shard* first = nullptr;
  for (std::size_t i = 0; i < bus.shards_.size(); ++i) {
    if (!bus.alive_[i]) continue;
    const Shard& s = *bus.shards_[i];
    held += s.learner().exemplar_count();
    if (!first) first = &s;
    EXPECT_EQ(s.ownership().members(), first->ownership().members());
    for (RegionId id = 0; id < first->ownership().regions(); ++id) {
      EXPECT_EQ(s.ownership().of(id), first->ownership().of(id)) << "region " << id;
    }
  }
  EXPECT_EQ(held, r * steps);
}

TEST_F(ShardTest, AnInstanceThatJoinsTakesItsShareAndChangesNothing) {
  using K = MemberChange::Kind;
  for (std::uint64_t seed = 40; seed < 46; ++seed) {
    Bus bus(config_, spec_, 2, 1, seed);
    bus.Run(run_.steps, 0, 0, {{K::kJoin, 3, 200 + 50 * seed % 400}});
    ExpectOracle(bus);
    ExpectHeldAndAgreed(bus, run_.steps.size(), 1);
    EXPECT_EQ(bus.shards_[0]->ownership().members(), (Owners{1, 2, 3}));
    EXPECT_GT(bus.shards_[2]->learner().exemplar_count(), 0u) << "seed " << seed;
  }
}

TEST_F(ShardTest, AnInstanceThatLeavesHandsItsRegionsOver) {
  using K = MemberChange::Kind;
  for (std::uint64_t seed = 50; seed < 56; ++seed) {
    Bus bus(config_, spec_, 3, 1, seed);
    bus.Run(run_.steps, 0, 0,
            {{K::kLeave, static_cast<std::uint32_t>(1 + seed % 3), 300 + 40 * seed % 500}});
    ExpectOracle(bus);
    ExpectHeldAndAgreed(bus, run_.steps.size(), 1);
    EXPECT_TRUE(bus.shards_[seed % 3]->left());
  }
}

TEST_F(ShardTest, JoinsAndLeavesWithReplicasInTurn) {
  using K = MemberChange::Kind;
  for (std::uint64_t seed = 60; seed < 64; ++seed) {
    Bus bus(config_, spec_, 3, 2, seed);
    bus.Run(run_.steps, 0, 0,
            {{K::kJoin, 4, 150}, {K::kLeave, 2, 500}, {K::kJoin, 5, 800}, {K::kLeave, 4, 1100}});
    ExpectOracle(bus);
    ExpectHeldAndAgreed(bus, run_.steps.size(), 2);
    EXPECT_EQ(bus.shards_[0]->ownership().members(), (Owners{1, 3, 5}));
    EXPECT_EQ(bus.shards_[0]->changes().size(), 4u);
  }
}

TEST_F(ShardTest, ShardsFarAheadOfTheOutcomesTheyLackLearnWhatOneLearnerLearns) {
  // Messages are delivered rarely: each shard locates the other's steps
  // long before it hears their outcomes, as far as the sizes of the other's
  // leaves show that they cannot have split (AWaitingShard… below shows how
  // far one goes with none).
  for (std::uint64_t seed = 70; seed < 76; ++seed) {
    Bus bus(config_, spec_, 2, 1, seed);
    bus.deliver_percent = 5;
    bus.Run(run_.steps);
    ExpectOracle(bus);
  }
}

TEST_F(ShardTest, ALeafOfUnknownSizeIsWaitedForAtEachStep) {
  // A joiner does not know how much the leaves made before its join have
  // grown: it waits for the outcome of each step before it there.
  Bus bus(config_, spec_, 2, 1, 80);
  bus.deliver_percent = 20;
  bus.Run(run_.steps, 0, 0, {{MemberChange::Kind::kJoin, 3, 600}});
  ExpectOracle(bus);
  ExpectHeldAndAgreed(bus, run_.steps.size(), 1);
}

// Hand-worked: the right child goes to the instance that keeps the fewest
// exemplars now, the steps learnt in its leaves since they were made counted.
TEST(ShardOwnershipTest, TheRightChildGoesToTheInstanceThatKeepsTheFewestExemplarsNow) {
  Ownership o(2, 1);
  for (std::uint64_t t = 0; t < 9; ++t) o.Count(t, 0);
  const SplitEvent first{9, 0, 1, 2, 0, 0.5, 6, 4};  // 9 exemplars before step 9, 10 with it
  const auto [l1, r1] = o.Assign(first);
  EXPECT_EQ(l1, (Owners{1}));
  EXPECT_EQ(r1, (Owners{2}));  // instance 1 keeps 6, instance 2 nothing
  o.Apply(first, l1, r1);
  o.Count(9, 0);
  for (std::uint64_t t = 10; t < 20; ++t) o.Count(t, t < 12 ? 1 : 2);  // 2 in 1, 8 in 2
  EXPECT_EQ(o.Weights(20)[0], 8u);                                     // 6 + 2
  EXPECT_EQ(o.Weights(20)[1], 12u);                                    // 4 + 8
  EXPECT_EQ(o.Weights(15)[1], 7u);                                     // 4 + steps 12 … 14
  EXPECT_EQ(o.Loads(20)[1], 4u);  // as made: what a leave counts
  // Region 2 (12 exemplars, 13 with step 20) splits 7 | 6: instance 2 then
  // keeps 7, instance 1 keeps 8: the right child is instance 2's. As made,
  // instance 1 would keep 6 and take it.
  const auto [l2, r2] = o.Assign(SplitEvent{20, 2, 3, 4, 0, 0.5, 7, 6});
  EXPECT_EQ(l2, (Owners{2}));
  EXPECT_EQ(r2, (Owners{2}));
  // A join counts the steps from its own on, everywhere alike.
  o.Forget(15);
  o.Join(3, 16);
  EXPECT_EQ(o.Weights(20)[0], 6u);  // 6, and no step of region 1 from step 16 on
  EXPECT_EQ(o.Weights(20)[1], 8u);  // 4 + steps 16 … 19
  EXPECT_EQ(o.Weights(20)[2], 0u);
}

TEST_F(ShardTest, AWaitingShardNamesWhatItWaitsFor) {
  // Shard 2 of 2 gets the transitions but none of shard 1's messages: it
  // must stop at the first step it cannot know, and say which.
  Shard s(spec_, config_.expert, config_.regions, config_.progress, ShardLayout{2, 2, 1});
  for (std::size_t t = 0; t < 100; ++t) s.AddTransition(t, run_.steps[t].sm, run_.steps[t].s_next);
  s.Advance([](const ShardOutput&) { ADD_FAILURE() << "shard 2 keeps nothing yet"; });
  // Steps 0 … 40 are the root's (it cannot split before it holds 41 =
  // split_threshold + 1 exemplars); step 41 must know whether step 40 split it.
  EXPECT_EQ(s.next_step(), 41u);
  EXPECT_EQ(s.Blocker().value_or(""),
            "the outcome of step 40 from the owners predictor {1} of region 0");
  EXPECT_THROW(s.AddTransition(7, run_.steps[7].sm, run_.steps[7].s_next), std::invalid_argument);
  s.AddOutcome(50, 3, false);
  EXPECT_THROW(s.AddOutcome(50, 4, false), std::invalid_argument);  // a copy that differs
}

}  // namespace
}  // namespace iac
