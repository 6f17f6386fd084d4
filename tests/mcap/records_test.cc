#include "common/mcap/records.h"

#include <gtest/gtest.h>

#include <string>

#include "common/mcap/compression.h"
#include "common/mcap/crc32.h"

namespace iac::mcap {
namespace {

ByteSpan Str(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// The content of the single record in `rec`, after checking its prefix.
ByteSpan Content(const std::vector<std::uint8_t>& rec, Opcode op) {
  EXPECT_GE(rec.size(), kRecordPrefixSize);
  EXPECT_EQ(rec[0], static_cast<std::uint8_t>(op));
  EXPECT_EQ(LoadU64(rec.data() + 1), rec.size() - kRecordPrefixSize);
  return ByteSpan(rec).subspan(kRecordPrefixSize);
}

// Tests that the CRC is the zlib/ISO-HDLC CRC-32 the spec names, whether
// computed at once or piecewise.
TEST(Crc32Test, MatchesTheStandardCheckValue) {
  EXPECT_EQ(ComputeCrc32(Str("123456789")), 0xCBF43926u);
  EXPECT_EQ(ComputeCrc32({}), 0u);
  std::string text;
  for (int i = 0; i < 1000; ++i) text += static_cast<char>('a' + i % 26);
  Crc32 parts;
  for (std::size_t at = 0; at < text.size(); at += 37) parts.Update(Str(text.substr(at, 37)));
  EXPECT_EQ(parts.value(), ComputeCrc32(Str(text)));
}

// Tests that the records of the file's frame and of the data section
// outside chunks survive encoding and parsing unchanged.
TEST(RecordsTest, FrameAndDefinitionRecordsRoundTrip) {
  std::vector<std::uint8_t> b;
  AppendHeader(b, Header{"", "iac"});
  EXPECT_EQ(ParseHeader(Content(b, Opcode::kHeader)), (Header{"", "iac"}));

  b.clear();
  const Footer f{123, 456, 0xDEADBEEF};
  AppendFooter(b, f);
  EXPECT_EQ(b.size(), kRecordPrefixSize + kFooterContentSize);
  EXPECT_EQ(ParseFooter(Content(b, Opcode::kFooter)), f);

  b.clear();
  const Schema s{7, "iac::msg::Transition", "omgidl", {1, 2, 3}};
  AppendSchema(b, s);
  EXPECT_EQ(ParseSchema(Content(b, Opcode::kSchema)), s);

  b.clear();
  const Channel c{3, 7, "iac/transition", "cdr", {{"qos.reliability", "reliable"}, {"k", ""}}};
  AppendChannel(b, c);
  EXPECT_EQ(ParseChannel(Content(b, Opcode::kChannel)), c);

  b.clear();
  const std::vector<std::uint8_t> payload = {9, 8, 7, 6};
  AppendMessage(b, Message{3, 42, 1000, 999, payload});
  EXPECT_EQ(b.size(), MessageRecordSize(payload.size()));
  const Message m = ParseMessage(Content(b, Opcode::kMessage));
  EXPECT_EQ(m.channel_id, 3);
  EXPECT_EQ(m.sequence, 42u);
  EXPECT_EQ(m.log_time, 1000u);
  EXPECT_EQ(m.publish_time, 999u);
  EXPECT_EQ(std::vector<std::uint8_t>(m.data.begin(), m.data.end()), payload);

  b.clear();
  AppendDataEnd(b, DataEnd{0xCAFEF00D});
  EXPECT_EQ(ParseDataEnd(Content(b, Opcode::kDataEnd)), DataEnd{0xCAFEF00D});
}

// Tests that a chunk and the indexes of its messages survive encoding and
// parsing unchanged.
TEST(RecordsTest, ChunkAndIndexRecordsRoundTrip) {
  std::vector<std::uint8_t> b;
  const std::vector<std::uint8_t> payload = {9, 8, 7, 6};
  ChunkView cv{10, 20, 4, 0x1234, "zstd", {}};
  AppendChunkPrefix(b, cv, payload.size());
  b.insert(b.end(), payload.begin(), payload.end());
  const ChunkView cp = ParseChunk(Content(b, Opcode::kChunk));
  EXPECT_EQ(cp.message_start_time, 10u);
  EXPECT_EQ(cp.message_end_time, 20u);
  EXPECT_EQ(cp.uncompressed_size, 4u);
  EXPECT_EQ(cp.uncompressed_crc, 0x1234u);
  EXPECT_EQ(cp.compression, "zstd");
  EXPECT_EQ(std::vector<std::uint8_t>(cp.records.begin(), cp.records.end()), payload);

  b.clear();
  const MessageIndex mi{3, {{1, 0}, {2, 40}, {5, 90}}};
  AppendMessageIndex(b, mi);
  EXPECT_EQ(ParseMessageIndex(Content(b, Opcode::kMessageIndex)), mi);

  b.clear();
  const ChunkIndex ci{10, 20, 30, 40, {{1, 100}, {3, 200}}, 50, "zstd", 60, 70};
  AppendChunkIndex(b, ci);
  EXPECT_EQ(ParseChunkIndex(Content(b, Opcode::kChunkIndex)), ci);
}

// Tests that attachments, metadata and the summary's own records survive
// encoding and parsing unchanged.
TEST(RecordsTest, AttachmentMetadataAndSummaryRecordsRoundTrip) {
  std::vector<std::uint8_t> b;
  const Attachment a{5, 4, "config.json", "application/json", {'{', '}'}};
  AppendAttachment(b, a);
  std::uint32_t stored = 0, computed = 1;
  EXPECT_EQ(ParseAttachment(Content(b, Opcode::kAttachment), &stored, &computed), a);
  EXPECT_NE(stored, 0u);
  EXPECT_EQ(stored, computed);

  b.clear();
  const AttachmentIndex ai{1, 2, 3, 4, 5, "n", "text/plain"};
  AppendAttachmentIndex(b, ai);
  EXPECT_EQ(ParseAttachmentIndex(Content(b, Opcode::kAttachmentIndex)), ai);

  b.clear();
  const Statistics st{100, 2, 3, 1, 1, 4, 1000, 2000, {{1, 60}, {2, 40}, {3, 0}}};
  AppendStatistics(b, st);
  EXPECT_EQ(ParseStatistics(Content(b, Opcode::kStatistics)), st);

  b.clear();
  const Metadata md{"iac.run", {{"run_id", "r1"}}};
  AppendMetadata(b, md);
  EXPECT_EQ(ParseMetadata(Content(b, Opcode::kMetadata)), md);

  b.clear();
  const MetadataIndex mdi{11, 22, "iac.run"};
  AppendMetadataIndex(b, mdi);
  EXPECT_EQ(ParseMetadataIndex(Content(b, Opcode::kMetadataIndex)), mdi);

  b.clear();
  const SummaryOffset so{0x08, 1000, 2000};
  AppendSummaryOffset(b, so);
  EXPECT_EQ(ParseSummaryOffset(Content(b, Opcode::kSummaryOffset)), so);
}

// Tests that a record cut anywhere fails to parse with an error naming the
// field, and that extra trailing bytes (a newer writer's fields) are ignored.
TEST(RecordsTest, ShortContentIsAnErrorAndExtraBytesAreIgnored) {
  std::vector<std::uint8_t> b;
  const Channel c{3, 7, "iac/transition", "cdr", {{"qos.reliability", "reliable"}}};
  AppendChannel(b, c);
  const ByteSpan content = ByteSpan(b).subspan(kRecordPrefixSize);
  for (std::size_t n = 0; n < content.size(); ++n) {
    try {
      ParseChannel(content.first(n));
      ADD_FAILURE() << "parsed a channel cut to " << n << " bytes";
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find("field '"), std::string::npos) << e.what();
    }
  }
  std::vector<std::uint8_t> longer(content.begin(), content.end());
  longer.push_back(0xAB);
  longer.push_back(0xCD);
  EXPECT_EQ(ParseChannel(longer), c);
  // Lengths that claim more than the record holds (up to 4 GiB) fail cleanly.
  std::vector<std::uint8_t> absurd = {1, 0, 0, 0, 0xFF, 0xFF, 0xFF, 0xFF};
  EXPECT_THROW(ParseChannel(absurd), FormatError);
  std::vector<std::uint8_t> footer(kFooterContentSize + 1, 0);
  EXPECT_THROW(ParseFooter(footer), FormatError);
}

// Tests that zstd chunks decompress to their bytes and that a size that
// disagrees with the frame, or a damaged frame, is reported, not trusted.
TEST(CompressionTest, ZstdRoundTripAndBadInput) {
  std::vector<std::uint8_t> in(10000);
  for (std::size_t i = 0; i < in.size(); ++i) in[i] = static_cast<std::uint8_t>(i % 13);
  ZstdCompressor c(1);
  std::vector<std::uint8_t> z;
  c.Compress(in, z);
  EXPECT_LT(z.size(), in.size());
  ZstdDecompressor d;
  std::vector<std::uint8_t> out;
  d.Decompress(z, in.size(), out);
  EXPECT_EQ(out, in);
  EXPECT_THROW(d.Decompress(z, in.size() + 1, out), FormatError);
  EXPECT_THROW(d.Decompress(z, std::uint64_t{1} << 40, out), FormatError);
  EXPECT_THROW(d.Decompress(ByteSpan(z).first(z.size() / 2), in.size(), out), FormatError);
  std::vector<std::uint8_t> junk(100, 0x42);
  EXPECT_THROW(d.Decompress(junk, 100, out), FormatError);
  d.Decompress({}, 0, out);
  EXPECT_TRUE(out.empty());
}

}  // namespace
}  // namespace iac::mcap
