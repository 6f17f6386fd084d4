#include "common/mcap/records.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "common/mcap/crc32.h"

namespace iac::mcap {
namespace {

// ---- encoding

class Out {
 public:
  // Starts a record: opcode and a length patched by the destructor.
  Out(std::vector<std::uint8_t>& buf, Opcode op) : buf_(buf) {
    buf_.push_back(static_cast<std::uint8_t>(op));
    length_at_ = buf_.size();
    U64(0);
    content_at_ = buf_.size();
  }
  ~Out() { StoreU64(buf_.data() + length_at_, buf_.size() - content_at_); }
  Out(const Out&) = delete;
  Out& operator=(const Out&) = delete;

  void U8(std::uint8_t v) { buf_.push_back(v); }
  void U16(std::uint16_t v) { Le(v, 2); }
  void U32(std::uint32_t v) { Le(v, 4); }
  void U64(std::uint64_t v) { Le(v, 8); }
  void Raw(ByteSpan b) { buf_.insert(buf_.end(), b.begin(), b.end()); }
  void Str(std::string_view s) {
    U32(Len32(s.size(), "string"));
    buf_.insert(buf_.end(), s.begin(), s.end());
  }
  void Bytes32(ByteSpan b) {
    U32(Len32(b.size(), "byte array"));
    Raw(b);
  }
  void Bytes64(ByteSpan b) {
    U64(b.size());
    Raw(b);
  }
  void StringMap(const KeyValueMap& m) {
    const std::size_t at = BeginLength();
    for (const auto& [k, v] : m) {
      Str(k);
      Str(v);
    }
    EndLength(at);
  }
  void U16U64Map(const std::map<std::uint16_t, std::uint64_t>& m) {
    const std::size_t at = BeginLength();
    for (const auto& [k, v] : m) {
      U16(k);
      U64(v);
    }
    EndLength(at);
  }
  std::size_t content_at() const { return content_at_; }
  std::vector<std::uint8_t>& buf() { return buf_; }

 private:
  static std::uint32_t Len32(std::size_t n, const char* what) {
    if (n > std::numeric_limits<std::uint32_t>::max()) {
      throw McapError(std::string("MCAP: ") + what + " longer than 4 GiB cannot be encoded");
    }
    return static_cast<std::uint32_t>(n);
  }
  void Le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) buf_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::size_t BeginLength() {
    const std::size_t at = buf_.size();
    U32(0);
    return at;
  }
  void EndLength(std::size_t at) {
    const std::uint32_t n = Len32(buf_.size() - at - 4, "map");
    for (int i = 0; i < 4; ++i)
      buf_[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(n >> (8 * i));
  }

  std::vector<std::uint8_t>& buf_;
  std::size_t length_at_ = 0;
  std::size_t content_at_ = 0;
};

// ---- parsing

class In {
 public:
  explicit In(ByteSpan b) : b_(b) {}

  std::uint8_t U8(const char* field) { return Take(1, field)[0]; }
  std::uint16_t U16(const char* field) { return static_cast<std::uint16_t>(Le(Take(2, field), 2)); }
  std::uint32_t U32(const char* field) { return static_cast<std::uint32_t>(Le(Take(4, field), 4)); }
  std::uint64_t U64(const char* field) { return Le(Take(8, field), 8); }
  std::string Str(const char* field) {
    const std::uint32_t n = U32(field);
    const ByteSpan s = Take(n, field);
    return std::string(reinterpret_cast<const char*>(s.data()), s.size());
  }
  ByteSpan Bytes32(const char* field) { return Take(U32(field), field); }
  ByteSpan Bytes64(const char* field) { return Take(U64(field), field); }
  ByteSpan Rest() {
    ByteSpan r = b_.subspan(pos_);
    pos_ = b_.size();
    return r;
  }
  KeyValueMap StringMap(const char* field) {
    In m(Bytes32(field));
    KeyValueMap out;
    while (!m.done()) {
      std::string k = m.Str(field);
      std::string v = m.Str(field);
      out.insert_or_assign(std::move(k), std::move(v));
    }
    return out;
  }
  std::map<std::uint16_t, std::uint64_t> U16U64Map(const char* field) {
    In m(Bytes32(field));
    std::map<std::uint16_t, std::uint64_t> out;
    while (!m.done()) {
      const std::uint16_t k = m.U16(field);
      out.insert_or_assign(k, m.U64(field));
    }
    return out;
  }
  bool done() const { return pos_ == b_.size(); }
  std::size_t pos() const { return pos_; }

