// The pieces of McapReader::Check, each on hand-built values.
#include "common/mcap/check.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace iac::mcap::check {
namespace {

// A chunk at offset 100, 50 bytes long, with messages of channel 1 at
// times 10 (record at byte 0) and 30 (byte 40) and of channel 2 at time 20
// (byte 20), and the message indexes that match them, ending at 180.
ChunkFound SoundChunk() {
  ChunkFound c;
  c.index.chunk_start_offset = 100;
  c.index.chunk_length = 50;
  c.index.message_start_time = 10;
  c.index.message_end_time = 30;
  c.messages[1] = {{10, 0}, {30, 40}};
  c.messages[2] = {{20, 20}};
  c.indexes[1] = MessageIndex{1, {{30, 40}, {10, 0}}};  // order does not matter
  c.indexes[2] = MessageIndex{2, {{20, 20}}};
  c.index_end = 180;
  return c;
}

// Tests that a sound chunk has no problem and that its index gets the length
// of the message indexes after it (180 - (100 + 50)).
TEST(CheckChunkTest, ASoundChunkGivesItsIndex) {
  Problems p;
  const ChunkIndex ci = CheckChunk(SoundChunk(), p);
  EXPECT_TRUE(p.empty()) << ::testing::PrintToString(p);
  EXPECT_EQ(ci.message_index_length, 30u);
  EXPECT_EQ(ci.chunk_start_offset, 100u);
  ChunkFound none = SoundChunk();
  none.index_end = 0;
  EXPECT_EQ(CheckChunk(none, p).message_index_length, 0u);
}

// Tests that times that disagree with the messages are named with both spans.
TEST(CheckChunkTest, TimesAgainstTheMessages) {
  ChunkFound c = SoundChunk();
  c.index.message_end_time = 31;
  Problems p;
  CheckChunk(c, p);
  EXPECT_EQ(p, Problems{"Chunk at offset 100: message_start_time/end_time 10/31 but its messages "
                        "span 10/30"});
  // A chunk without messages spans 0/0.
  ChunkFound empty;
  empty.index.chunk_start_offset = 7;
  empty.index.message_start_time = 5;
  p.clear();
  CheckChunk(empty, p);
  EXPECT_EQ(p, Problems{"Chunk at offset 7: message_start_time/end_time 5/0 but its messages "
                        "span 0/0"});
}

// Tests that a missing, a wrong and a superfluous message index are each named.
TEST(CheckChunkTest, MessageIndexesAgainstTheMessages) {
  ChunkFound c = SoundChunk();
  c.indexes.erase(2);
  c.indexes[1].records[0].second = 41;
  c.indexes[3] = MessageIndex{3, {}};
  Problems p;
  CheckChunk(c, p);
  EXPECT_EQ(p, (Problems{"Chunk at offset 100: the Message Index of channel 1 does not match its "
                         "messages",
                         "Chunk at offset 100: no Message Index for channel 2",
                         "Chunk at offset 100: Message Index for channel 3, which has no message "
                         "in it"}));
}

// Tests the data-section CRC against the standard check value of
// "123456789" (0xcbf43926), a wrong one, and 0 (not available).
TEST(CheckDataSectionCrcTest, RecomputesTheCrcOfTheBytesBeforeDataEnd) {
  const std::string text = "123456789tail";
  MemorySource src(std::vector<std::uint8_t>(text.begin(), text.end()));
  Problems p;
  CheckDataSectionCrc(src, 9, 0xcbf43926u, p);
  EXPECT_TRUE(p.empty()) << ::testing::PrintToString(p);
  CheckDataSectionCrc(src, 9, 0, p);
  EXPECT_TRUE(p.empty());
  CheckDataSectionCrc(src, 9, 0x12345678u, p);
  EXPECT_EQ(p, Problems{"data section CRC mismatch (Data End says 0x12345678, computed "
                        "0xcbf43926)"});
}

Statistics SomeStatistics() {
  Statistics s;
  s.message_count = 3;
  s.schema_count = 1;
  s.channel_count = 2;
  s.chunk_count = 1;
  s.message_start_time = 10;
  s.message_end_time = 30;
  s.channel_message_counts = {{1, 2}, {2, 1}};
  return s;
}

// Tests that the statistics sentence gives every count of both sides.
TEST(CheckSummaryTest, DescribesHowStatisticsDiffer) {
  Statistics data = SomeStatistics();
  Statistics summary = data;
  summary.message_count = 4;
  summary.metadata_count = 1;
  summary.channel_message_counts[2] = 2;
  EXPECT_EQ(DescribeStatisticsDifference(summary, data),
            "summary statistics differ from the data: messages 4 vs 3, schemas 1 vs 1, channels 2 "
            "vs 2, attachments 0 vs 0, metadata 1 vs 0, chunks 1 vs 1, times 10-30 vs 10-30, "
            "per-channel counts differ");
  summary.channel_message_counts = data.channel_message_counts;
  EXPECT_NE(DescribeStatisticsDifference(summary, data).find("per-channel counts equal"),
            std::string::npos);
}

Contents SomeContents() {
  Contents c;
  c.schemas[1] = Schema{1, "S", "omgidl", {}};
  c.channels[1] = Channel{1, 1, "a", "cdr", {}};
  c.channels[2] = Channel{2, 0, "b", "cdr", {}};
  c.statistics = SomeStatistics();
  ChunkIndex ci;
  ci.chunk_start_offset = 100;
  ci.chunk_length = 50;
  c.chunk_indexes = {ci};
  c.attachment_indexes = {AttachmentIndex{200, 40, 1, 1, 3, "a.json", "application/json"}};
  c.metadata_indexes = {MetadataIndex{240, 30, "iac.run"}};
  return c;
}

// Tests that equal contents have no problem and that each kind of
// difference is named, in order.
TEST(CheckSummaryTest, ContentsAgainstTheDataSection) {
  const Contents data = SomeContents();
  Problems p;
  CheckSummaryContents(data, data, p);
  EXPECT_TRUE(p.empty()) << ::testing::PrintToString(p);

  Contents summary = data;
  summary.statistics.reset();
  summary.schemas[1].name = "T";
  summary.channels.erase(2);
  summary.chunk_indexes[0].compressed_size = 1;
  summary.attachment_indexes.clear();
  summary.metadata_indexes[0].name = "other";
  CheckSummaryContents(summary, data, p);
  EXPECT_EQ(p, (Problems{"the summary has no Statistics record",
                         "summary schemas differ from the data section's",
                         "summary channels differ from the data section's",
                         "Chunk Index 0 does not match the chunk at offset 100",
                         "attachment indexes do not match the attachments",
                         "metadata indexes do not match the metadata records"}));

  p.clear();
  summary = data;
  summary.statistics->chunk_count = 2;
  summary.chunk_indexes.push_back(summary.chunk_indexes[0]);
  CheckSummaryContents(summary, data, p);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].rfind("summary statistics differ from the data: ", 0), 0u) << p[0];
  EXPECT_EQ(p[1], "summary has 2 chunk indexes for 1 chunks");
}

