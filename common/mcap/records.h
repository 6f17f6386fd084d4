// MCAP records (https://mcap.dev/spec, major version 0): their types, the
// byte encoding of each one and its bounds-checked parsing. The writer and
// the reader are built on these; tests use them to craft files by hand.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace iac::mcap {

using ByteSpan = std::span<const std::uint8_t>;
// Nanoseconds since an epoch the file's user knows (we use the Unix epoch).
using Timestamp = std::uint64_t;
using KeyValueMap = std::map<std::string, std::string>;

// "\x89MCAP0\r\n": at the start and at the end of every file.
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
// Opcode (1 byte) and content length (uint64) before every record's content.
inline constexpr std::uint64_t kRecordPrefixSize = 9;
// Footer content: summary_start, summary_offset_start, summary_crc.
inline constexpr std::uint64_t kFooterContentSize = 20;
// Footer record plus the closing magic: the fixed-size tail of a finished file.
inline constexpr std::uint64_t kFileTailSize =
    kRecordPrefixSize + kFooterContentSize + kMagic.size();

enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// "Chunk", "Message Index", ...; "opcode 0x42" for opcodes the spec does not define.
std::string OpcodeName(std::uint8_t opcode);
inline std::string OpcodeName(Opcode op) { return OpcodeName(static_cast<std::uint8_t>(op)); }
// True for 0x01..0x0F.
bool IsKnownOpcode(std::uint8_t opcode);

// Every error about MCAP bytes or files: what went wrong and, where known,
// the byte offset and the record.
class McapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A field that does not fit in the bytes it was parsed from (internal to a
// record; the reader adds the record and its offset to the message).
class FormatError : public McapError {
 public:
  using McapError::McapError;
};

struct Header {
  std::string profile;
  std::string library;
  bool operator==(const Header&) const = default;
};

struct Footer {
  std::uint64_t summary_start = 0;         // 0: no summary section
  std::uint64_t summary_offset_start = 0;  // 0: no Summary Offset records
  std::uint32_t summary_crc = 0;           // 0: not available
  bool operator==(const Footer&) const = default;
};

struct Schema {
  std::uint16_t id = 0;  // never 0
  std::string name;
  std::string encoding;  // we write "omgidl"
  std::vector<std::uint8_t> data;
  bool operator==(const Schema&) const = default;
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  // 0: no schema
  std::string topic;
  std::string message_encoding;  // we write "cdr"
  KeyValueMap metadata;
  bool operator==(const Channel&) const = default;
};

// A message; `data` is a view (into the caller's bytes when writing, into
// the reader's buffer when reading).
struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  Timestamp log_time = 0;
  Timestamp publish_time = 0;
  ByteSpan data;
};

// A Chunk record's fields; `records` is a view of the (maybe compressed) bytes.
struct ChunkView {
  Timestamp message_start_time = 0;
  Timestamp message_end_time = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;  // 0: not available
  std::string compression;             // "" or "zstd"
  ByteSpan records;
};

struct MessageIndex {
  std::uint16_t channel_id = 0;
  // (log_time, offset of the Message record in the uncompressed chunk data)
  std::vector<std::pair<Timestamp, std::uint64_t>> records;
  bool operator==(const MessageIndex&) const = default;
};

struct ChunkIndex {
  Timestamp message_start_time = 0;
  Timestamp message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;
  std::uint64_t chunk_length = 0;  // whole record, opcode and length included
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
  bool operator==(const ChunkIndex&) const = default;
};

struct Attachment {
  Timestamp log_time = 0;
  Timestamp create_time = 0;
  std::string name;
  std::string media_type;
  std::vector<std::uint8_t> data;
  bool operator==(const Attachment&) const = default;
};

struct AttachmentIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  Timestamp log_time = 0;
  Timestamp create_time = 0;
  std::uint64_t data_size = 0;
  std::string name;
  std::string media_type;
  bool operator==(const AttachmentIndex&) const = default;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  Timestamp message_start_time = 0;  // 0 when there are no messages
  Timestamp message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
  bool operator==(const Statistics&) const = default;

  // Counts one message logged at `log_time` on `channel_id`: the total, the
  // channel's count and the time span.
  void CountMessage(std::uint16_t channel_id, Timestamp log_time);
};

