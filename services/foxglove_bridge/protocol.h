// The foxglove.websocket.v1 protocol (docs/foxglove.md), the part a server
// that streams channels needs: the JSON messages it sends (serverInfo,
// advertise, status), the binary Message Data frame, and the parsing of what
// a client sends (subscribe, unsubscribe). No socket and no DDS here.
// C++17: compiled with the websocket server (websocketpp 0.8 builds as C++17
// only).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace iac::foxglove {

// The WebSocket subprotocol of the spec (Sec-WebSocket-Protocol).
inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";
// The first byte of a server's binary Message Data frame.
inline constexpr std::uint8_t kOpMessageData = 0x01;

// One advertised channel: a DDS topic with its schema.
struct Channel {
  std::uint32_t id = 0;
  std::string topic;            // "iac/transition"
  std::string encoding;         // "cdr"
  std::string schema_name;      // "iac_msgs::Transition"
  std::string schema;           // the omgidl text
  std::string schema_encoding;  // "omgidl"
};

// A client message the server does not accept; what() says why.
class ProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// {"op":"serverInfo","name",...,"capabilities":[],"metadata",...,"sessionId"}.
std::string ServerInfoJson(const std::string& name,
                           const std::map<std::string, std::string>& metadata,
                           const std::string& session_id);
// {"op":"advertise","channels":[{id, topic, encoding, schemaName, schema,
// schemaEncoding}, ...]}.
std::string AdvertiseJson(const std::vector<Channel>& channels);
// {"op":"status","level":L,"message":M}; level 0 info, 1 warning, 2 error.
std::string StatusJson(int level, const std::string& message);

// The Message Data frame: opcode 0x01, the subscription id (uint32 LE), the
// receive time in ns (uint64 LE), then the payload as it is.
std::string MessageDataFrame(std::uint32_t subscription, std::uint64_t recv_ns,
                             const std::uint8_t* payload, std::size_t size);

// What a client asked for.
struct ClientRequest {
  enum class Kind { kSubscribe, kUnsubscribe };
  Kind kind = Kind::kSubscribe;
  // kSubscribe: (subscription id, channel id) pairs.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> subscriptions;
  // kUnsubscribe: subscription ids.
  std::vector<std::uint32_t> unsubscriptions;
};

// Parses a client's text message. Throws ProtocolError naming the problem:
// not JSON, no "op", an op this server does not support (it declares no
// capability), or a field missing or of the wrong type.
ClientRequest ParseClientMessage(const std::string& text);

}  // namespace iac::foxglove
