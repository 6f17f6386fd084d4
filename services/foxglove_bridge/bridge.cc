#include "services/foxglove_bridge/bridge.h"

#include <arpa/inet.h>
#include <spdlog/spdlog.h>

#include "common/dds/convert.h"
#include "common/dds/recording_idl.h"
#include "common/mcap/conventions.h"

namespace iac::svc {
namespace {
// How long a service may send no status before it counts as gone.
// How long the topics must be quiet, once the stack is done, before the
// bridge is done too (the last samples may trail the last status).
constexpr auto kQuiet = std::chrono::milliseconds(300);

std::uint64_t NowNs() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}
}  // namespace

struct FoxgloveBridge::Topic {
  dds::RawTopic raw;
  std::uint32_t channel = 0;
  bool latch = false;      // the latched profile: late subscribers get the history
  bool on_demand = false;  // read only while a client subscribes
  dds::Qos qos;            // of its reader
  std::unique_ptr<dds::RawTopicEntity> entity;
  std::unique_ptr<dds::RawReader> reader;  // null while no client wants it
};

std::vector<foxglove::Channel> StackChannels() {
  std::vector<foxglove::Channel> out;
  std::uint32_t id = 0;
  for (const dds::RawTopic& t : dds::StackRawTopics()) {
    out.push_back({++id, t.name, std::string(mcap::kMessageEncodingCdr), t.type_name,
                   dds::StackRecordingIdl(), std::string(mcap::kSchemaEncodingOmgIdl)});
  }
  return out;
}

void ValidateBridgeOptions(const BridgeOptions& bo) {
  in6_addr addr{};
  if (inet_pton(AF_INET, bo.server.host.c_str(), &addr) != 1 &&
      inet_pton(AF_INET6, bo.server.host.c_str(), &addr) != 1) {
    throw ConfigError("--host", "'" + bo.server.host + "' is not an IPv4 or IPv6 address");
  }
  if (bo.server.queue == 0) throw ConfigError("--client-queue", "must be at least 1");
  if (bo.server.socket_kib < 4 || bo.server.socket_kib > 65536) {
    throw ConfigError("--socket-kib", "must be in [4, 65536]");
  }
}

FoxgloveBridge::FoxgloveBridge(const dds::ServiceOptions& opts, const Experiment& config,
                               const BridgeOptions& bo)
    : Service(dds::Role::kTool, opts, config), bo_(bo) {
  std::uint32_t channel = 0;
  for (const dds::RawTopic& rt : dds::StackRawTopics()) {
    auto t = std::make_unique<Topic>();
    t->raw = rt;
    t->channel = ++channel;
    t->latch = *rt.id == dds::TopicId::kWorldSpec || *rt.id == dds::TopicId::kRegionSplit;
    t->on_demand = !t->latch && *rt.id != dds::TopicId::kServiceStatus;
    t->qos = dds::TopicQos(*rt.id);
    if (bo_.best_effort) t->qos.BestEffort();
    t->qos.UserData(reader_tag_);
    t->entity = std::make_unique<dds::RawTopicEntity>(participant_, rt, dds::TopicQos(*rt.id));
    if (!t->on_demand) OpenReader(*t);
    topics_.push_back(std::move(t));
  }
  foxglove::ServerOptions so = bo_.server;
  so.name = "iac-foxglove-bridge";
  so.metadata = {{"run_id", run_id_}, {"domain", std::to_string(opts.domain)}};
  server_ = std::make_unique<foxglove::FoxgloveServer>(so, StackChannels());
  last_sample_ = std::chrono::steady_clock::now();
  spdlog::info(
      "serving {} channels of run '{}' on ws://{}:{} (foxglove.websocket.v1; at most {} "
      "messages queued per client)",
      topics_.size(), run_id_, so.host, server_->port(), so.queue);
}

FoxgloveBridge::~FoxgloveBridge() {
  const foxglove::ServerCounts c = server_->counts();
  server_.reset();
  spdlog::info("sent {} messages to {} client(s); dropped {} for {} slow client(s)", c.sent,
               c.connections, c.dropped, c.slow_clients);
}

void FoxgloveBridge::OpenReader(Topic& t) {
  t.reader = std::make_unique<dds::RawReader>(participant_, *t.entity, t.qos);
  waitset_.Attach(t.reader->condition(), 1);
  if (t.on_demand) spdlog::info("reading {}: a client subscribed to it", t.raw.name);
}

void FoxgloveBridge::CloseReader(Topic& t) {
  dds_waitset_detach(waitset_.get(), t.reader->condition());
  t.reader.reset();
  spdlog::info("no longer reading {}: no client subscribes to it", t.raw.name);
}

void FoxgloveBridge::UpdateReaders() {
  const std::set<std::uint32_t> wanted = server_->SubscribedChannels();
  for (auto& t : topics_) {
    const bool want = !t->on_demand || wanted.count(t->channel) != 0;
    if (want && !t->reader) OpenReader(*t);
    if (!want && t->reader) CloseReader(*t);
  }
}

void FoxgloveBridge::Poll() {
  UpdateReaders();
  bool data = false;
  for (auto& t : topics_) data = TakeTopic(*t) || data;
  const std::uint64_t sent = server_->counts().sent;  // ServiceStatus.published
  CountPublished(sent - sent_);
  sent_ = sent;
  const auto now = std::chrono::steady_clock::now();
  if (data) last_sample_ = now;
  if (state() == dds::State::kReady && data_samples_ > 0) SetState(dds::State::kRunning);
  if (state() == dds::State::kRunning && StackDone() && now - last_sample_ >= kQuiet) {
    SetState(dds::State::kDone);
  }
}

bool FoxgloveBridge::TakeTopic(Topic& t) {
  if (!t.reader) return false;
  const bool status = *t.raw.id == dds::TopicId::kServiceStatus;
  bool data = false;
  const std::uint64_t recv = NowNs();  // every sample of one take was received by then
  t.reader->TakeAll([&](std::span<const std::uint8_t> bytes, const dds_sample_info_t& info) {
    if (!FromRun(*t.reader, info, *t.raw.id)) return;
    CountReceived();
    server_->Publish(t.channel, recv, bytes.data(), bytes.size(), t.latch);
    if (status) {
      NoteStatus(t, bytes);
    } else {
      data = true;
      ++data_samples_;
    }
  });
  return data;
}

void FoxgloveBridge::NoteStatus(const Topic&, std::span<const std::uint8_t> bytes) {
  end_.Note(bytes, run_id_, std::chrono::steady_clock::now());
}

bool FoxgloveBridge::StackDone() const {
  // A role is done once an instance of it is done and every other one is
  // done too or gone (a predictor replica that died, docs/distribution.md).
  return end_.Done(stack(), std::chrono::steady_clock::now());
}

}  // namespace iac::svc
