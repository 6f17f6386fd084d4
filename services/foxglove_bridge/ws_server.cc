#include "services/foxglove_bridge/ws_server.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include "services/foxglove_bridge/client_queue.h"

namespace iac::foxglove {
namespace {

using Server = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;

// Samples kept per latched channel, at most (the oldest go first).
constexpr std::size_t kLatchMax = 65536;
// How soon a client whose socket was full is tried again.
constexpr auto kRetry = std::chrono::milliseconds(5);

struct Client {
  std::string peer;  // "127.0.0.1:54321"
  ClientQueue queue;
  std::map<std::uint32_t, std::uint32_t> sub_of_channel;  // channel -> subscription id
  std::unique_ptr<asio::steady_timer> timer;
  bool scheduled = false;  // a Drain is posted or its timer armed
  bool warned = false;     // its first drop was logged
  std::uint64_t sent = 0;
  explicit Client(std::size_t capacity) : queue(capacity) {}
};

struct Latched {
  std::uint64_t recv_ns;
  std::string payload;
};

}  // namespace

struct FoxgloveServer::Impl {
  ServerOptions opts;
  std::vector<Channel> channels;
  std::string server_info, advertise;
  Server server;
  std::thread thread;
  mutable std::mutex mu;  // clients, latched, counts
  std::map<Hdl, Client, std::owner_less<Hdl>> clients;
  std::map<std::uint32_t, std::deque<Latched>> latched;
  ServerCounts counts;

  Impl(const ServerOptions& o, std::vector<Channel> c);
  void Listen();
  void OnOpen(Hdl h);
  void OnClose(Hdl h);
  void OnMessage(Hdl h, const Server::message_ptr& msg);
  void Subscribe(Hdl h, Client& c, std::uint32_t sub, std::uint32_t channel);
  // Queues `f` for client `c` (mu held) and makes sure a Drain will run.
  void Enqueue(Hdl h, Client& c, Frame f);
  void Drain(Hdl h);
  void Send(Hdl h, const std::string& text);
  void StopAll();
  bool KnownChannel(std::uint32_t id) const {
    return std::any_of(channels.begin(), channels.end(),
                       [id](const Channel& ch) { return ch.id == id; });
  }
};

FoxgloveServer::Impl::Impl(const ServerOptions& o, std::vector<Channel> c)
    : opts(o), channels(std::move(c)) {
  server_info =
      ServerInfoJson(opts.name, opts.metadata,
                     std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count()));
  advertise = AdvertiseJson(channels);
  server.clear_access_channels(websocketpp::log::alevel::all);
  server.clear_error_channels(websocketpp::log::elevel::all);
  server.init_asio();
  server.set_reuse_addr(true);
  server.set_close_handshake_timeout(1000);
  server.set_validate_handler([this](Hdl h) {
    Server::connection_ptr con = server.get_con_from_hdl(h);
    for (const std::string& p : con->get_requested_subprotocols()) {
      if (p == kSubprotocol) {
        con->select_subprotocol(p);
        return true;
      }
    }
    spdlog::warn("refused a client that does not offer the subprotocol {}", kSubprotocol);
    return false;
  });
  server.set_socket_init_handler([this](Hdl, asio::ip::tcp::socket& s) {
    asio::error_code ec;
    s.set_option(asio::ip::tcp::no_delay(true), ec);
    s.set_option(asio::socket_base::send_buffer_size(static_cast<int>(opts.socket_kib * 1024)), ec);
  });
  server.set_open_handler([this](Hdl h) { OnOpen(h); });
  server.set_close_handler([this](Hdl h) { OnClose(h); });
  server.set_fail_handler([this](Hdl h) { OnClose(h); });
  server.set_message_handler([this](Hdl h, Server::message_ptr m) { OnMessage(h, m); });
}

void FoxgloveServer::Impl::Listen() {
  const std::string where = opts.host + ":" + std::to_string(opts.port);
  asio::error_code ec;
  const asio::ip::address addr = asio::ip::make_address(opts.host, ec);
  if (ec) throw std::runtime_error("--host '" + opts.host + "' is not an IP address");
  server.listen(asio::ip::tcp::endpoint(addr, opts.port), ec);
  if (!ec) server.start_accept(ec);
  if (ec) throw std::runtime_error("cannot listen on " + where + ": " + ec.message());
}

