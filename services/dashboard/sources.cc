#include "services/dashboard/sources.h"

#include <chrono>
#include <stdexcept>
#include <vector>

#include "common/dds/raw.h"
#include "common/dds/service.h"
#include "common/mcap/reader.h"
#include "services/tools/runner_layout.h"

namespace iac::dashboard {

double NowSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

namespace {

const dds::RawTopic& TopicOf(dds::TopicId id) {
  for (const dds::RawTopic& t : dds::StackRawTopics())
    if (t.id == id) return t;
  throw std::logic_error("no stack topic of id " + std::to_string(static_cast<int>(id)));
}

}  // namespace

bool Dispatch(Board& board, dds::TopicId id, std::span<const std::uint8_t> bytes, double now_s) {
  using dds::TopicId;
  if (id != TopicId::kWorldSpec && id != TopicId::kTransition && id != TopicId::kRegionSplit &&
      id != TopicId::kLearningProgress && id != TopicId::kServiceStatus) {
    return true;
  }
  const dds::RawTopic& t = TopicOf(id);
  try {
    const dds::DecodedSample s(t.desc, bytes);
    switch (id) {
      case TopicId::kWorldSpec:
        board.OnWorldSpec(s.as<iac_msgs_WorldSpec>());
        break;
      case TopicId::kTransition:
        board.OnTransition(s.as<iac_msgs_Transition>());
        break;
      case TopicId::kRegionSplit:
        board.OnSplit(s.as<iac_msgs_RegionSplit>());
        break;
      case TopicId::kLearningProgress:
        board.OnProgress(s.as<iac_msgs_LearningProgress>());
        break;
      default:
        board.OnStatus(s.as<iac_msgs_ServiceStatus>(), now_s);
        break;
    }
  } catch (const dds::CdrError&) {
    return false;
  }
  return true;
}

RecordingSummary ReadRecording(const std::string& file, SharedBoard& shared) {
  mcap::McapReader r = mcap::McapReader::Open(file);
  RecordingSummary sum;
  const mcap::ScanStatus st = r.ForEachMessage([&](const mcap::MessageView& v) {
    const dds::RawTopic* t = dds::FindStackTopic(v.channel->topic);
    if (!t || !t->id || v.channel->message_encoding != "cdr") return true;
    ++sum.messages;
    sum.end_s = static_cast<double>(v.message.log_time) * 1e-9;
    const std::lock_guard<std::mutex> lock(shared.mu);
    if (!Dispatch(shared.board, *t->id, v.message.data, sum.end_s)) ++sum.undecodable;
    return true;
  });
  sum.complete = st.complete();
  sum.problem = st.reason;
  return sum;
}

std::optional<Experiment> RecordingConfig(const std::string& file) {
  mcap::McapReader r = mcap::McapReader::Open(file);
  return tools::RecordedConfig(r);
}

namespace {

// A raw reader of one stack topic, with the topic's own QoS (so that it gets
// the TRANSIENT_LOCAL history of the splits and the world spec).
struct TopicReader {
  TopicReader(const dds::Participant& p, const dds::RawTopic& t)
      : id(*t.id), topic(p, t, dds::TopicQos(id)), reader(p, topic, dds::TopicQos(id)) {}
  dds::TopicId id;
  dds::RawTopicEntity topic;
  dds::RawReader reader;
};

}  // namespace

void UseDdsConfig(const LiveOptions& o) {
  dds::ConfigureCyclone(o.dds_config.empty() ? dds::DefaultDdsConfig() : o.dds_config,
                        !o.dds_config.empty());
}

void RunLive(const LiveOptions& o, SharedBoard& shared, const std::atomic<bool>& stop) {
  dds::Participant p(static_cast<dds_domainid_t>(o.domain));
  std::vector<std::unique_ptr<TopicReader>> readers;
  dds::WaitSet ws(p);
  for (dds::TopicId id :
       {dds::TopicId::kWorldSpec, dds::TopicId::kTransition, dds::TopicId::kRegionSplit,
        dds::TopicId::kLearningProgress, dds::TopicId::kServiceStatus}) {
    readers.push_back(std::make_unique<TopicReader>(p, TopicOf(id)));
    ws.Attach(readers.back()->reader.condition(), 1);
  }
  while (!stop.load()) {
    ws.Wait(DDS_MSECS(200));
    const double now = NowSeconds();
    const std::lock_guard<std::mutex> lock(shared.mu);
    for (auto& r : readers) {
      r->reader.TakeAll([&](std::span<const std::uint8_t> bytes, const dds_sample_info_t&) {
        Dispatch(shared.board, r->id, bytes, now);
      });
    }
  }
}

}  // namespace iac::dashboard
