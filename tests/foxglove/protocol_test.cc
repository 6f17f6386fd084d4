// The foxglove.websocket.v1 pieces of the bridge without a socket: the
// Message Data frame byte by byte (the spec's table, worked by hand), the
// JSON it sends, what it accepts and refuses from a client, and the
// per-client queue that drops its oldest frame when full.
#include "services/foxglove_bridge/protocol.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "services/foxglove_bridge/client_queue.h"

namespace iac::foxglove {
namespace {

TEST(FoxgloveProtocol, MessageDataIsOpcodeSubscriptionTimeThenThePayloadLittleEndian) {
  const std::uint8_t payload[] = {0x00, 0x07, 0xaa, 0xbb};
  const std::string f = MessageDataFrame(0x01020304u, 0x1122334455667788ull, payload, 4);
  const std::string want("\x01\x04\x03\x02\x01\x88\x77\x66\x55\x44\x33\x22\x11\x00\x07\xaa\xbb",
                         17);
  EXPECT_EQ(f, want);
  EXPECT_EQ(MessageDataFrame(7, 0, payload, 0), std::string("\x01\x07\0\0\0\0\0\0\0\0\0\0\0", 13));
}

TEST(FoxgloveProtocol, AdvertiseListsEveryChannelWithItsSchema) {
  const nlohmann::json j = nlohmann::json::parse(AdvertiseJson(
      {{1, "iac/transition", "cdr", "iac_msgs::Transition", "module iac_msgs {};", "omgidl"},
       {2, "iac/learning_progress", "cdr", "iac_msgs::LearningProgress", "x", "omgidl"}}));
  EXPECT_EQ(j["op"], "advertise");
  ASSERT_EQ(j["channels"].size(), 2u);
  EXPECT_EQ(j["channels"][0], nlohmann::json({{"id", 1},
                                              {"topic", "iac/transition"},
                                              {"encoding", "cdr"},
                                              {"schemaName", "iac_msgs::Transition"},
                                              {"schema", "module iac_msgs {};"},
                                              {"schemaEncoding", "omgidl"}}));
  EXPECT_EQ(j["channels"][1]["id"], 2);
}

TEST(FoxgloveProtocol, ServerInfoDeclaresNoCapabilityAndStatusHasItsLevel) {
  const nlohmann::json info =
      nlohmann::json::parse(ServerInfoJson("iac-foxglove-bridge", {{"run_id", "r"}}, "17"));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["capabilities"], nlohmann::json::array());
  EXPECT_EQ(info["metadata"]["run_id"], "r");
  EXPECT_EQ(info["sessionId"], "17");
  EXPECT_EQ(nlohmann::json::parse(StatusJson(1, "slow")),
            nlohmann::json({{"op", "status"}, {"level", 1}, {"message", "slow"}}));
}

TEST(FoxgloveProtocol, ParsesSubscribeAndUnsubscribe) {
  const ClientRequest s = ParseClientMessage(
      R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":9,"channelId":5}]})");
  EXPECT_EQ(s.kind, ClientRequest::Kind::kSubscribe);
  EXPECT_EQ(s.subscriptions,
            (std::vector<std::pair<std::uint32_t, std::uint32_t>>{{0, 3}, {9, 5}}));
  const ClientRequest u = ParseClientMessage(R"({"op":"unsubscribe","subscriptionIds":[9,0]})");
  EXPECT_EQ(u.kind, ClientRequest::Kind::kUnsubscribe);
  EXPECT_EQ(u.unsubscriptions, (std::vector<std::uint32_t>{9, 0}));
}

// Each refusal names what is wrong.
TEST(FoxgloveProtocol, RefusesWhatItCannotServeNamingWhy) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"not json", "not a JSON object"},
      {"[1]", "not a JSON object"},
      {R"({"subscriptions":[]})", "no \"op\""},
      {R"({"op":"getParameters","parameterNames":[]})", "\"getParameters\" is not supported"},
      {R"({"op":"subscribe"})", "\"subscriptions\" must be an array"},
      {R"({"op":"subscribe","subscriptions":[{"id":1}]})", "\"channelId\" must be"},
      {R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})", "\"id\" must be"},
      {R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":1}]})", "\"id\""},
      {R"({"op":"unsubscribe","subscriptionIds":["a"]})", "unsigned 32-bit"},
  };
  for (const auto& [text, why] : bad) {
    try {
      ParseClientMessage(text);
      ADD_FAILURE() << "accepted " << text;
    } catch (const ProtocolError& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << text << ": " << e.what();
    }
  }
}

TEST(FoxgloveClientQueue, AFullQueueDropsItsOldestAndCountsIt) {
  ClientQueue q(3);
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(q.Push({std::to_string(i), false}));
  EXPECT_TRUE(q.Push({"3", false}));
  EXPECT_TRUE(q.Push({"4", true}));
  EXPECT_EQ(q.dropped(), 2u);
  ASSERT_EQ(q.size(), 3u);
  EXPECT_EQ(q.Pop().data, "2");
  EXPECT_EQ(q.Pop().data, "3");
  const Frame last = q.Pop();
  EXPECT_EQ(last.data, "4");
  EXPECT_TRUE(last.text);
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(ClientQueue(0).capacity(), 1u);
}

}  // namespace
}  // namespace iac::foxglove
