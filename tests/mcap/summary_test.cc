// The reader's use of the summary section, and Check(), on small files made
// by hand: each problem with the summary is named and makes the reader fall
// back to a scan.
#include <gtest/gtest.h>

#include <functional>

#include "tests/mcap/mcap_test_util.h"

namespace iac::mcap {
namespace {

using testing::ReadAll;

// The magic and Header{"", "hand"}: 8 + 9 + 4 + 4 + 4 bytes.
constexpr std::uint64_t kDataStart = 29;
// A Data End record: 9 + 4 bytes.
constexpr std::uint64_t kDataEndSize = 13;

const std::vector<std::uint8_t> kPayload = {5, 6};

// The data section of every file here: one schema, one channel, one message
// (unchunked) on it at time 10.
std::vector<std::uint8_t> DataRecords() {
  std::vector<std::uint8_t> d;
  AppendSchema(d, Schema{1, "S", "omgidl", {}});
  AppendChannel(d, Channel{1, 1, "t", "cdr", {}});
  AppendMessage(d, Message{1, 1, 10, 10, kPayload});
  return d;
}

Statistics DataStatistics() {
  Statistics s;
  s.message_count = 1;
  s.schema_count = 1;
  s.channel_count = 1;
  s.message_start_time = 10;
  s.message_end_time = 10;
  s.channel_message_counts = {{1, 1}};
  return s;
}

// A summary section that starts at `start`, built group by group, with a
// Summary Offset record for each group.
struct SummaryBuilder {
  std::uint64_t start = kDataStart + DataRecords().size() + kDataEndSize;
  std::vector<std::uint8_t> records;
  std::vector<SummaryOffset> offsets;

