#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "tests/mcap/mcap_test_util.h"

namespace iac::mcap {
namespace {

using testing::Msg;
using testing::Prefix;
using testing::ReadAll;
using testing::Sample;
using testing::TestOptions;
using testing::WriteSample;

// The messages a reader must recover from the first `cut` bytes: those
// whose chunk (or record) is complete within them.
std::vector<Msg> ExpectedAt(const Sample& s, std::uint64_t cut) {
  std::vector<Msg> out;
  for (const Msg& m : s.messages) {
    if (m.complete_at <= cut) out.push_back(m);
  }
  return out;
}

// Opens the first `cut` bytes and checks that exactly the expected messages
// come back, that statistics agree with them and that the stop is explained.
void CheckCut(const Sample& s, std::size_t cut) {
  SCOPED_TRACE("cut at " + std::to_string(cut) + " of " + std::to_string(s.bytes.size()));
  McapReader r = McapReader::FromBytes(Prefix(s.bytes, cut));
  ScanStatus st;
  const std::vector<Msg> got = ReadAll(r, &st);
  const std::vector<Msg> want = ExpectedAt(s, cut);
  ASSERT_EQ(got.size(), want.size()) << st.ToString();
  EXPECT_EQ(got, want);
  if (cut == s.bytes.size()) {
    EXPECT_TRUE(r.has_summary());
    EXPECT_TRUE(st.complete());
  } else {
    EXPECT_FALSE(r.has_summary());
    EXPECT_FALSE(st.reason.empty());
    EXPECT_EQ(r.statistics().message_count, want.size());
    EXPECT_LE(r.channels().size(), s.channels.size());
  }
}

struct Config {
  const char* name;
  bool chunked;
  Compression compression;
};

class TruncationTest : public ::testing::TestWithParam<Config> {};

// Tests that a small file cut at EVERY byte offset still opens and yields
// exactly the messages of every complete chunk (unchunked: of every
// complete message record), nothing more, nothing damaged.
TEST_P(TruncationTest, EveryByteOffsetOfASmallFile) {
  const Sample s =
      WriteSample(TestOptions(GetParam().chunked, GetParam().compression, 400), 24, 11);
  ASSERT_LT(s.bytes.size(), 20000u);
  if (GetParam().chunked) {
    ASSERT_GE(s.statistics.chunk_count, 4u);
  }
  for (std::size_t cut = 0; cut <= s.bytes.size(); ++cut) {
    CheckCut(s, cut);
    if (::testing::Test::HasFailure()) break;
  }
}

// Tests that a bigger file cut at sampled offsets (random, around every
// chunk boundary, at message record ends) meets the same rule.
TEST_P(TruncationTest, SampledOffsetsOfABiggerFile) {
  const Sample s =
      WriteSample(TestOptions(GetParam().chunked, GetParam().compression, 8192), 1500, 12);
  std::mt19937_64 rng(12);
  std::vector<std::size_t> cuts;
  for (int i = 0; i < 100; ++i)
    cuts.push_back(static_cast<std::size_t>(rng() % (s.bytes.size() + 1)));
  for (const ChunkIndex& ci : s.chunk_indexes) {
    const std::size_t end = ci.chunk_start_offset + ci.chunk_length;
    cuts.insert(cuts.end(), {end - 1, end, end + 1, ci.chunk_start_offset + 9});
  }
  for (const Msg& m : s.messages) {
    if (rng() % 25 == 0) cuts.insert(cuts.end(), {m.complete_at - 1, m.complete_at});
  }
  for (const std::size_t cut : cuts) {
    CheckCut(s, std::min(cut, s.bytes.size()));
    if (::testing::Test::HasFailure()) break;
  }
}

// Tests that garbage after the last complete chunk (a torn write, a disk
// that kept stale blocks) stops the scan there, with every earlier message.
TEST_P(TruncationTest, GarbageTail) {
  const Sample s =
      WriteSample(TestOptions(GetParam().chunked, GetParam().compression, 1024), 200, 13);
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 40; ++trial) {
    const std::size_t cut = static_cast<std::size_t>(rng() % s.bytes.size());
    std::vector<std::uint8_t> f = Prefix(s.bytes, cut);
    const std::size_t junk = 1 + rng() % 5000;
    for (std::size_t i = 0; i < junk; ++i) f.push_back(static_cast<std::uint8_t>(rng()));
    SCOPED_TRACE("garbage after " + std::to_string(cut));
    McapReader r = McapReader::FromBytes(f);
    ScanStatus st;
    const std::vector<Msg> got = ReadAll(r, &st);
    const std::vector<Msg> want = ExpectedAt(s, cut);
    // Everything complete before the garbage comes back; random bytes do not
    // pass for a valid chunk (CRC) or a message on a known channel.
    ASSERT_GE(got.size(), want.size()) << st.ToString();
    EXPECT_TRUE(std::equal(want.begin(), want.end(), got.begin()));
    if (GetParam().chunked) {
      EXPECT_EQ(got.size(), want.size()) << st.ToString();
    }
    EXPECT_FALSE(r.has_summary());
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, TruncationTest,
                         ::testing::Values(Config{"unchunked", false, Compression::kNone},
                                           Config{"chunked", true, Compression::kNone},
                                           Config{"zstd", true, Compression::kZstd}),
                         [](const auto& p) { return std::string(p.param.name); });

// Tests that the status names where and why a scan stopped.
TEST(RecoveryTest, StatusSaysWhereAndWhy) {
  const Sample s = WriteSample(TestOptions(true, Compression::kZstd, 1024), 100, 14);
  const ChunkIndex& second = s.chunk_indexes.at(1);
  const std::size_t cut = second.chunk_start_offset + 100;
  McapReader r = McapReader::FromBytes(Prefix(s.bytes, cut));
  ScanStatus st;
  ReadAll(r, &st);
  EXPECT_EQ(st.end, ScanStatus::End::kTruncated);
  EXPECT_EQ(st.offset, second.chunk_start_offset);
  EXPECT_NE(st.reason.find("Chunk record at offset " + std::to_string(second.chunk_start_offset)),
            std::string::npos)
      << st.reason;
  EXPECT_NE(st.reason.find("cut short"), std::string::npos) << st.reason;
  EXPECT_NE(r.summary_problem().find("closing magic"), std::string::npos) << r.summary_problem();
  const std::string info = FormatInfo(r.Info());
  EXPECT_NE(info.find("recovered by a scan"), std::string::npos) << info;
  EXPECT_NE(info.find("truncated"), std::string::npos) << info;
}

}  // namespace
}  // namespace iac::mcap
