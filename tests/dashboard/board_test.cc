// The dashboard's aggregation without DDS or HTTP (docs/dashboard.md):
// the downsampling of a series, the tree, the region map and the heartbeat
// count of a board, on hand-worked cases.
#include "services/dashboard/board.h"

#include <gtest/gtest.h>

#include "common/dds/convert.h"

namespace iac::dashboard {
namespace {

using nlohmann::json;

std::vector<double> Xs(const json& s) {
  std::vector<double> out;
  for (const auto& p : s["points"]) out.push_back(p[0].get<double>());
  return out;
}

TEST(Series, HalvesEvenlyWhenFull) {
  Series s(4);
  for (int x = 0; x < 10; ++x) s.Add(static_cast<std::uint64_t>(x + 1), x, {10.0 * x});
  // Offers 0..3 kept; full at 4: 0, 2 kept, stride 2; 4, 6 kept; full: 0, 4,
  // stride 4 (compacted at revision 7); 8 kept.
  EXPECT_EQ(Xs(s.Since(0)), (std::vector<double>{0, 4, 8}));
  EXPECT_EQ(s.stride(), 4u);
  EXPECT_TRUE(s.Since(6)["full"].get<bool>());  // compacted after 6: everything again
  const json after = s.Since(7);
  EXPECT_FALSE(after["full"].get<bool>());
  EXPECT_EQ(Xs(after), (std::vector<double>{8}));  // added at revision 9
  EXPECT_EQ(after["points"][0][1].get<double>(), 80.0);
  EXPECT_FALSE(s.ChangedSince(9));
}

// A 2-motor, 1-sensor world with ranges [0, 1], [0, 10], [-1, 1].
WorldSpec Space() {
  WorldSpec w;
  w.name = "test";
  w.motors = {{"m0", 0.0, 1.0}, {"m1", 0.0, 10.0}};
  w.sensors = {{"s0", -1.0, 1.0}};
  return w;
}

TEST(Board, TreeAndMapFromSplitsInAnyOrder) {
  Board b({.run_id = "r"}, std::nullopt);
  const dds::WorldSpecSample spec(Space(), "r", 100);
  b.OnWorldSpec(spec.get());
  // Region 0 cut on m1 at 4 (children 1, 2), then 2 cut on m1 at 7 (3, 4),
  // then 1 on s0 at 0 (5, 6); the second arrives first and waits.
  const SplitEvent s1{.step = 10,
                      .parent = 0,
                      .left = 1,
                      .right = 2,
                      .dim = 1,
                      .cut = 4.0,
                      .left_count = 1,
                      .right_count = 1};
  const SplitEvent s2{.step = 20,
                      .parent = 2,
                      .left = 3,
                      .right = 4,
                      .dim = 1,
                      .cut = 7.0,
                      .left_count = 1,
                      .right_count = 1};
  const SplitEvent s3{.step = 30,
                      .parent = 1,
                      .left = 5,
                      .right = 6,
                      .dim = 2,
                      .cut = 0.0,
                      .left_count = 1,
                      .right_count = 1};
  b.OnSplit(dds::ToSample(s2, "r"));
  EXPECT_EQ(b.split_count(), 0u);
  b.OnSplit(dds::ToSample(s1, "r"));
  b.OnSplit(dds::ToSample(s1, "r"));  // a replica's copy
  b.OnSplit(dds::ToSample(s3, "r"));
  b.OnSplit(dds::ToSample(s3, "other run"));
  EXPECT_EQ(b.split_count(), 3u);
  EXPECT_EQ(b.refused(), 1u);
  const json j = b.State(0, 0);
  ASSERT_EQ(j["splits"].size(), 3u);
  EXPECT_EQ(j["splits"][0]["parent"], 0);
  EXPECT_EQ(j["splits"][1]["parent"], 2);
  // Dimension 1 cut twice, 2 once: the map is m1 x s0.
  const json& m = j["map"];
  EXPECT_EQ(m["dims"], json({1, 2}));
  std::map<int, json> boxes;
  for (const auto& l : m["leaves"]) boxes[l["region"].get<int>()] = {l["x"], l["y"]};
  ASSERT_EQ(boxes.size(), 4u);
  EXPECT_EQ(boxes[3], json({{4.0, 7.0}, {-1.0, 1.0}}));
  EXPECT_EQ(boxes[4], json({{7.0, 10.0}, {-1.0, 1.0}}));
  EXPECT_EQ(boxes[5], json({{0.0, 4.0}, {-1.0, 0.0}}));
  EXPECT_EQ(boxes[6], json({{0.0, 4.0}, {0.0, 1.0}}));
  // Nothing new after the cursor.
  EXPECT_TRUE(b.State(j["cursor"], 0)["splits"].empty());
}

TEST(Board, MissedHeartbeatsAndAge) {
  Board b({}, std::nullopt);
  iac_msgs_ServiceStatus s{};
  s.service = const_cast<char*>("selector");
  s.run_id = const_cast<char*>("r");
  s.role = iac_msgs_SELECTOR;
  s.state = iac_msgs_RUNNING;
  for (std::uint64_t hb : {5u, 6u, 9u, 10u}) {  // 7 and 8 lost
    s.heartbeat = hb;
    s.step = hb * 100;
    b.OnStatus(s, static_cast<double>(hb));
  }
  const json row = b.State(0, 12.5)["services"][0];
  EXPECT_EQ(row["service"], "selector");
  EXPECT_EQ(row["state"], "running");
  EXPECT_EQ(row["step"], 1000);
  EXPECT_EQ(row["missed"], 2);
  EXPECT_DOUBLE_EQ(row["heartbeat_age_s"].get<double>(), 2.5);
  EXPECT_TRUE(row["healthy"].get<bool>());
  EXPECT_EQ(b.State(0, 12.5)["step"], nullptr);  // no world bridge heard
}

}  // namespace
}  // namespace iac::dashboard
