#include "services/foxglove_bridge/protocol.h"

#include <nlohmann/json.hpp>

namespace iac::foxglove {
namespace {

using nlohmann::json;

// The unsigned 32-bit number at `key` of `j`; throws ProtocolError naming it.
std::uint32_t Uint32At(const json& j, const char* key, const std::string& where) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number_unsigned() || it->get<std::uint64_t>() > 0xffffffffu) {
    throw ProtocolError(where + ": \"" + key + "\" must be an unsigned 32-bit number");
  }
  return it->get<std::uint32_t>();
}

const json& ArrayAt(const json& j, const char* key, const std::string& op) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_array()) {
    throw ProtocolError(op + ": \"" + key + "\" must be an array");
  }
  return *it;
}

void PutLE(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}

}  // namespace

std::string ServerInfoJson(const std::string& name,
                           const std::map<std::string, std::string>& metadata,
                           const std::string& session_id) {
  return json{{"op", "serverInfo"},
              {"name", name},
              {"capabilities", json::array()},
              {"metadata", metadata},
              {"sessionId", session_id}}
      .dump();
}

std::string AdvertiseJson(const std::vector<Channel>& channels) {
  json list = json::array();
  for (const Channel& c : channels) {
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", c.encoding},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", c.schema_encoding}});
  }
  return json{{"op", "advertise"}, {"channels", list}}.dump();
}

std::string StatusJson(int level, const std::string& message) {
  return json{{"op", "status"}, {"level", level}, {"message", message}}.dump();
}

std::string MessageDataFrame(std::uint32_t subscription, std::uint64_t recv_ns,
                             const std::uint8_t* payload, std::size_t size) {
  std::string out;
  out.reserve(13 + size);
  out.push_back(static_cast<char>(kOpMessageData));
  PutLE(out, subscription, 4);
  PutLE(out, recv_ns, 8);
  out.append(reinterpret_cast<const char*>(payload), size);
  return out;
}

ClientRequest ParseClientMessage(const std::string& text) {
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw ProtocolError("not a JSON object");
  const auto op = j.find("op");
  if (op == j.end() || !op->is_string()) throw ProtocolError("no \"op\" string");
  const std::string name = op->get<std::string>();
  ClientRequest r;
  if (name == "subscribe") {
    r.kind = ClientRequest::Kind::kSubscribe;
    for (const json& s : ArrayAt(j, "subscriptions", name)) {
      if (!s.is_object()) throw ProtocolError("subscribe: a subscription is not an object");
      r.subscriptions.emplace_back(Uint32At(s, "id", name), Uint32At(s, "channelId", name));
    }
  } else if (name == "unsubscribe") {
    r.kind = ClientRequest::Kind::kUnsubscribe;
    for (const json& id : ArrayAt(j, "subscriptionIds", name)) {
      if (!id.is_number_unsigned() || id.get<std::uint64_t>() > 0xffffffffu) {
        throw ProtocolError("unsubscribe: a subscription id must be an unsigned 32-bit number");
      }
      r.unsubscriptions.push_back(id.get<std::uint32_t>());
    }
  } else {
    throw ProtocolError("op \"" + name +
                        "\" is not supported: this server streams channels only (no capability)");
  }
  return r;
}

}  // namespace iac::foxglove