 private:
  ByteSpan Take(std::uint64_t n, const char* field) {
    const std::size_t left = b_.size() - pos_;
    if (n > left) {
      throw FormatError("field '" + std::string(field) + "' needs " + std::to_string(n) +
                        " bytes but only " + std::to_string(left) + " remain in the record");
    }
    ByteSpan s = b_.subspan(pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return s;
  }
  static std::uint64_t Le(ByteSpan s, int n) {
    std::uint64_t v = 0;
    for (int i = n - 1; i >= 0; --i) v = (v << 8) | s[static_cast<std::size_t>(i)];
    return v;
  }

  ByteSpan b_;
  std::size_t pos_ = 0;
};

}  // namespace

std::string OpcodeName(std::uint8_t opcode) {
  switch (opcode) {
    case 0x01:
      return "Header";
    case 0x02:
      return "Footer";
    case 0x03:
      return "Schema";
    case 0x04:
      return "Channel";
    case 0x05:
      return "Message";
    case 0x06:
      return "Chunk";
    case 0x07:
      return "Message Index";
    case 0x08:
      return "Chunk Index";
    case 0x09:
      return "Attachment";
    case 0x0A:
      return "Attachment Index";
    case 0x0B:
      return "Statistics";
    case 0x0C:
      return "Metadata";
    case 0x0D:
      return "Metadata Index";
    case 0x0E:
      return "Summary Offset";
    case 0x0F:
      return "Data End";
    default: {
      static constexpr char kHex[] = "0123456789abcdef";
      std::string s = "opcode 0x";
      s += kHex[opcode >> 4];
      s += kHex[opcode & 0xF];
      return s;
    }
  }
}

bool IsKnownOpcode(std::uint8_t opcode) { return opcode >= 0x01 && opcode <= 0x0F; }

void AppendHeader(std::vector<std::uint8_t>& out, const Header& r) {
  Out o(out, Opcode::kHeader);
  o.Str(r.profile);
  o.Str(r.library);
}

void AppendFooter(std::vector<std::uint8_t>& out, const Footer& r) {
  Out o(out, Opcode::kFooter);
  o.U64(r.summary_start);
  o.U64(r.summary_offset_start);
  o.U32(r.summary_crc);
}

void AppendSchema(std::vector<std::uint8_t>& out, const Schema& r) {
  Out o(out, Opcode::kSchema);
  o.U16(r.id);
  o.Str(r.name);
  o.Str(r.encoding);
  o.Bytes32(r.data);
}

void AppendChannel(std::vector<std::uint8_t>& out, const Channel& r) {
  Out o(out, Opcode::kChannel);
  o.U16(r.id);
  o.U16(r.schema_id);
  o.Str(r.topic);
  o.Str(r.message_encoding);
  o.StringMap(r.metadata);
}

void AppendMessage(std::vector<std::uint8_t>& out, const Message& r) {
  // The hot path of a recorder: one resize and fixed stores.
  const std::size_t at = out.size();
  const std::size_t total = static_cast<std::size_t>(MessageRecordSize(r.data.size()));
  out.resize(at + total);
  std::uint8_t* p = out.data() + at;
  p[0] = static_cast<std::uint8_t>(Opcode::kMessage);
  StoreU64(p + 1, total - kRecordPrefixSize);
  p[9] = static_cast<std::uint8_t>(r.channel_id);
  p[10] = static_cast<std::uint8_t>(r.channel_id >> 8);
  for (int i = 0; i < 4; ++i) p[11 + i] = static_cast<std::uint8_t>(r.sequence >> (8 * i));
  StoreU64(p + 15, r.log_time);
  StoreU64(p + 23, r.publish_time);
  if (!r.data.empty()) std::memcpy(p + 31, r.data.data(), r.data.size());
}

void AppendChunkPrefix(std::vector<std::uint8_t>& out, const ChunkView& r,
                       std::uint64_t records_size) {
  const std::size_t start = out.size();
  {
    Out o(out, Opcode::kChunk);
    o.U64(r.message_start_time);
    o.U64(r.message_end_time);
    o.U64(r.uncompressed_size);
    o.U32(r.uncompressed_crc);
    o.Str(r.compression);
    o.U64(records_size);
  }
  // The record's length covers the records that the caller appends next.
  const std::uint64_t content = out.size() - start - kRecordPrefixSize + records_size;
  StoreU64(out.data() + start + 1, content);
}

void AppendMessageIndex(std::vector<std::uint8_t>& out, const MessageIndex& r) {
  Out o(out, Opcode::kMessageIndex);
  o.U16(r.channel_id);
  const std::uint64_t bytes = r.records.size() * 16;
  if (bytes > std::numeric_limits<std::uint32_t>::max()) {
    throw McapError("MCAP: message index longer than 4 GiB cannot be encoded");
  }
  o.U32(static_cast<std::uint32_t>(bytes));
  for (const auto& [t, off] : r.records) {
    o.U64(t);
    o.U64(off);
  }
}

void AppendChunkIndex(std::vector<std::uint8_t>& out, const ChunkIndex& r) {
  Out o(out, Opcode::kChunkIndex);
  o.U64(r.message_start_time);
  o.U64(r.message_end_time);
  o.U64(r.chunk_start_offset);
  o.U64(r.chunk_length);
  o.U16U64Map(r.message_index_offsets);
  o.U64(r.message_index_length);
  o.Str(r.compression);
  o.U64(r.compressed_size);
  o.U64(r.uncompressed_size);
}

void AppendAttachment(std::vector<std::uint8_t>& out, const Attachment& r, bool with_crc) {
  Out o(out, Opcode::kAttachment);
  o.U64(r.log_time);
  o.U64(r.create_time);
  o.Str(r.name);
  o.Str(r.media_type);
  o.Bytes64(r.data);
  std::uint32_t crc = 0;
  if (with_crc) {
    crc = ComputeCrc32(ByteSpan(o.buf()).subspan(o.content_at()));
  }
  o.U32(crc);
}

void AppendAttachmentIndex(std::vector<std::uint8_t>& out, const AttachmentIndex& r) {
  Out o(out, Opcode::kAttachmentIndex);
  o.U64(r.offset);
  o.U64(r.length);
  o.U64(r.log_time);
  o.U64(r.create_time);
  o.U64(r.data_size);
  o.Str(r.name);
  o.Str(r.media_type);
}

void AppendStatistics(std::vector<std::uint8_t>& out, const Statistics& r) {
  Out o(out, Opcode::kStatistics);
  o.U64(r.message_count);
  o.U16(r.schema_count);
  o.U32(r.channel_count);
  o.U32(r.attachment_count);
  o.U32(r.metadata_count);
  o.U32(r.chunk_count);
  o.U64(r.message_start_time);
  o.U64(r.message_end_time);
  o.U16U64Map(r.channel_message_counts);
}

void AppendMetadata(std::vector<std::uint8_t>& out, const Metadata& r) {
  Out o(out, Opcode::kMetadata);
  o.Str(r.name);
  o.StringMap(r.metadata);
}

void AppendMetadataIndex(std::vector<std::uint8_t>& out, const MetadataIndex& r) {
  Out o(out, Opcode::kMetadataIndex);
  o.U64(r.offset);
  o.U64(r.length);
  o.Str(r.name);
}

void AppendSummaryOffset(std::vector<std::uint8_t>& out, const SummaryOffset& r) {
  Out o(out, Opcode::kSummaryOffset);
  o.U8(r.group_opcode);
  o.U64(r.group_start);
  o.U64(r.group_length);
}

void AppendDataEnd(std::vector<std::uint8_t>& out, const DataEnd& r) {
  Out o(out, Opcode::kDataEnd);
  o.U32(r.data_section_crc);
}

Header ParseHeader(ByteSpan content) {
  In in(content);
  Header r;
  r.profile = in.Str("profile");
  r.library = in.Str("library");
  return r;
}

Footer ParseFooter(ByteSpan content) {
  if (content.size() != kFooterContentSize) {
    throw FormatError("a Footer has " + std::to_string(kFooterContentSize) +
                      " bytes of content, not " + std::to_string(content.size()));
  }
  In in(content);
  Footer r;
  r.summary_start = in.U64("summary_start");
  r.summary_offset_start = in.U64("summary_offset_start");
  r.summary_crc = in.U32("summary_crc");
  return r;
}

Schema ParseSchema(ByteSpan content) {
  In in(content);
  Schema r;
  r.id = in.U16("id");
  r.name = in.Str("name");
  r.encoding = in.Str("encoding");
  const ByteSpan d = in.Bytes32("data");
  r.data.assign(d.begin(), d.end());
  return r;
}

Channel ParseChannel(ByteSpan content) {
  In in(content);
  Channel r;
  r.id = in.U16("id");
  r.schema_id = in.U16("schema_id");
  r.topic = in.Str("topic");
  r.message_encoding = in.Str("message_encoding");
  r.metadata = in.StringMap("metadata");
  return r;
}

Message ParseMessage(ByteSpan content) {
  In in(content);
  Message r;
  r.channel_id = in.U16("channel_id");
  r.sequence = in.U32("sequence");
  r.log_time = in.U64("log_time");
  r.publish_time = in.U64("publish_time");
  r.data = in.Rest();
  return r;
}

ChunkView ParseChunk(ByteSpan content) {
  In in(content);
  ChunkView r;
  r.message_start_time = in.U64("message_start_time");
  r.message_end_time = in.U64("message_end_time");
  r.uncompressed_size = in.U64("uncompressed_size");
  r.uncompressed_crc = in.U32("uncompressed_crc");
  r.compression = in.Str("compression");
  r.records = in.Bytes64("records");
  return r;
}

MessageIndex ParseMessageIndex(ByteSpan content) {
  In in(content);
  MessageIndex r;
  r.channel_id = in.U16("channel_id");
  const ByteSpan entries = in.Bytes32("records");
  if (entries.size() % 16 != 0) {
    throw FormatError("field 'records' of " + std::to_string(entries.size()) +
                      " bytes is not a whole number of (log_time, offset) pairs");
  }
  In e(entries);
  r.records.reserve(entries.size() / 16);
  while (!e.done()) {
    const Timestamp t = e.U64("records");
    r.records.emplace_back(t, e.U64("records"));
  }
  return r;
}

ChunkIndex ParseChunkIndex(ByteSpan content) {
  In in(content);
  ChunkIndex r;
  r.message_start_time = in.U64("message_start_time");
  r.message_end_time = in.U64("message_end_time");
  r.chunk_start_offset = in.U64("chunk_start_offset");
  r.chunk_length = in.U64("chunk_length");
  r.message_index_offsets = in.U16U64Map("message_index_offsets");
  r.message_index_length = in.U64("message_index_length");
  r.compression = in.Str("compression");
  r.compressed_size = in.U64("compressed_size");
  r.uncompressed_size = in.U64("uncompressed_size");
  return r;
}

Attachment ParseAttachment(ByteSpan content, std::uint32_t* stored_crc,
                           std::uint32_t* computed_crc) {
  In in(content);
  Attachment r;
  r.log_time = in.U64("log_time");
  r.create_time = in.U64("create_time");
  r.name = in.Str("name");
  r.media_type = in.Str("media_type");
  const ByteSpan d = in.Bytes64("data");
  const std::size_t crc_at = in.pos();
  const std::uint32_t crc = in.U32("crc");
  r.data.assign(d.begin(), d.end());
  if (stored_crc != nullptr) *stored_crc = crc;
  if (computed_crc != nullptr) *computed_crc = ComputeCrc32(content.first(crc_at));
  return r;
}

AttachmentIndex ParseAttachmentIndex(ByteSpan content) {
  In in(content);
  AttachmentIndex r;
  r.offset = in.U64("offset");
  r.length = in.U64("length");
  r.log_time = in.U64("log_time");
  r.create_time = in.U64("create_time");
  r.data_size = in.U64("data_size");
  r.name = in.Str("name");
  r.media_type = in.Str("media_type");
  return r;
}

Statistics ParseStatistics(ByteSpan content) {
  In in(content);
  Statistics r;
  r.message_count = in.U64("message_count");
  r.schema_count = in.U16("schema_count");
  r.channel_count = in.U32("channel_count");
  r.attachment_count = in.U32("attachment_count");
  r.metadata_count = in.U32("metadata_count");
  r.chunk_count = in.U32("chunk_count");
  r.message_start_time = in.U64("message_start_time");
  r.message_end_time = in.U64("message_end_time");
  r.channel_message_counts = in.U16U64Map("channel_message_counts");
  return r;
}

Metadata ParseMetadata(ByteSpan content) {
  In in(content);
  Metadata r;
  r.name = in.Str("name");
  r.metadata = in.StringMap("metadata");
  return r;
}

MetadataIndex ParseMetadataIndex(ByteSpan content) {
  In in(content);
  MetadataIndex r;
  r.offset = in.U64("offset");
  r.length = in.U64("length");
  r.name = in.Str("name");
  return r;
}

SummaryOffset ParseSummaryOffset(ByteSpan content) {
  In in(content);
  SummaryOffset r;
  r.group_opcode = in.U8("group_opcode");
  r.group_start = in.U64("group_start");
  r.group_length = in.U64("group_length");
  return r;
}

DataEnd ParseDataEnd(ByteSpan content) {
  In in(content);
  DataEnd r;
  r.data_section_crc = in.U32("data_section_crc");
  return r;
}

void Statistics::CountMessage(std::uint16_t channel_id, Timestamp log_time) {
  message_start_time = message_count == 0 ? log_time : std::min(message_start_time, log_time);
  message_end_time = message_count == 0 ? log_time : std::max(message_end_time, log_time);
  ++message_count;
  ++channel_message_counts[channel_id];
}

}  // namespace iac::mcap