struct Metadata {
  std::string name;
  KeyValueMap metadata;
  bool operator==(const Metadata&) const = default;
};

struct MetadataIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::string name;
  bool operator==(const MetadataIndex&) const = default;
};

struct SummaryOffset {
  std::uint8_t group_opcode = 0;
  std::uint64_t group_start = 0;
  std::uint64_t group_length = 0;
  bool operator==(const SummaryOffset&) const = default;
};

struct DataEnd {
  std::uint32_t data_section_crc = 0;  // 0: not available
  bool operator==(const DataEnd&) const = default;
};

// ---- Encoding: each function appends one whole record (opcode, length,
// content) to `out`. Strings, maps and arrays longer than 4 GiB throw.
void AppendHeader(std::vector<std::uint8_t>& out, const Header& r);
void AppendFooter(std::vector<std::uint8_t>& out, const Footer& r);
void AppendSchema(std::vector<std::uint8_t>& out, const Schema& r);
void AppendChannel(std::vector<std::uint8_t>& out, const Channel& r);
void AppendMessage(std::vector<std::uint8_t>& out, const Message& r);
// Only the record's prefix and fields before `records`: the caller appends
// the `records` bytes (chunk.records is ignored; its size is taken from
// `records_size`). This lets a writer stream a large chunk without a copy.
void AppendChunkPrefix(std::vector<std::uint8_t>& out, const ChunkView& r,
                       std::uint64_t records_size);
void AppendMessageIndex(std::vector<std::uint8_t>& out, const MessageIndex& r);
void AppendChunkIndex(std::vector<std::uint8_t>& out, const ChunkIndex& r);
// The CRC is computed over the content fields before it when `with_crc`.
void AppendAttachment(std::vector<std::uint8_t>& out, const Attachment& r, bool with_crc = true);
void AppendAttachmentIndex(std::vector<std::uint8_t>& out, const AttachmentIndex& r);
void AppendStatistics(std::vector<std::uint8_t>& out, const Statistics& r);
void AppendMetadata(std::vector<std::uint8_t>& out, const Metadata& r);
void AppendMetadataIndex(std::vector<std::uint8_t>& out, const MetadataIndex& r);
void AppendSummaryOffset(std::vector<std::uint8_t>& out, const SummaryOffset& r);
void AppendDataEnd(std::vector<std::uint8_t>& out, const DataEnd& r);

// Size of a Message record (prefix included) with `data_size` bytes of data.
constexpr std::uint64_t MessageRecordSize(std::uint64_t data_size) {
  return kRecordPrefixSize + 2 + 4 + 8 + 8 + data_size;
}

// ---- Parsing: each function takes a record's content (after opcode and
// length) and throws FormatError naming the field that does not fit. Extra
// bytes after the known fields are ignored (the spec lets records grow),
// except for Footer, whose size is fixed, and Message, whose data is the rest.
Header ParseHeader(ByteSpan content);
Footer ParseFooter(ByteSpan content);
Schema ParseSchema(ByteSpan content);
Channel ParseChannel(ByteSpan content);
Message ParseMessage(ByteSpan content);  // data views into `content`
ChunkView ParseChunk(ByteSpan content);  // records views into `content`
MessageIndex ParseMessageIndex(ByteSpan content);
ChunkIndex ParseChunkIndex(ByteSpan content);
// Stores in `stored_crc` the record's CRC field and in `computed_crc` the CRC
// of the fields before it (both when not null).
Attachment ParseAttachment(ByteSpan content, std::uint32_t* stored_crc = nullptr,
                           std::uint32_t* computed_crc = nullptr);
AttachmentIndex ParseAttachmentIndex(ByteSpan content);
Statistics ParseStatistics(ByteSpan content);
Metadata ParseMetadata(ByteSpan content);
MetadataIndex ParseMetadataIndex(ByteSpan content);
SummaryOffset ParseSummaryOffset(ByteSpan content);
DataEnd ParseDataEnd(ByteSpan content);

// Little-endian helpers shared by the writer and the reader.
inline std::uint64_t LoadU64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
inline void StoreU64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

}  // namespace iac::mcap
