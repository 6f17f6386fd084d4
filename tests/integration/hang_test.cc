// No silent hang over DDS (docs/architecture.md, "No silent hang"): a peer
// killed in the middle of a lockstep run is named, within 3 s, by the
// service that waits for it, on the status topic (state waiting, the peer,
// the step) and in its log.
#include <gtest/gtest.h>
#include <signal.h>

#include <fstream>
#include <map>
#include <string>

#include "common/dds/convert.h"
#include "common/dds/status.h"
#include "common/dds/topics.h"
#include "tests/integration/stack.h"

namespace iac::testing {
namespace {

using namespace std::chrono_literals;

class HangTest : public StackTest {};

TEST_F(HangTest, AKilledAssessorIsNamedByTheSelectorWithinThreeSeconds) {
  config_.steps = 1000000;  // it will not end by itself
  stack_ = std::make_unique<Stack>(dir_, config_, domain_);
  stack_->StartAll(0.3);
  dds::Participant watcher(static_cast<dds_domainid_t>(domain_));
  auto topic = dds::MakeTopic<iac_msgs_ServiceStatus>(watcher);
  auto statuses = dds::MakeReader(watcher, topic, "");
  std::map<std::string, iac_msgs_ServiceStatus> last;
  std::map<std::string, std::string> message, waiting_for;
  auto take = [&] {
    statuses.TakeAll([&](const iac_msgs_ServiceStatus& m, const dds_sample_info_t&) {
      if (dds::View(m.run_id) != config_.run_id) return;
      const std::string name(dds::View(m.service));
      last[name] = m;
      message[name] = std::string(dds::View(m.message));
      waiting_for[name] = std::string(dds::View(m.waiting_for));
    });
  };
  ASSERT_TRUE(WaitUntil(30s, [&] {
    take();
    return last.count("selector") && last["selector"].step > 300;
  })) << stack_->Logs();
  stack_->at("assessor").Signal(SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  ASSERT_TRUE(WaitUntil(10s, [&] {
    take();
    return dds::StateOf(last["selector"]) == dds::State::kWaiting;
  })) << stack_->Logs();
  const double after =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  EXPECT_LE(after, 3.0) << "named after " << after << " s";
  EXPECT_EQ(waiting_for["selector"], "assessor");
  EXPECT_NE(message["selector"].find("waiting"), std::string::npos) << message["selector"];
  EXPECT_NE(message["selector"].find("the learning progress"), std::string::npos)
      << message["selector"];
  EXPECT_NE(message["selector"].find("the assessor (pid "), std::string::npos)
      << message["selector"];
  EXPECT_NE(message["selector"].find("has sent no heartbeat"), std::string::npos)
      << message["selector"];
  // The selector's log says it too, and the others keep running (the world
  // waits for the selector, which is alive: it names no silence).
  ASSERT_TRUE(WaitUntil(3s, [&] {
    take();
    return dds::StateOf(last["world_bridge"]) == dds::State::kWaiting;
  })) << stack_->Logs();
  EXPECT_EQ(waiting_for["world_bridge"], "selector");
  EXPECT_EQ(message["world_bridge"].find("heartbeat"), std::string::npos)
      << message["world_bridge"];
  std::ifstream log(stack_->at("selector").log());
  const std::string text((std::istreambuf_iterator<char>(log)), {});
  EXPECT_NE(text.find("[warning] waiting"), std::string::npos) << text;
}

}  // namespace
}  // namespace iac::testing
