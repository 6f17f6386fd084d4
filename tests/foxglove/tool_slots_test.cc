// Writer pinning of the tools' slots (common/dds/pins.h, docs/topics.md
// "Writer tags and pinning"): each instance name of the tool role is a slot
// of its own, so the Foxglove bridge and another observer of the run that
// reports a status are both the run's; a second participant that claims an
// instance held by a live one is foreign.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <thread>

#include "common/dds/pins.h"
#include "common/dds/topics.h"

namespace iac::dds {
namespace {

// A domain of this test's own, claimed as TestDomain() does
// (tests/integration/stack.cc): a lock on a file per domain, held until exit.
std::uint32_t ClaimDomain() {
  for (std::uint32_t i = 0; i < 130; ++i) {
    const std::uint32_t d = 100 + (static_cast<std::uint32_t>(getpid()) * 31u + i) % 130u;
    const std::string lock =
        (std::filesystem::temp_directory_path() / ("iac-test-domain-" + std::to_string(d)))
            .string();
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd >= 0 && ::flock(fd, LOCK_EX | LOCK_NB) == 0) return d;  // fd stays open
    if (fd >= 0) ::close(fd);
  }
  throw std::runtime_error("no free DDS domain in [100, 230)");
}

// A participant with a ServiceStatus writer declaring role tool, `name`.
struct Tool {
  Participant p;
  Topic<iac_msgs_ServiceStatus> topic;
  Writer<iac_msgs_ServiceStatus> writer;
  Tool(std::uint32_t domain, const std::string& name)
      : p(static_cast<dds_domainid_t>(domain)),
        topic(MakeTopic<iac_msgs_ServiceStatus>(p)),
        writer(MakeWriter(p, topic, WriterTag(kTool, name, "run"))) {}
  void Send(const char* name, std::int32_t pid) {
    iac_msgs_ServiceStatus m{};
    m.service = const_cast<char*>(name);
    m.role = iac_msgs_TOOL;
    m.run_id = const_cast<char*>("run");
    m.pid = pid;
    m.message = const_cast<char*>("");
    m.waiting_for = const_cast<char*>("");
    writer.Write(m);
  }
};

// Takes samples until every pid in `want` has a verdict (at most 10 s).
void Judge(Reader<iac_msgs_ServiceStatus>& reader, WriterPins& pins,
           std::map<std::int32_t, bool>& verdicts, std::size_t want) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (verdicts.size() < want && std::chrono::steady_clock::now() < deadline) {
    reader.TakeAll([&](const iac_msgs_ServiceStatus& m, const dds_sample_info_t& info) {
      verdicts[m.pid] = pins.Check(reader, info.publication_handle, TopicId::kServiceStatus).run;
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

TEST(ToolSlots, EachToolInstanceHoldsASlotOfItsOwn) {
  const std::string uri = std::string("file://") + IAC_LOOPBACK_XML;
  setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  const std::uint32_t domain = ClaimDomain();
  Participant service(static_cast<dds_domainid_t>(domain));
  Topic<iac_msgs_ServiceStatus> topic = MakeTopic<iac_msgs_ServiceStatus>(service);
  Reader<iac_msgs_ServiceStatus> reader = MakeReader<iac_msgs_ServiceStatus>(service, topic, "");
  WriterPins pins(service, "run", 1);
  std::map<std::int32_t, bool> verdicts;  // by the pid each sends

  Tool bridge(domain, "foxglove_bridge"), dashboard(domain, "dashboard");
  Tool impostor(domain, "foxglove_bridge");  // a second participant, same instance
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // discovery
  bridge.Send("foxglove_bridge", 1);
  Judge(reader, pins, verdicts, 1);  // the bridge holds its slot first
  dashboard.Send("dashboard", 2);
  impostor.Send("foxglove_bridge", 3);
  Judge(reader, pins, verdicts, 3);
  ASSERT_EQ(verdicts.size(), 3u) << "not every status arrived";
  EXPECT_TRUE(verdicts[1]) << "the bridge's status is refused";
  EXPECT_TRUE(verdicts[2]) << "a second tool instance is refused (one slot for all tools)";
  EXPECT_FALSE(verdicts[3]) << "a second participant took the bridge's instance";
}

}  // namespace
}  // namespace iac::dds