void FoxgloveServer::Impl::OnOpen(Hdl h) {
  std::string peer = "?";
  try {
    peer = server.get_con_from_hdl(h)->get_remote_endpoint();
  } catch (const std::exception&) {
  }
  std::size_t n = 0;
  {
    std::lock_guard<std::mutex> lock(mu);
    Client c(opts.queue);
    c.peer = peer;
    c.timer = std::make_unique<asio::steady_timer>(server.get_io_service());
    clients.emplace(h, std::move(c));
    n = clients.size();
    counts.clients = n;
    ++counts.connections;
  }
  Send(h, server_info);
  Send(h, advertise);
  spdlog::info("client {} connected ({} connected): {} channels advertised", peer, n,
               channels.size());
}

void FoxgloveServer::Impl::OnClose(Hdl h) {
  std::lock_guard<std::mutex> lock(mu);
  const auto it = clients.find(h);
  if (it == clients.end()) return;
  const Client& c = it->second;
  spdlog::info("client {} disconnected: {} messages sent, {} dropped (its queue was full)", c.peer,
               c.sent, c.queue.dropped());
  clients.erase(it);
  counts.clients = clients.size();
}

void FoxgloveServer::Impl::Send(Hdl h, const std::string& text) {
  asio::error_code ec;
  server.send(h, text, websocketpp::frame::opcode::text, ec);
  if (ec) spdlog::warn("cannot send to a client: {}", ec.message());
}

void FoxgloveServer::Impl::OnMessage(Hdl h, const Server::message_ptr& msg) {
  std::lock_guard<std::mutex> lock(mu);
  const auto it = clients.find(h);
  if (it == clients.end()) return;
  Client& c = it->second;
  try {
    if (msg->get_opcode() != websocketpp::frame::opcode::text) {
      throw ProtocolError("binary messages are not supported: this server declares no capability");
    }
    const ClientRequest r = ParseClientMessage(msg->get_payload());
    for (const auto& [sub, channel] : r.subscriptions) Subscribe(h, c, sub, channel);
    for (const std::uint32_t sub : r.unsubscriptions) {
      const auto s = std::find_if(c.sub_of_channel.begin(), c.sub_of_channel.end(),
                                  [sub = sub](const auto& kv) { return kv.second == sub; });
      if (s == c.sub_of_channel.end())
        throw ProtocolError("no subscription " + std::to_string(sub));
      c.sub_of_channel.erase(s);
    }
  } catch (const ProtocolError& e) {
    spdlog::warn("client {}: {}", c.peer, e.what());
    Enqueue(h, c, Frame{StatusJson(2, e.what()), true});
  }
}

void FoxgloveServer::Impl::Subscribe(Hdl h, Client& c, std::uint32_t sub, std::uint32_t channel) {
  if (!KnownChannel(channel)) {
    throw ProtocolError("subscribe: no channel " + std::to_string(channel));
  }
  for (const auto& [ch, s] : c.sub_of_channel) {
    if (s == sub)
      throw ProtocolError("subscribe: subscription id " + std::to_string(sub) +
                          " is in use (channel " + std::to_string(ch) + ")");
  }
  if (c.sub_of_channel.count(channel) != 0) {
    throw ProtocolError("subscribe: channel " + std::to_string(channel) + " is subscribed already");
  }
  c.sub_of_channel[channel] = sub;
  const auto l = latched.find(channel);
  if (l == latched.end()) return;
  for (const Latched& s : l->second) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(s.payload.data());
    Enqueue(h, c, Frame{MessageDataFrame(sub, s.recv_ns, p, s.payload.size()), false});
  }
}

