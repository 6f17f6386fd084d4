// A participant that tries to reach a stack running with DDS Security
// (tests/integration/stack_secure_test.sh, docs/security.md), given its Cyclone
// config by --dds-config, as the services are.
//
//   security_probe unauthenticated --domain D --dds-config XML --seconds S
//     (no certificate) readers on every stack topic and a MotorCommand writer
//     that writes throughout; exit 0 if, after S seconds, none of them has
//     matched anything and nothing was received.
//   security_probe no-motor --domain D --dds-config XML,SECURITY --seconds S
//     (a valid identity whose permissions lack MotorCommand publish) exit 0 if
//     creating a MotorCommand writer is refused by security while a
//     MotorCommand reader matches the selector and receives commands within
//     S seconds (so the identity is good, and only the write is denied).
// Exit 1 names what did not hold; 2 a usage error.
#include <dds/dds.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "common/cli/cli.h"
#include "common/dds/raw.h"
#include "common/dds/service.h"
#include "common/dds/topics.h"

namespace {

using namespace iac;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string mode;
  std::uint32_t domain = 0;
  std::string dds_config;
  double seconds = 3.0;
};

struct Probe {
  std::unique_ptr<dds::RawTopicEntity> topic;
  std::unique_ptr<dds::RawReader> reader;
  std::string name;
  std::size_t received = 0;
};

// Matched remote writers of `reader`.
dds_return_t MatchedPublications(dds_entity_t reader) {
  return dds_get_matched_publications(reader, nullptr, 0);
}

int Unauthenticated(const Options& o) {
  dds::Participant p(static_cast<dds_domainid_t>(o.domain));
  std::vector<Probe> probes;
  for (const dds::RawTopic& t : dds::StackRawTopics()) {
    Probe pr;
    pr.name = t.name;
    pr.topic = std::make_unique<dds::RawTopicEntity>(p, t, dds::TopicQos(*t.id));
    dds::Qos q = dds::TopicQos(*t.id);
    q.IgnoreOwnParticipant();  // its own MotorCommand writer is no match
    pr.reader = std::make_unique<dds::RawReader>(p, *pr.topic, q);
    probes.push_back(std::move(pr));
  }
  auto cmd_topic = dds::MakeTopic<iac_msgs_MotorCommand>(p);
  auto cmd_writer = dds::MakeWriter(p, cmd_topic);
  iac_msgs_MotorCommand bogus{};
  char intruder[] = "intruder";
  bogus.run_id = intruder;
  const auto end = Clock::now() + std::chrono::duration<double>(o.seconds);
  while (Clock::now() < end) {
    cmd_writer.Write(bogus);  // matched by nobody: delivered to nobody
    for (Probe& pr : probes) {
      pr.received +=
          pr.reader->TakeAll([](std::span<const std::uint8_t>, const dds_sample_info_t&) {});
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  int bad = 0;
  for (const Probe& pr : probes) {
    const dds_return_t m = MatchedPublications(pr.reader->get());
    if (m != 0 || pr.received != 0) {
      std::printf("FAIL: %s: %d matched writer(s), %zu sample(s) received without a certificate\n",
                  pr.name.c_str(), static_cast<int>(m), pr.received);
      ++bad;
    }
  }
  // Its own MotorCommand reader ignores this participant, so any match is the stack's.
  const dds_return_t subs = dds_get_matched_subscriptions(cmd_writer.get(), nullptr, 0);
  if (subs != 0) {
    std::printf("FAIL: a MotorCommand writer without a certificate matched %d reader(s)\n",
                static_cast<int>(subs));
    ++bad;
  }
  if (bad == 0) {
    std::printf("ok: without a certificate, %zu readers and a MotorCommand writer matched nobody\n",
                probes.size());
  }
  return bad == 0 ? 0 : 1;
}

int NoMotor(const Options& o) {
  dds::Participant p(static_cast<dds_domainid_t>(o.domain));
  auto cmd_topic = dds::MakeTopic<iac_msgs_MotorCommand>(p);
  const dds_entity_t w = dds_create_writer(p.get(), cmd_topic.get(), nullptr, nullptr);
  if (w >= 0 || w != DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
    std::printf("FAIL: creating a MotorCommand writer gave %s, not 'not allowed by security'\n",
                w >= 0 ? "a writer" : dds_strretcode(w));
    return 1;
  }
  auto reader = dds::MakeReader(p, cmd_topic, "");
  std::size_t received = 0;
  const auto end = Clock::now() + std::chrono::duration<double>(o.seconds);
  while (Clock::now() < end && received == 0) {
    received += reader.TakeAll([](const iac_msgs_MotorCommand&, const dds_sample_info_t&) {});
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const dds_return_t m = MatchedPublications(reader.get());
  if (m < 1 || received == 0) {
    std::printf(
        "FAIL: the identity's MotorCommand reader matched %d writer(s), got %zu sample(s)\n",
        static_cast<int>(m), received);
    return 1;
  }
  std::printf("ok: MotorCommand writer refused (%s); its reader matched %d writer(s)\n",
              dds_strretcode(w), static_cast<int>(m));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"probes a stack running with DDS Security (docs/security.md)"};
  Options o;
  app.add_option("mode", o.mode, "unauthenticated or no-motor")
      ->required()
      ->check(CLI::IsMember({"unauthenticated", "no-motor"}));
  app.add_option("--domain", o.domain, "DDS domain id")->required();
  app.add_option("--dds-config", o.dds_config, "Cyclone XML(s), comma-separated")->required();
  app.add_option("--seconds", o.seconds, "how long to try")->capture_default_str();
  if (const auto rc = cli::Parse(app, argc, argv)) return *rc;
  try {
    dds::ConfigureCyclone(o.dds_config, true);
    return o.mode == "unauthenticated" ? Unauthenticated(o) : NoMotor(o);
  } catch (const std::exception& e) {
    std::printf("FAIL: %s\n", e.what());
    return 1;
  }
}
