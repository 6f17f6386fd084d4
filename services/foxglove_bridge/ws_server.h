// A foxglove.websocket.v1 server (docs/foxglove.md) over websocketpp with
// standalone asio, on a thread of its own: it advertises a fixed set of
// channels to every client that connects, takes their subscriptions, and
// streams what Publish() is given to the clients subscribed to its
// channel. Publish() never waits for a client: each client has a bounded
// queue (ClientQueue, drop the oldest), and frames leave it only while the
// client's socket takes them (at most `socket_kib` waiting in websocketpp's
// buffer, and a fixed kernel send buffer of that size). C++17 (see
// protocol.h); websocketpp stays out of this header.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "services/foxglove_bridge/protocol.h"

namespace iac::foxglove {

struct ServerOptions {
  std::string host = "127.0.0.1";               // the address to listen on
  std::uint16_t port = 8765;                    // 0: any free port (port() says which)
  std::size_t queue = 1024;                     // frames waiting for one client, at most
  std::size_t socket_kib = 256;                 // bytes (KiB) on their way to one client, at most
  std::string name;                             // serverInfo's name
  std::map<std::string, std::string> metadata;  // serverInfo's metadata
};

// What the server did so far.
struct ServerCounts {
  std::uint64_t clients = 0;       // connected now
  std::uint64_t connections = 0;   // ever accepted
  std::uint64_t sent = 0;          // Message Data frames handed to sockets
  std::uint64_t dropped = 0;       // frames dropped from full queues
  std::uint64_t slow_clients = 0;  // clients that had a frame dropped
};

class FoxgloveServer {
 public:
  // Listens on host:port and serves on its own thread. Throws
  // std::runtime_error naming the address when it cannot ("cannot listen
  // on 127.0.0.1:8765: Address already in use").
  FoxgloveServer(const ServerOptions& o, std::vector<Channel> channels);
  // Closes every connection (1 s for the close handshake) and stops.
  ~FoxgloveServer();
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;

  std::uint16_t port() const;
  // Queues a Message Data frame (receive time `recv_ns`, the payload as
  // given) for every client subscribed to `channel`. With `latch`, the
  // sample is also kept and sent first to each later subscription of the
  // channel (topics whose late joiners get the history: the world spec and
  // the splits; at most 65,536 kept a channel). Thread-safe; never blocks on
  // a client.
  void Publish(std::uint32_t channel, std::uint64_t recv_ns, const std::uint8_t* data,
               std::size_t size, bool latch = false);
  ServerCounts counts() const;
  // The channels at least one client subscribes to now. Thread-safe.
  std::set<std::uint32_t> SubscribedChannels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace iac::foxglove