void FoxgloveServer::Impl::Enqueue(Hdl h, Client& c, Frame f) {
  if (c.queue.Push(std::move(f))) {
    ++counts.dropped;
    if (!c.warned) {
      c.warned = true;
      ++counts.slow_clients;
      spdlog::warn(
          "client {} reads too slowly: its queue of {} messages is full, the oldest are dropped "
          "(logged once; the count comes when it disconnects)",
          c.peer, c.queue.capacity());
    }
  }
  if (c.scheduled) return;
  c.scheduled = true;
  asio::post(server.get_io_service(), [this, h] { Drain(h); });
}

void FoxgloveServer::Impl::Drain(Hdl h) {
  std::vector<Frame> batch;
  {
    std::lock_guard<std::mutex> lock(mu);
    const auto it = clients.find(h);
    if (it == clients.end()) return;
    Client& c = it->second;
    asio::error_code ec;
    Server::connection_ptr con = server.get_con_from_hdl(h, ec);
    if (ec) return;
    std::size_t buffered = con->get_buffered_amount();
    while (!c.queue.empty() && buffered < opts.socket_kib * 1024) {
      batch.push_back(c.queue.Pop());
      buffered += batch.back().data.size();
      if (!batch.back().text) ++c.sent;
    }
    counts.sent += static_cast<std::uint64_t>(
        std::count_if(batch.begin(), batch.end(), [](const Frame& f) { return !f.text; }));
    if (c.queue.empty()) {
      c.scheduled = false;
    } else {
      c.timer->expires_after(kRetry);
      c.timer->async_wait([this, h](const asio::error_code& e) {
        if (!e) Drain(h);
      });
    }
  }
  for (const Frame& f : batch) {
    asio::error_code ec;
    server.send(h, f.data,
                f.text ? websocketpp::frame::opcode::text : websocketpp::frame::opcode::binary, ec);
    if (ec) return;  // closing: its close handler cleans up
  }
}

void FoxgloveServer::Impl::StopAll() {
  asio::error_code ec;
  server.stop_listening(ec);
  std::vector<Hdl> open;
  {
    std::lock_guard<std::mutex> lock(mu);
    for (auto& [h, c] : clients) {
      c.timer->cancel();
      open.push_back(h);
    }
  }
  for (const Hdl& h : open) {
    server.close(h, websocketpp::close::status::going_away, "the bridge stops", ec);
  }
}

FoxgloveServer::FoxgloveServer(const ServerOptions& o, std::vector<Channel> channels)
    : impl_(std::make_unique<Impl>(o, std::move(channels))) {
  impl_->Listen();
  impl_->thread = std::thread([this] {
    try {
      impl_->server.run();
    } catch (const std::exception& e) {
      spdlog::error("the WebSocket server stopped: {}", e.what());
    }
  });
}

FoxgloveServer::~FoxgloveServer() {
  asio::post(impl_->server.get_io_service(), [this] { impl_->StopAll(); });
  // run() returns once every connection is closed (1 s handshake timeout).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (!impl_->server.stopped() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  impl_->server.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

std::uint16_t FoxgloveServer::port() const {
  asio::error_code ec;
  const auto ep = impl_->server.get_local_endpoint(ec);
  return ec ? 0 : ep.port();
}

void FoxgloveServer::Publish(std::uint32_t channel, std::uint64_t recv_ns, const std::uint8_t* data,
                             std::size_t size, bool latch) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  if (latch) {
    auto& kept = impl_->latched[channel];
    if (kept.size() >= kLatchMax) kept.pop_front();
    kept.push_back({recv_ns, std::string(reinterpret_cast<const char*>(data), size)});
  }
  for (auto& [h, c] : impl_->clients) {
    const auto s = c.sub_of_channel.find(channel);
    if (s == c.sub_of_channel.end()) continue;
    impl_->Enqueue(h, c, Frame{MessageDataFrame(s->second, recv_ns, data, size), false});
  }
}

std::set<std::uint32_t> FoxgloveServer::SubscribedChannels() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  std::set<std::uint32_t> out;
  for (const auto& [h, c] : impl_->clients) {
    for (const auto& [channel, sub] : c.sub_of_channel) out.insert(channel);
  }
  return out;
}

ServerCounts FoxgloveServer::counts() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->counts;
}

}  // namespace iac::foxglove
