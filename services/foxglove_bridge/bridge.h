// iac-foxglove-bridge (docs/foxglove.md): an observer of the run that
// serves it to Foxglove over the foxglove.websocket.v1 protocol. Every topic
// of the stack is a channel named as the DDS topic, message encoding `cdr`,
// schema encoding `omgidl` with the schema the recorder stores
// (StackRecordingIdl), and each sample goes out as DDS carried it
// (dds_takecdr: the encapsulation header and the XCDR2 stream), never
// re-serialized. It is no role of --stack: no writer waits for its readers,
// and a slow client only loses its own oldest messages (ws_server.h). It
// reads a stream or state topic only while a client subscribes to it (the
// latched topics and ServiceStatus always), so that with no client it costs
// the run nothing but its heartbeats. It is
// done once every role of the stack reports done and the topics have been
// quiet for 300 ms, or on SIGINT/SIGTERM.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/dds/raw.h"
#include "common/dds/service.h"
#include "common/dds/stack_end.h"
#include "services/foxglove_bridge/protocol.h"
#include "services/foxglove_bridge/ws_server.h"

namespace iac::svc {

struct BridgeOptions {
  foxglove::ServerOptions server;  // --host, --port, --client-queue, --socket-kib
  bool best_effort = false;        // subscribe best effort (never acknowledges)
};

// The channels the bridge advertises: one per stack topic, ids 1, 2, ... in
// StackRawTopics() order.
std::vector<foxglove::Channel> StackChannels();

class FoxgloveBridge final : public dds::Service {
 public:
  // Throws std::runtime_error if it cannot listen (the options are
  // ValidateBridgeOptions'd first).
  FoxgloveBridge(const dds::ServiceOptions& opts, const Experiment& config,
                 const BridgeOptions& bo);
  ~FoxgloveBridge() override;

  std::uint16_t port() const { return server_->port(); }

 protected:
  void Poll() override;

 private:
  struct Topic;
  // Opens the readers of the topics a client subscribes to (and those read
  // always), closes the others' readers.
  void UpdateReaders();
  void OpenReader(Topic& t);
  void CloseReader(Topic& t);
  // Takes every sample of `t` into the server; true if one was a data
  // sample (not ServiceStatus).
  bool TakeTopic(Topic& t);
  void NoteStatus(const Topic& t, std::span<const std::uint8_t> bytes);
  // Every role of the stack has an instance done, and each other instance of
  // it is done or has gone silent.
  bool StackDone() const;

  BridgeOptions bo_;
  std::vector<std::unique_ptr<Topic>> topics_;
  dds::StackEnd end_{std::chrono::seconds(2)};  // the services' heartbeats
  std::chrono::steady_clock::time_point last_sample_;
  std::uint64_t data_samples_ = 0;
  std::uint64_t sent_ = 0;  // messages sent to clients, as counted in `published`
  std::unique_ptr<foxglove::FoxgloveServer> server_;  // last: stopped first
};

// Throws ConfigError, naming the flag, for options the bridge cannot use.
void ValidateBridgeOptions(const BridgeOptions& bo);

}  // namespace iac::svc
