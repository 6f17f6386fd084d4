// No silent hang, without DDS (common/dds/watch.h): when a wait is
// announced, how a silent peer is named, and when the wait is over.
#include "common/dds/watch.h"

#include <gtest/gtest.h>

namespace iac::dds {
namespace {

using namespace std::chrono_literals;

const WatchClock::time_point t0{};

TEST(PeerBoard, NamesASilentPeerAndOneNeverHeard) {
  PeerBoard b;
  EXPECT_EQ(b.Silence(Role::kAssessor, t0, 2s), "no assessor has been heard from");
  b.Heard(Role::kAssessor, 42, t0 + 1s);
  EXPECT_EQ(b.Silence(Role::kAssessor, t0 + 2900ms, 2s), std::nullopt);
  EXPECT_EQ(b.Silence(Role::kAssessor, t0 + 3500ms, 2s),
            "the assessor (pid 42) has sent no heartbeat for 2.5 s");
  b.Heard(Role::kWorldBridge, 7, t0);
  EXPECT_EQ(*b.Silence(Role::kWorldBridge, t0 + 2s, 2s),
            "the world bridge (pid 7) has sent no heartbeat for 2.0 s");
}

TEST(WaitWatch, AnnouncesAWaitAfterThePatienceAndItsEnd) {
  WaitWatch w(3s, 2s);
  PeerBoard b;
  const Awaited a{Role::kAssessor, "the learning progress of region 3 of step 7"};
  for (auto t = 0ms; t <= 3000ms; t += 500ms) {
    b.Heard(Role::kAssessor, 1, t0 + t);  // alive all along
    const WaitChange c = w.Update(7, a, b, t0 + t);
    EXPECT_EQ(c.kind, t < 3000ms ? WaitChange::kNone : WaitChange::kStart) << t.count();
    if (c.kind == WaitChange::kStart) {
      EXPECT_EQ(c.peer, Role::kAssessor);
      EXPECT_EQ(c.message,
                "waiting 3.0 s for the assessor: the learning progress of region 3 of step 7 "
                "(step 7)");
    }
  }
  EXPECT_TRUE(w.waiting());
  EXPECT_EQ(w.Update(7, a, b, t0 + 3500ms).kind, WaitChange::kNone);  // said once
  const WaitChange end = w.Update(8, std::nullopt, b, t0 + 4s);
  EXPECT_EQ(end.kind, WaitChange::kEnd);
  EXPECT_EQ(end.message, "waited 4.0 s at step 7");
  EXPECT_FALSE(w.waiting());
}

TEST(WaitWatch, NamesADeadPeerBeforeThePatienceIsOver) {
  // The peer's last heartbeat is at 0.4 s: at 2.4 s it has been silent for
  // 2 s, and the service has waited 2 s too: the wait is announced then,
  // naming the silence, although the patience is 3 s.
  WaitWatch w(3s, 2s);
  PeerBoard b;
  b.Heard(Role::kPredictor, 9, t0 + 400ms);
  const Awaited a{Role::kPredictor, "the error of step 5"};
  EXPECT_EQ(w.Update(5, a, b, t0 + 400ms).kind, WaitChange::kNone);
  EXPECT_EQ(w.Update(5, a, b, t0 + 2300ms).kind, WaitChange::kNone);
  const WaitChange c = w.Update(5, a, b, t0 + 2400ms);
  ASSERT_EQ(c.kind, WaitChange::kStart);
  EXPECT_EQ(c.message,
            "waiting 2.0 s for the predictor: the error of step 5 (step 5); the predictor "
            "(pid 9) has sent no heartbeat for 2.0 s");
}

TEST(WaitWatch, ANewStepOrNothingAwaitedRestartsTheClock) {
  WaitWatch w(3s, 2s);
  PeerBoard b;
  b.Heard(Role::kSelector, 1, t0 + 100s);  // heard "in the future": never silent here
  const Awaited a{Role::kSelector, "the motor command of step 1"};
  w.Update(1, a, b, t0);
  EXPECT_EQ(w.Update(2, a, b, t0 + 2s).kind, WaitChange::kNone);  // step 2 from 2 s
  EXPECT_EQ(w.Update(2, a, b, t0 + 4500ms).kind, WaitChange::kNone);
  EXPECT_EQ(w.Update(2, a, b, t0 + 5s).kind, WaitChange::kStart);
  w.Reset();
  EXPECT_FALSE(w.waiting());
  EXPECT_EQ(w.Update(2, std::nullopt, b, t0 + 9s).kind, WaitChange::kNone);
}

}  // namespace
}  // namespace iac::dds
