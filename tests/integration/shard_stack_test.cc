// Predictor shards over DDS (docs/distribution.md): three iac-predictor
// instances with two replicas a region, one of them SIGKILLed mid-run and
// never restarted; the lockstep run must still equal the in-process run of
// the same config, step for step and bit for bit.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>

#include "tests/integration/stack.h"

namespace iac::testing {
namespace {

using namespace std::chrono_literals;

const std::vector<std::string> kShards = {"predictor-1", "predictor-2", "predictor-3"};

// Starts the stack with three predictor instances, `replicas` a region.
void StartSharded(Stack& stack, int replicas) {
  const std::vector<std::string> n = {"--predictors", "3", "--linger", "0.3"};
  stack.Start("recorder", n);
  for (int k = 1; k <= 3; ++k) {
    std::vector<std::string> args = n;
    args.insert(args.end(), {"--shard", std::to_string(k), "--replicas", std::to_string(replicas)});
    stack.StartAs(kShards[static_cast<std::size_t>(k - 1)], "predictor", args);
  }
  for (const char* role : {"assessor", "selector", "world_bridge"}) stack.Start(role, n);
}

TEST_F(StackTest, ThreeShardedPredictorsEqualTheInProcessRun) {
  config_.steps = 1500;
  config_.regions.split_threshold = 60;  // many splits, so many hand-overs
  const CapturedRun ref = RunInProcess(config_);
  stack_ = std::make_unique<Stack>(dir_, config_, domain_);
  StartSharded(*stack_, 1);
  ExpectCleanExit(60s, {"recorder", "predictor-1", "predictor-2", "predictor-3", "assessor",
                        "selector", "world_bridge"});
  const Recording rec = Recording::Load(stack_->recording());
  ExpectSameRun(rec, ref);
  EXPECT_GT(rec.Samples("iac/region_handover").size(), 3u);
  for (const auto& [name, status] : rec.LastStatus()) {
    EXPECT_EQ(status.at("refused"), 0u) << name << ": " << status.dump();
  }
}

TEST_F(StackTest, AKilledReplicaLeavesTheRunEqualToTheInProcessRun) {
  config_.steps = 6000;
  config_.regions.split_threshold = 60;
  const CapturedRun ref = RunInProcess(config_);
  stack_ = std::make_unique<Stack>(dir_, config_, domain_);
  StartSharded(*stack_, 2);
  // SIGKILL predictor-1 once the run is well under way (its recording grows).
  ASSERT_TRUE(WaitUntil(30s, [&] {
    std::error_code ec;
    return std::filesystem::file_size(stack_->recording(), ec) > 2'000'000 && !ec;
  })) << "the run did not start";
  ASSERT_TRUE(stack_->at("world_bridge").running()) << "the run ended before the kill";
  stack_->at("predictor-1").Signal(SIGKILL);
  // The replicas carry on; the recorder is done once predictor-1 is gone.
  ExpectCleanExit(
      60s, {"recorder", "predictor-2", "predictor-3", "assessor", "selector", "world_bridge"});
  ASSERT_TRUE(stack_->at("predictor-1").Wait(5s));
  EXPECT_EQ(stack_->at("predictor-1").exit_code(), 128 + SIGKILL);
  const Recording rec = Recording::Load(stack_->recording());
  ExpectSameRun(rec, ref);
}

}  // namespace
}  // namespace iac::testing