  void Group(Opcode op, const std::function<void(std::vector<std::uint8_t>&)>& append) {
    const std::uint64_t at = start + records.size();
    append(records);
    offsets.push_back({static_cast<std::uint8_t>(op), at, start + records.size() - at});
  }
  // The summary of DataRecords(): its schema, channel and statistics.
  static SummaryBuilder Sound() {
    SummaryBuilder b;
    b.Group(Opcode::kSchema, [](auto& o) { AppendSchema(o, Schema{1, "S", "omgidl", {}}); });
    b.Group(Opcode::kChannel, [](auto& o) { AppendChannel(o, Channel{1, 1, "t", "cdr", {}}); });
    b.Group(Opcode::kStatistics, [](auto& o) { AppendStatistics(o, DataStatistics()); });
    return b;
  }
};

// The whole file: magic, Header, DataRecords(), Data End (no CRC), the
// summary records, their Summary Offsets, a Footer (no CRC) that points at
// them, and the closing magic.
std::vector<std::uint8_t> File(const SummaryBuilder& s) {
  std::vector<std::uint8_t> f(kMagic.begin(), kMagic.end());
  AppendHeader(f, Header{"", "hand"});
  const auto data = DataRecords();
  f.insert(f.end(), data.begin(), data.end());
  AppendDataEnd(f, DataEnd{});
  if (f.size() != s.start) throw std::logic_error("summary start");
  f.insert(f.end(), s.records.begin(), s.records.end());
  const std::uint64_t offsets_at = f.size();
  for (const SummaryOffset& so : s.offsets) AppendSummaryOffset(f, so);
  AppendFooter(f, Footer{s.start, s.offsets.empty() ? 0 : offsets_at, 0});
  f.insert(f.end(), kMagic.begin(), kMagic.end());
  return f;
}

// Overwrites the Footer's summary_start and summary_offset_start.
void SetFooter(std::vector<std::uint8_t>& f, std::uint64_t start, std::uint64_t offsets) {
  StoreU64(f.data() + f.size() - kFileTailSize + kRecordPrefixSize, start);
  StoreU64(f.data() + f.size() - kFileTailSize + kRecordPrefixSize + 8, offsets);
}

// Expects the summary to be refused for `why`, and the scan to find the
// data section's one message and statistics instead.
void ExpectScanned(McapReader& r, const std::string& why) {
  EXPECT_FALSE(r.has_summary());
  EXPECT_EQ(r.summary_problem(), why);
  ScanStatus st;
  EXPECT_EQ(ReadAll(r, &st).size(), 1u);
  EXPECT_TRUE(st.complete()) << st.ToString();
  EXPECT_EQ(r.statistics(), DataStatistics());
  EXPECT_EQ(r.channels().at(1).topic, "t");
}

// Tests that the hand-made file is sound: its summary is used and Check()
// finds nothing.
TEST(SummaryTest, AHandMadeFileIsSound) {
  McapReader r = McapReader::FromBytes(File(SummaryBuilder::Sound()));
  EXPECT_TRUE(r.has_summary()) << r.summary_problem();
  EXPECT_EQ(r.statistics(), DataStatistics());
  EXPECT_EQ(r.Check(), std::vector<std::string>{});
}

// Tests the Footer's own problems: no summary (kept as a Footer), and
// offsets outside the file or the summary (the Footer is dropped).
TEST(SummaryTest, FooterOffsets) {
  const SummaryBuilder s = SummaryBuilder::Sound();
  auto f = File(s);
  const std::uint64_t footer_at = f.size() - kFileTailSize;
  SetFooter(f, 0, 0);
  {
    McapReader r = McapReader::FromBytes(f);
    ExpectScanned(r, "the file has no summary section");
    EXPECT_TRUE(r.footer().has_value());
    EXPECT_EQ(r.Check(), std::vector<std::string>{});
  }
  SetFooter(f, footer_at + 1, 0);
  {
    McapReader r = McapReader::FromBytes(f);
    ExpectScanned(
        r, "Footer.summary_start (" + std::to_string(footer_at + 1) + ") is outside the file");
    EXPECT_FALSE(r.footer().has_value());
  }
  SetFooter(f, kDataStart - 1, 0);
  {
    McapReader r = McapReader::FromBytes(f);
    ExpectScanned(r, "Footer.summary_start (28) is outside the file");
  }
  SetFooter(f, s.start, s.start - 1);
  {
    McapReader r = McapReader::FromBytes(f);
    ExpectScanned(r, "Footer.summary_offset_start (" + std::to_string(s.start - 1) +
                         ") is outside the summary");
    EXPECT_FALSE(r.footer().has_value());
  }
}

// Tests the options: a summary over max_summary_size, and use_summary false
// (the Footer is still read).
TEST(SummaryTest, ReaderOptions) {
  const auto f = File(SummaryBuilder::Sound());
  const std::uint64_t size = f.size() - kFileTailSize - SummaryBuilder{}.start;
  ReaderOptions small;
  small.max_summary_size = 10;
  McapReader r = McapReader::FromBytes(f, small);
  ExpectScanned(r,
                "the summary section (" + std::to_string(size) + " bytes) is over the limit of 10");
  ReaderOptions off;
  off.use_summary = false;
  McapReader r2 = McapReader::FromBytes(f, off);
  ExpectScanned(r2, "the summary is not used (ReaderOptions::use_summary is false)");
  EXPECT_TRUE(r2.footer().has_value());
}

// Tests each record the summary cannot hold, named with its offset.
TEST(SummaryTest, RecordsOutOfPlace) {
  {
    SummaryBuilder s = SummaryBuilder::Sound();
    const std::uint64_t at = s.start + s.records.size();
    s.Group(Opcode::kHeader, [](auto& o) { AppendHeader(o, Header{}); });
    McapReader r = McapReader::FromBytes(File(s));
    ExpectScanned(r, "Header record at offset " + std::to_string(at) + " in the summary");
  }
  {
    SummaryBuilder s = SummaryBuilder::Sound();
    const std::uint64_t at = s.start + s.records.size();
    ChunkIndex ci;
    ci.chunk_start_offset = kDataStart;
    ci.chunk_length = s.start;  // runs past the data section
    s.Group(Opcode::kChunkIndex, [&](auto& o) { AppendChunkIndex(o, ci); });
    McapReader r = McapReader::FromBytes(File(s));
    ExpectScanned(r, "Chunk Index record at offset " + std::to_string(at) +
                         " points outside the data section");
  }
  {
    SummaryBuilder s = SummaryBuilder::Sound();
    auto f = File(s);
    // The Summary Offset section starts one group early: at the Statistics.
    const std::uint64_t stats_at = s.offsets.back().group_start;
    SetFooter(f, s.start, stats_at);
    McapReader r = McapReader::FromBytes(f);
    ExpectScanned(r, "Statistics record at offset " + std::to_string(stats_at) +
                         " in the Summary Offset section");
  }
}

// Tests summary records cut short, running past the Footer, or corrupt:
// named with their offset.
TEST(SummaryTest, RecordsCutShortOrCorrupt) {
  {
    SummaryBuilder s = SummaryBuilder::Sound();
    s.offsets.clear();
    const std::uint64_t at = s.start + s.records.size();
    s.records.insert(s.records.end(), {0x03, 1, 2});  // 3 bytes: less than a prefix
    McapReader r = McapReader::FromBytes(File(s));
    ExpectScanned(r, "summary record at offset " + std::to_string(at) + " is cut short");
  }
  {
    SummaryBuilder s = SummaryBuilder::Sound();
    s.offsets.clear();
    const std::uint64_t at = s.start + s.records.size();
    s.records.insert(s.records.end(), {0x03, 100, 0, 0, 0, 0, 0, 0, 0});
    McapReader r = McapReader::FromBytes(File(s));
    ExpectScanned(r, "Schema record at offset " + std::to_string(at) +
                         " in the summary runs past the Footer");
  }
  {
    SummaryBuilder s = SummaryBuilder::Sound();
    s.offsets.clear();
    const std::uint64_t at = s.start + s.records.size();
    s.records.insert(s.records.end(), {0x0B, 2, 0, 0, 0, 0, 0, 0, 0, 1, 2});  // 2 bytes of 8
    McapReader r = McapReader::FromBytes(File(s));
    EXPECT_FALSE(r.has_summary());
    EXPECT_EQ(
        r.summary_problem().rfind(
            "corrupt Statistics record at offset " + std::to_string(at) + " in the summary: ", 0),
        0u)
        << r.summary_problem();
  }
}

// Tests Check() on summaries that are valid but disagree with the data or
// are badly grouped.
TEST(SummaryTest, CheckComparesTheSummaryWithTheData) {
  {
    SummaryBuilder s;
    s.Group(Opcode::kSchema, [](auto& o) { AppendSchema(o, Schema{1, "S", "omgidl", {}}); });
    s.Group(Opcode::kChannel, [](auto& o) { AppendChannel(o, Channel{1, 1, "t", "cdr", {}}); });
    Statistics wrong = DataStatistics();
    wrong.message_count = 2;
    s.Group(Opcode::kStatistics, [&](auto& o) { AppendStatistics(o, wrong); });
    McapReader r = McapReader::FromBytes(File(s));
    EXPECT_TRUE(r.has_summary());
    EXPECT_EQ(r.Check(), std::vector<std::string>{
                             "summary statistics differ from the data: messages 2 vs 1, schemas "
                             "1 vs 1, channels 1 vs 1, attachments 0 vs 0, metadata 0 vs 0, "
                             "chunks 0 vs 0, times 10-10 vs 10-10, per-channel counts equal"});
  }
  {
    SummaryBuilder s;
    s.Group(Opcode::kSchema, [](auto& o) { AppendSchema(o, Schema{1, "S", "omgidl", {}}); });
    s.Group(Opcode::kChannel, [](auto& o) { AppendChannel(o, Channel{1, 1, "t", "cdr", {}}); });
    const std::uint64_t again = s.start + s.records.size();
    s.Group(Opcode::kSchema, [](auto& o) { AppendSchema(o, Schema{1, "S", "omgidl", {}}); });
    McapReader r = McapReader::FromBytes(File(s));
    EXPECT_TRUE(r.has_summary());
    EXPECT_EQ(r.Check(),
              (std::vector<std::string>{"the summary has no Statistics record",
                                        "Schema record at offset " + std::to_string(again) +
                                            ": summary records are not grouped by opcode",
                                        "summary has 2 groups but 3 Summary Offset records",
                                        "the Summary Offset for Schema does not match its group",
                                        "the Summary Offset for Schema does not match its group"}));
  }
}

// Tests Check() on a chunk whose times disagree with its messages and that
// has no message index (a file without a summary).
TEST(SummaryTest, CheckNamesAChunkThatDisagreesWithItsMessages) {
  std::vector<std::uint8_t> records;
  AppendChannel(records, Channel{1, 0, "t", "cdr", {}});
  AppendMessage(records, Message{1, 1, 10, 10, kPayload});
  AppendMessage(records, Message{1, 2, 20, 20, kPayload});
  std::vector<std::uint8_t> f(kMagic.begin(), kMagic.end());
  AppendHeader(f, Header{"", "hand"});
  AppendChunkPrefix(f, ChunkView{10, 30, records.size(), 0, "", {}}, records.size());
  f.insert(f.end(), records.begin(), records.end());
  AppendDataEnd(f, DataEnd{});
  AppendFooter(f, Footer{});
  f.insert(f.end(), kMagic.begin(), kMagic.end());
  McapReader r = McapReader::FromBytes(f);
  EXPECT_EQ(r.Check(),
            (std::vector<std::string>{
                "Chunk at offset 29: message_start_time/end_time 10/30 but its messages span 10/20",
                "Chunk at offset 29: no Message Index for channel 1"}));
  EXPECT_EQ(r.chunk_indexes().size(), 1u);
  EXPECT_EQ(r.statistics().message_count, 2u);
}

}  // namespace
}  // namespace iac::mcap
