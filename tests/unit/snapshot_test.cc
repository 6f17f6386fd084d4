// Predictor snapshots (docs/distribution.md, "Snapshots") against the
// uninterrupted learner: saved at several steps of a real toy-room run,
// written, read, loaded and learnt on, every later step's result (region,
// error, progress, split) and the final state equal the uninterrupted one's,
// bit for bit. Damaged files are refused with what is wrong; a full disk
// keeps the previous file.
#include "common/snapshot/snapshot.h"

#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cstring>
#include <fstream>

#include "common/config/config.h"
#include "common/iac/rng.h"
#include "common/runner/runner.h"
#include "common/snapshot/writer.h"
#include "tests/unit/run_transitions.h"

namespace iac {
namespace {

namespace fs = std::filesystem;
using snapshot::PredictorSnapshot;
using snapshot::SnapshotError;

void ExpectSame(const LearnResult& a, const LearnResult& b, std::size_t t) {
  ASSERT_EQ(a.region, b.region) << "step " << t;
  // Bit for bit: the doubles compared as bytes.
  ASSERT_EQ(0, std::memcmp(&a.error, &b.error, sizeof a.error)) << "step " << t;
  ASSERT_EQ(0, std::memcmp(&a.progress, &b.progress, sizeof a.progress)) << "step " << t;
  ASSERT_EQ(0, std::memcmp(&a.mean_error, &b.mean_error, sizeof a.mean_error)) << "step " << t;
  ASSERT_EQ(a.split, b.split) << "step " << t;
}

class SnapshotTest : public ::testing::TestWithParam<bool> {  // expert.monolithic
 protected:
  void SetUp() override {
    config_.world = WorldKind::kToyRoom;
    config_.steps = 3000;
    config_.regions.split_threshold = 40;  // many splits
    config_.expert.monolithic = GetParam();
    Runner runner(config_, 7);
    runner.Run(&run_);
    spec_ = MakeWorld(config_)->spec();
  }
  Shard NewShard() const {
    return Shard(spec_, config_.expert, config_.regions, config_.progress, ShardLayout{});
  }
  // The results of the shard learning steps [from, to), in step order.
  std::vector<LearnResult> Learn(Shard& shard, std::size_t from, std::size_t to) const {
    std::vector<LearnResult> out;
    for (std::size_t t = from; t < to; ++t) {
      shard.AddTransition(t, run_.steps[t].sm, run_.steps[t].s_next);
    }
    shard.Advance([&](const ShardOutput& o) { out.push_back(o.result); });
    return out;
  }
  PredictorSnapshot Wrap(const Shard& shard) const {
    PredictorSnapshot s;
    s.run_id = "snapshot-test";
    s.world = spec_.name;
    s.sm_dim = static_cast<std::uint32_t>(spec_.sm_dim());
    s.sensor_dim = static_cast<std::uint32_t>(spec_.sensor_dim());
    s.shard = shard.Save();
    s.stats = {{0, 7, 1}, {2, 9, 3}};
    return s;
  }
  Experiment config_;
  RunTransitions run_;
  WorldSpec spec_;
};

TEST_P(SnapshotTest, LoadedAndLearntOnEqualsTheUninterruptedLearner) {
  Shard whole = NewShard();
  const std::vector<LearnResult> oracle = Learn(whole, 0, run_.steps.size());
  ASSERT_EQ(oracle.size(), run_.steps.size());
  ASSERT_GT(whole.learner().partition().splits().size(), 10u);
  const std::string final_bytes = snapshot::Encode(Wrap(whole));
  for (const std::size_t at : {0ul, 1ul, 41ul, 777ul, 1500ul, 2999ul}) {
    Shard first = NewShard();
    Learn(first, 0, at);
    ASSERT_TRUE(first.Snapshottable());
    const PredictorSnapshot read = snapshot::Decode(snapshot::Encode(Wrap(first)));
    EXPECT_EQ(read.run_id, "snapshot-test");
    EXPECT_EQ(read.stats, Wrap(first).stats);
    ASSERT_EQ(read.shard.step, at);
    Shard second = NewShard();
    second.Load(read.shard);
    EXPECT_EQ(second.next_step(), at);
    const std::vector<LearnResult> rest = Learn(second, at, run_.steps.size());
    ASSERT_EQ(rest.size(), run_.steps.size() - at) << "saved at " << at;
    for (std::size_t i = 0; i < rest.size(); ++i) ExpectSame(rest[i], oracle[at + i], at + i);
    // And the state learnt is the same, every byte of it.
    EXPECT_EQ(snapshot::Encode(Wrap(second)), final_bytes) << "saved at " << at;
  }
}

// An instance of several is not snapshotted yet (docs/distribution.md,
// "Snapshots"): it says so rather than save a state that may hold later steps.
TEST_P(SnapshotTest, AnInstanceOfSeveralIsRefused) {
  if (GetParam()) GTEST_SKIP() << "the monolithic expert cannot be shared out";
  Shard two(spec_, config_.expert, config_.regions, config_.progress, ShardLayout{1, 2, 1});
  EXPECT_FALSE(two.Snapshottable());
  EXPECT_THROW(two.Save(), std::logic_error);
  Shard one = NewShard();
  Learn(one, 0, 100);
  try {
    two.Load(one.Save());
    ADD_FAILURE() << "instance 1 of 2 loaded a snapshot";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("single predictor only, not by instance 1 of 2"),
              std::string::npos)
        << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(Experts, SnapshotTest, ::testing::Values(false, true));

class SnapshotFileTest : public SnapshotTest {
 protected:
  std::string Bytes() {
    Shard s = NewShard();
    Learn(s, 0, 600);
    return snapshot::Encode(Wrap(s));
  }
  void ExpectRefused(const std::string& bytes, const std::string& what) {
    try {
      snapshot::Decode(bytes);
      ADD_FAILURE() << "accepted; expected: " << what;
    } catch (const SnapshotError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  }
};

TEST_P(SnapshotFileTest, TruncatedOrCorruptIsRefusedWithWhatIsWrong) {
  const std::string good = Bytes();
  ExpectRefused(good.substr(0, 5), "not a snapshot");
  ExpectRefused("XACSNAP\n" + good.substr(8), "not a snapshot");
  std::string v2 = good;
  v2[8] = 2;
  ExpectRefused(v2, "snapshot format version 2, this build reads version 1");
  for (const std::size_t cut : {12ul, 20ul, good.size() / 2, good.size() - 1}) {
    ExpectRefused(good.substr(0, cut), "truncated or corrupt");
  }
  ExpectRefused(good + "xyz", "3 bytes after the zstd frame");
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  ExpectRefused(flipped, "corrupt");
  // The checksum: the last byte of the frame is the content checksum's.
  std::string sum = good;
  sum.back() ^= 0x01;
  ExpectRefused(sum, "checksum");
}

TEST_P(SnapshotFileTest, ContentThatDoesNotFitIsRefusedByTheLoad) {
  Shard s = NewShard();
  Learn(s, 0, 600);
  PredictorSnapshot bad = Wrap(s);
  bad.shard.learner.held.back().rows.pop_back();
  Shard fresh = NewShard();
  try {
    fresh.Load(bad.shard);
    ADD_FAILURE() << "a row short was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("region " +
                                         std::to_string(bad.shard.learner.held.back().region)),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(fresh.next_step(), 0u);  // unchanged
  PredictorSnapshot late = Wrap(s);
  late.shard.step = 3;  // splits after the step
  EXPECT_THROW(fresh.Load(late.shard), std::invalid_argument);
}

TEST_P(SnapshotFileTest, WrittenAtomicallyTheNewestTwoKept) {
  const fs::path dir =
      fs::path(testing::TempDir()) / ("snapshot-files-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string bytes = Bytes();
  for (const std::uint64_t step : {100ul, 300ul, 200ul, 400ul}) {
    snapshot::WriteAtomically(snapshot::FileOf(dir, step), bytes);
    snapshot::Prune(dir, 2);
  }
  const auto listed = snapshot::List(dir);
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_EQ(listed[0].step, 400u);
  EXPECT_EQ(listed[1].step, 300u);
  EXPECT_EQ(listed[0].path.filename(), "snapshot-000000000400.iacsnap");
  EXPECT_EQ(snapshot::ReadFile(listed[0].path).shard.step, 600u);
  // A damaged file is named.
  fs::resize_file(listed[0].path, 100);
  try {
    snapshot::ReadFile(listed[0].path);
    ADD_FAILURE() << "a truncated file was read";
  } catch (const SnapshotError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(listed[0].path.string() + ": truncated", 0), 0u)
        << e.what();
  }
  try {
    snapshot::WriteAtomically(dir / "missing" / "x.iacsnap", bytes);
    ADD_FAILURE() << "written into a missing directory";
  } catch (const SnapshotError& e) {
    EXPECT_NE(std::string(e.what()).find("missing/x.iacsnap.tmp: No such file or directory"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

// A full disk (a 256 KiB tmpfs; root, else skipped): the writer reports the
// file and the cause, the previous snapshot stays whole, no temporary file
// is left, and the next write that fits succeeds.
TEST_P(SnapshotFileTest, FullDiskKeepsThePreviousSnapshot) {
  if (GetParam()) GTEST_SKIP() << "once is enough";
  const fs::path dir =
      fs::path(testing::TempDir()) / ("snapshot-full-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  if (::mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=256k") != 0) {
    GTEST_SKIP() << "cannot mount a tmpfs on " << dir << ": " << std::strerror(errno);
  }
  std::vector<snapshot::Writer::Result> results;
  {
    snapshot::Writer w(
        dir, 2, [&](const snapshot::Writer::Result& r) { results.push_back(r); }, 0);
    Shard small = NewShard();
    Learn(small, 0, 300);
    ASSERT_TRUE(w.Submit(Wrap(small)));
    w.Wait();
    PredictorSnapshot big = Wrap(small);
    big.shard.step = 301;
    Rng rng(1);  // 1 MiB of random letters: some 600 KiB once compressed
    big.run_id.resize(1 << 20);
    for (char& c : big.run_id) c = static_cast<char>('a' + rng.Below(26));
    ASSERT_TRUE(w.Submit(big));
    w.Wait();
    ASSERT_TRUE(w.Submit(Wrap(small)));  // fits again
    w.Wait();
  }
  ASSERT_EQ(results.size(), 3u);
  EXPECT_EQ(results[0].error, "");
  const std::string want = snapshot::FileOf(dir, 301).string() + ".tmp: No space left on device";
  EXPECT_NE(results[1].error.find(want), std::string::npos) << results[1].error;
  EXPECT_EQ(results[2].error, "");
  const auto listed = snapshot::List(dir);
  ASSERT_EQ(listed.size(), 1u);  // 300, written twice; never 301
  EXPECT_EQ(snapshot::ReadFile(listed[0].path).shard.step, 300u);
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_NE(e.path().extension(), ".tmp");
  // With the default margin (4 MiB left free), nothing fits on 256 KiB:
  // refused before a byte is written, saying why.
  {
    snapshot::Writer w(dir, 2, [&](const snapshot::Writer::Result& r) { results.push_back(r); });
    Shard small = NewShard();
    Learn(small, 0, 300);
    PredictorSnapshot later = Wrap(small);
    later.shard.step = 302;
    ASSERT_TRUE(w.Submit(later));
    w.Wait();
  }
  ASSERT_EQ(results.size(), 4u);
  EXPECT_EQ(results[3].error.rfind(
                "not writing " + snapshot::FileOf(dir, 302).string() + ": it needs ", 0),
            0u)
      << results[3].error;
  EXPECT_NE(results[3].error.find("less than that plus the 4 MiB left for the recording"),
            std::string::npos)
      << results[3].error;
  EXPECT_EQ(snapshot::List(dir).size(), 1u);
  ::umount2(dir.c_str(), MNT_DETACH);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Experts, SnapshotFileTest, ::testing::Values(false, true));

}  // namespace
}  // namespace iac
