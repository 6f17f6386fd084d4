// The door room's dynamics, labels, constants and test set, worked by hand
// (docs/worlds.md, "Door room").
#include "common/worlds/door_room.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/analysis/analysis.h"
#include "common/config/config.h"

namespace iac {
namespace {

using ::testing::HasSubstr;

std::vector<int> Labels(const DoorRoom& w, const std::vector<float>& m) {
  std::vector<int> out(3);
  w.Label(m, w.sensors(), out);
  return out;
}

TEST(DoorRoomTest, TheLeverOpensTheDoorAndTheRoomLightsOnlyWhileItIsOpen) {
  // Tests the rules on a hand-worked sequence of actions (place, x, y).
  DoorRoom w;
  w.Reset(1);
  EXPECT_EQ(w.spec().name, "door_room");
  EXPECT_EQ(std::vector<float>(w.sensors().begin(), w.sensors().end()), (std::vector<float>{0, 0}));
  const auto state = [&w] { return std::vector<float>(w.sensors().begin(), w.sensors().end()); };
  w.Act(std::vector<float>{0.9f, 0.25f, 0.25f});  // the room, dark: light 0
  EXPECT_EQ(state(), (std::vector<float>{0, 0}));
  EXPECT_EQ(Labels(w, {0.9f, 0.25f, 0.25f}), (std::vector<int>{1, 0, 0}));
  w.Act(std::vector<float>{0.2f, 0.75f, 0.3f});  // the hall, x in [0.7, 0.8): the lever
  EXPECT_EQ(state(), (std::vector<float>{1, 0}));
  EXPECT_EQ(Labels(w, {0.2f, 0.75f, 0.3f}), (std::vector<int>{0, 1, 0}));
  w.Act(std::vector<float>{0.8f, 0.25f, 0.25f});  // 0.5 + 0.4 sin(π/2) sin(π/2)
  EXPECT_EQ(state(), (std::vector<float>{1, 0.9f}));
  EXPECT_EQ(Labels(w, {0.8f, 0.25f, 0.25f}), (std::vector<int>{1, 1, 1}));
  w.Act(std::vector<float>{0.5f, 0.75f, 0.25f});  // place 0.5 is the room; sin(3π/2) = −1
  EXPECT_FLOAT_EQ(w.sensors()[1], 0.1f);
  EXPECT_EQ(w.sensors()[0], 1.0f);              // room actions leave the door as it was
  w.Act(std::vector<float>{0.4f, 0.5f, 0.9f});  // the hall, lever let go: closed, light 0
  EXPECT_EQ(state(), (std::vector<float>{0, 0}));
  w.Act(std::vector<float>{0.8f, 0.25f, 0.25f});  // dark again
  EXPECT_EQ(state(), (std::vector<float>{0, 0}));
  EXPECT_TRUE(w.Pulls(0.7) && w.Pulls(0.79) && !w.Pulls(0.8) && !w.Pulls(0.69));
}

TEST(DoorRoomTest, RefusesABadActionAndKeepsItsState) {
  // Tests that an action out of range throws naming the channel, and that
  // the door and the light are then unchanged.
  DoorRoom w;
  w.Act(std::vector<float>{0.1f, 0.75f, 0.0f});
  try {
    w.Act(std::vector<float>{0.6f, 1.5f, 0.5f});
    FAIL() << "an out-of-range x was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("x"));
  }
  EXPECT_EQ(w.sensors()[0], 1.0f);
  EXPECT_EQ(w.sensors()[1], 0.0f);
  std::vector<int> two(2);
  EXPECT_THROW(w.Label(std::vector<float>{0.1f, 0.1f, 0.1f}, w.sensors(), two),
               std::invalid_argument);
}

TEST(DoorRoomTest, ConstantsAreCheckedByName) {
  // Tests that each out-of-range constant is refused naming its field, in
  // the world and through the config.
  EXPECT_FALSE(Invalid(DoorRoomParams{}));
  DoorRoomParams p;
  p.lever_hi = 0.6;  // below lever_lo
  ASSERT_TRUE(Invalid(p));
  EXPECT_EQ(Invalid(p)->field, "lever_hi");
  p = {};
  p.hall_share = 1.0;
  EXPECT_EQ(Invalid(p)->field, "hall_share");
  p = {};
  p.light_amplitude = 0.6;
  EXPECT_EQ(Invalid(p)->field, "light_amplitude");
  try {
    ParseExperimentJson(R"({"world":"door_room","door_room":{"light_cycles":0}})");
    FAIL() << "light_cycles 0 was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "door_room.light_cycles");
  }
  const Experiment e = ParseExperimentJson(R"({"world":"door_room","policy":{"kind":"Q_LEARNING",
      "discount":0.5,"learning_rate":0.2}})");
  EXPECT_EQ(MakeWorld(e)->spec().name, "door_room");
  EXPECT_EQ(ParseExperimentJson(ToJson(e)), e);
  EXPECT_THROW(ParseExperimentJson(R"({"policy":{"discount":1}})"), ConfigError);
  EXPECT_THROW(ParseExperimentJson(R"({"policy":{"learning_rate":0}})"), ConfigError);
}

TEST(DoorRoomTest, OpenRoomTestSetHoldsRoomActionsWithTheDoorOpen) {
  // Tests that every row of the open-room test set is a room action with the
  // door open before and after, and its outcome the room's light there.
  const DoorRoom w;
  const analysis::TestSet set = analysis::MakeOpenRoomTestSet(DoorRoomParams{}, 1000003, 50);
  ASSERT_EQ(set.size(), 50u);
  ASSERT_EQ(set.sm_dim, 5u);
  for (std::size_t i = 0; i < set.size(); ++i) {
    const float* row = &set.rows[i * 7];
    EXPECT_GE(row[0], 0.5f);
    EXPECT_EQ(row[3], 1.0f);
    EXPECT_EQ(row[5], 1.0f);
    EXPECT_EQ(row[6], static_cast<float>(w.Light(row[1], row[2])));
    if (i > 0) {
      EXPECT_EQ(row[4], set.rows[(i - 1) * 7 + 6]);  // S(t) is the last S(t+1)
    }
  }
}

}  // namespace
}  // namespace iac
