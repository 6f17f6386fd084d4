#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "tests/mcap/mcap_test_util.h"

namespace iac::mcap {
namespace {

using testing::Msg;
using testing::ReadAll;
using testing::Sample;
using testing::TestOptions;
using testing::WriteSample;

// True if `got` is `all` with some elements left out, order kept.
bool IsSubsequence(const std::vector<Msg>& got, const std::vector<Msg>& all) {
  std::size_t j = 0;
  for (const Msg& m : got) {
    while (j < all.size() && !(all[j] == m)) ++j;
    if (j == all.size()) return false;
    ++j;
  }
  return true;
}

// Reads a damaged file every way the library offers. Returns false if it
// did not open (a clear McapError); otherwise checks that every message
// whose record lies wholly before the first damaged byte came back intact
// and that any message that is not one of the originals (in order) comes
// with a corrupt status.
bool Exercise(const Sample& s, const std::vector<std::uint8_t>& bytes, std::size_t first_damaged) {
  std::optional<McapReader> r;
  try {
    r.emplace(McapReader::FromBytes(bytes));
  } catch (const McapError& e) {
    EXPECT_FALSE(std::string(e.what()).empty());
    // Opening only reads the magic, the Header and the summary (whose
    // problems fall back to a scan): the damage must be in the first two.
    EXPECT_LT(first_damaged, 8 + 9 + 4 + 4 + 3) << e.what();
    return false;
  }
  ScanStatus st;
  const std::vector<Msg> got = ReadAll(*r, &st);
  std::size_t intact = 0;
  while (intact < s.messages.size() && s.messages[intact].complete_at <= first_damaged) ++intact;
  EXPECT_GE(got.size(), intact) << st.ToString();
  EXPECT_TRUE(std::equal(
      s.messages.begin(),
      s.messages.begin() + static_cast<std::ptrdiff_t>(std::min(intact, got.size())), got.begin()));
  // A finished file has a CRC over its whole data section: damage that no
  // record-level CRC caught still ends the scan with an error.
  EXPECT_TRUE(IsSubsequence(got, s.messages) || st.end == ScanStatus::End::kCorrupt)
      << "damage at " << first_damaged << ": " << st.ToString();
  EXPECT_TRUE(st.complete() || !st.reason.empty());
  // None of these may crash, whatever they find.
  try {
    (void)r->statistics();
    (void)r->channels();
    (void)r->schemas();
    (void)FormatInfo(r->Info());
    (void)r->Check();
    (void)r->ReadAttachments();
    (void)r->ReadMetadata();
  } catch (const McapError&) {
    // A clear error is an acceptable answer.
  }
  return true;
}

struct Config {
  const char* name;
  bool chunked;
  Compression compression;
};

class CorruptionTest : public ::testing::TestWithParam<Config> {};

// Tests that flipping any single byte of a small file gives a clear error
// or a subset of the messages (everything before the damage intact), never
// a crash: a message that is not one of the originals only ever comes with
// a corrupt status (chunk CRCs, or the data section CRC at Data End).
TEST_P(CorruptionTest, EverySingleByteFlip) {
  const Sample s =
      WriteSample(TestOptions(GetParam().chunked, GetParam().compression, 300), 16, 21);
  std::mt19937_64 rng(21);
  int failed_to_open = 0;
  for (std::size_t at = 0; at < s.bytes.size(); ++at) {
    std::vector<std::uint8_t> f = s.bytes;
    f[at] ^= static_cast<std::uint8_t>(1 + rng() % 255);
    SCOPED_TRACE("flip at " + std::to_string(at));
    if (!Exercise(s, f, at)) ++failed_to_open;
    if (::testing::Test::HasFailure()) break;
  }
  EXPECT_GT(failed_to_open, 0);  // the magic, at least
}

// Tests that many random multi-byte damages (flips, zeroed runs,
// overwritten lengths) of a bigger file meet the same rules.
TEST_P(CorruptionTest, RandomDamage) {
  const Sample s =
      WriteSample(TestOptions(GetParam().chunked, GetParam().compression, 2048), 300, 22);
  std::mt19937_64 rng(22);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<std::uint8_t> f = s.bytes;
    std::size_t first = f.size();
    const int kind = static_cast<int>(rng() % 3);
    const int n = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < n; ++k) {
      const std::size_t at = 8 + static_cast<std::size_t>(rng() % (f.size() - 8));
      first = std::min(first, at);
      if (kind == 0) {
        f[at] ^= static_cast<std::uint8_t>(1 + rng() % 255);
      } else if (kind == 1) {
        std::fill(f.begin() + static_cast<std::ptrdiff_t>(at),
                  f.begin() + static_cast<std::ptrdiff_t>(std::min(f.size(), at + 1 + rng() % 64)),
                  0);
      } else {
        for (std::size_t i = at; i < std::min(f.size(), at + 8); ++i)
          f[i] = 0xFF;  // an absurd length
      }
    }
    SCOPED_TRACE("trial " + std::to_string(trial));
    Exercise(s, f, first);
    if (::testing::Test::HasFailure()) break;
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, CorruptionTest,
                         ::testing::Values(Config{"unchunked", false, Compression::kNone},
                                           Config{"chunked", true, Compression::kNone},
                                           Config{"zstd", true, Compression::kZstd}),
                         [](const auto& p) { return std::string(p.param.name); });

std::string StopReason(std::vector<std::uint8_t> bytes) {
  McapReader r = McapReader::FromBytes(std::move(bytes));
  ScanStatus st;
  ReadAll(r, &st);
  return st.ToString();
}

// The file the tests of error messages damage: zstd chunks, no extras.
Sample ErrorSample() {
  return WriteSample(TestOptions(true, Compression::kZstd, 1024), 60, 23, false);
}

void ExpectOpenError(std::vector<std::uint8_t> b, const std::string& what) {
  try {
    McapReader::FromBytes(std::move(b));
    ADD_FAILURE() << "opened; expected " << what;
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

// Tests that damage found on opening is named: bad magic, a non-Header
// first record.
TEST(CorruptionTest, OpeningErrorsSayWhatIsWrong) {
  const Sample s = ErrorSample();
  {
    auto b = s.bytes;
    b[1] = 'X';
    ExpectOpenError(b, "bad magic");
    ExpectOpenError(std::vector<std::uint8_t>{'h', 'e', 'l', 'l', 'o'}, "bad magic");
  }
  {
    auto b = s.bytes;
    b[8] = 0x05;
    ExpectOpenError(b, "not a Header");
  }
}

// Tests that damage found by a scan is named: an absurd length, a chunk CRC,
// a zstd failure, an unsupported compression.
TEST(CorruptionTest, ScanErrorsSayWhatIsWrong) {
  const Sample s = ErrorSample();
  const ChunkIndex ci = s.chunk_indexes.at(1);
  {
    auto b = s.bytes;
    StoreU64(b.data() + ci.chunk_start_offset + 1, std::uint64_t{1} << 62);
    const std::string why = StopReason(b);
    EXPECT_NE(why.find("absurd"), std::string::npos) << why;
    EXPECT_NE(why.find("offset " + std::to_string(ci.chunk_start_offset)), std::string::npos)
        << why;
  }
  {
    // The stored CRC field: 9 (prefix) + 8 + 8 + 8 bytes into the chunk.
    auto b = s.bytes;
    b[ci.chunk_start_offset + 9 + 24] ^= 1;
    const std::string why = StopReason(b);
    EXPECT_NE(why.find("CRC mismatch"), std::string::npos) << why;
    McapReader r = McapReader::FromBytes(b);
    EXPECT_TRUE(r.has_summary());  // the summary is fine; the data is not
    const auto problems = r.Check();
    EXPECT_FALSE(problems.empty());
  }
  {
    // Damage in the middle of the compressed records.
    auto b = s.bytes;
    const std::size_t mid = ci.chunk_start_offset + ci.chunk_length - ci.compressed_size / 2;
    for (std::size_t i = mid; i < mid + 16; ++i) b[i] = static_cast<std::uint8_t>(i * 37);
    const std::string why = StopReason(b);
    EXPECT_TRUE(why.find("zstd") != std::string::npos || why.find("CRC") != std::string::npos)
        << why;
  }
  {
    // "zstd" -> "lz4\0"-sized rename: same length, unknown algorithm.
    auto b = s.bytes;
    const std::size_t name = ci.chunk_start_offset + 9 + 28 + 4;
    b[name] = 'l';
    b[name + 1] = 'z';
    b[name + 2] = 'm';
    b[name + 3] = 'a';
    const std::string why = StopReason(b);
    EXPECT_NE(why.find("unsupported compression 'lzma'"), std::string::npos) << why;
  }
}

// Tests that a summary CRC mismatch is named and leaves the summary unused,
// the intact data section read by a scan.
TEST(CorruptionTest, SummaryCrcMismatchFallsBackToAScan) {
  const Sample s = ErrorSample();
  {
    auto b = s.bytes;
    b[b.size() - kFileTailSize - 3] ^= 0x40;  // inside the summary offsets
    McapReader r = McapReader::FromBytes(b);
    EXPECT_FALSE(r.has_summary());
    EXPECT_NE(r.summary_problem().find("summary CRC mismatch"), std::string::npos)
        << r.summary_problem();
    EXPECT_EQ(ReadAll(r), s.messages);  // the data section is intact
    EXPECT_EQ(r.statistics(), s.statistics);
  }
}

// Tests that a chunk whose uncompressed_size lies (not CRC-protected) is
// caught by the zstd frame header before any allocation is made.
TEST(CorruptionTest, LyingUncompressedSize) {
  const Sample s = WriteSample(TestOptions(true, Compression::kZstd, 1024), 30, 24, false);
  const ChunkIndex ci = s.chunk_indexes.at(0);
  auto b = s.bytes;
  StoreU64(b.data() + ci.chunk_start_offset + 9 + 16, std::uint64_t{900} << 20);  // 900 MiB
  const std::string why = StopReason(b);
  EXPECT_NE(why.find("zstd: the frames hold"), std::string::npos) << why;
  StoreU64(b.data() + ci.chunk_start_offset + 9 + 16, std::uint64_t{1} << 50);
  const std::string over = StopReason(b);
  EXPECT_NE(over.find("over the limit"), std::string::npos) << over;
}

}  // namespace
}  // namespace iac::mcap