constexpr auto kSchema = static_cast<std::uint8_t>(Opcode::kSchema);
constexpr auto kChannel = static_cast<std::uint8_t>(Opcode::kChannel);
constexpr auto kOffset = static_cast<std::uint8_t>(Opcode::kSummaryOffset);

// Tests grouping and offsets: two schemas (1000..1040) and a channel
// (1040..1070), with the Summary Offsets that describe them; then with the
// groups out of order, a missing offset and a wrong one.
TEST(CheckSummaryTest, GroupsAndTheirOffsets) {
  const std::vector<RecordRef> records = {{kSchema, 1000, 20},
                                          {kSchema, 1020, 20},
                                          {kChannel, 1040, 30},
                                          {kOffset, 1070, 26},
                                          {kOffset, 1096, 26}};
  const std::vector<SummaryOffset> offsets = {{kSchema, 1000, 40}, {kChannel, 1040, 30}};
  Problems p;
  CheckSummaryGroups(records, offsets, p);
  EXPECT_TRUE(p.empty()) << ::testing::PrintToString(p);

  const std::vector<RecordRef> mixed = {
      {kSchema, 1000, 20}, {kChannel, 1020, 30}, {kSchema, 1050, 20}};
  CheckSummaryGroups(mixed, {{kSchema, 1000, 20}, {kChannel, 1020, 30}, {kSchema, 1050, 20}}, p);
  EXPECT_EQ(p, (Problems{"Schema record at offset 1050: summary records are not grouped by opcode",
                         "summary has 2 groups but 3 Summary Offset records",
                         "the Summary Offset for Schema does not match its group",
                         "the Summary Offset for Schema does not match its group"}));

  p.clear();
  CheckSummaryGroups(records, {{kSchema, 1000, 20}}, p);
  EXPECT_EQ(p, (Problems{"summary has 2 groups but 1 Summary Offset records",
                         "the Summary Offset for Schema does not match its group"}));
}

}  // namespace
}  // namespace iac::mcap::check
