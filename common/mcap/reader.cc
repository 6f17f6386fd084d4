#include "common/mcap/reader.h"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <ctime>
#include <sstream>
#include <utility>

#include "common/mcap/check.h"
#include "common/mcap/compression.h"
#include "common/mcap/crc32.h"

namespace iac::mcap {
namespace {

constexpr std::uint64_t kReadAhead = std::uint64_t{1} << 20;

using check::At;
using check::Contents;
using check::Hex32;
using check::RecordRef;

// Buffered random access over a Source: record prefixes and small records
// come from one read-ahead window.
class Window {
 public:
  Window(Source& src, std::uint64_t size) : src_(src), size_(size) {}

  // The `n` bytes at `off`; off + n <= size. Valid until the next call.
  ByteSpan Get(std::uint64_t off, std::uint64_t n) {
    if (off >= buf_off_ && n <= buf_len_ && off - buf_off_ <= buf_len_ - n) {
      return ByteSpan(buf_.data() + (off - buf_off_), static_cast<std::size_t>(n));
    }
    const std::uint64_t want = std::min(std::max(n, kReadAhead), size_ - off);
    if (buf_.size() < want) buf_.resize(static_cast<std::size_t>(want));
    buf_len_ = 0;
    src_.ReadAt(off, std::span<std::uint8_t>(buf_.data(), static_cast<std::size_t>(want)));
    buf_off_ = off;
    buf_len_ = want;
    return ByteSpan(buf_.data(), static_cast<std::size_t>(n));
  }

 private:
  Source& src_;
  std::uint64_t size_;
  std::vector<std::uint8_t> buf_;
  std::uint64_t buf_off_ = 0;
  std::uint64_t buf_len_ = 0;
};

// One step of a data-section scan.
struct Event {
  enum class Kind {
    kSchema,
    kChannel,
    kMessage,
    kChunk,     // a valid chunk starts (its records follow as events)
    kChunkEnd,  // all of its records were read
    kMessageIndex,
    kAttachment,
    kMetadata,
    kDataEnd,
    kFooter,
    kOther,  // summary records in the data section, unknown opcodes
  };
  Kind kind = Kind::kOther;
  std::uint8_t opcode = 0;
  std::uint64_t offset = 0;  // the top-level record
  std::uint64_t length = 0;  // prefix included
  bool in_chunk = false;
  std::uint64_t inner_offset = 0;  // in the uncompressed chunk records
  ByteSpan content;                // this record's content
  const Schema* schema = nullptr;
  const Channel* channel = nullptr;
  Message message;
  ChunkView chunk;      // kChunk
  ByteSpan chunk_data;  // kChunk: uncompressed records
};

// Walks the data section record by record, checking each one, and stops at
// Data End, the Footer, or the first record that is cut short or invalid.
class Walker {
 public:
  Walker(Source& src, const ReaderOptions& opt, std::uint64_t start, std::uint64_t size)
      : opt_(opt),
        win_(src, size),
        start_(start),
        pos_(start),
        size_(size),
        check_data_crc_(opt.validate_crcs) {}

  // The file ends with a Footer and the closing magic: a record that runs
  // past the end, or a missing Data End, is damage rather than a cut.
  void SetFinished(bool finished) { finished_ = finished; }

  // Starts stopped (a file cut inside its magic or Header).
  void StopAtOnce(const ScanStatus& s) {
    done_ = true;
    status_ = s;
  }

  bool Next(Event& ev) {
    if (done_) return false;
    try {
      return in_chunk_ ? NextInChunk(ev) : NextTopLevel(ev);
    } catch (const McapIoError& e) {
      return Stop(ScanStatus::End::kTruncated, pos_, e.what());
    }
  }

  const ScanStatus& status() const { return status_; }
  const std::map<std::uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<std::uint16_t, Channel>& channels() const { return channels_; }

 private:
  bool Stop(ScanStatus::End end, std::uint64_t offset, std::string reason) {
    done_ = true;
    in_chunk_ = false;
    status_.end = end;
    status_.offset = offset;
    status_.reason = std::move(reason);
    return false;
  }

  std::string InnerAt(std::uint8_t opcode, std::uint64_t inner) const {
    return OpcodeName(opcode) + " record at byte " + std::to_string(inner) +
           " of the Chunk at offset " + std::to_string(chunk_offset_);
  }

  bool NextInChunk(Event& ev) {
    for (;;) {
      if (chunk_pos_ == chunk_records_.size()) {
        in_chunk_ = false;
        ev = Event{};
        ev.kind = Event::Kind::kChunkEnd;
        ev.opcode = static_cast<std::uint8_t>(Opcode::kChunk);
        ev.offset = chunk_offset_;
        ev.length = chunk_length_;
        return true;
      }
      const std::size_t left = chunk_records_.size() - chunk_pos_;
      if (left < kRecordPrefixSize) {
        return Stop(ScanStatus::End::kCorrupt, chunk_offset_,
                    "Chunk at offset " + std::to_string(chunk_offset_) + ": the record at byte " +
                        std::to_string(chunk_pos_) + " of its records is cut short (" +
                        std::to_string(left) + " bytes left)");
      }
      const std::uint8_t* p = chunk_records_.data() + chunk_pos_;
      const std::uint8_t opcode = p[0];
      const std::uint64_t len = LoadU64(p + 1);
      if (len > left - kRecordPrefixSize) {
        return Stop(ScanStatus::End::kCorrupt, chunk_offset_,
                    InnerAt(opcode, chunk_pos_) + " claims " + std::to_string(len) +
                        " bytes but only " + std::to_string(left - kRecordPrefixSize) +
                        " remain in the chunk");
      }
      const std::uint64_t inner = chunk_pos_;
      chunk_pos_ += static_cast<std::size_t>(kRecordPrefixSize + len);
      ev = Event{};
      ev.opcode = opcode;
      ev.offset = chunk_offset_;
      ev.length = chunk_length_;
      ev.in_chunk = true;
      ev.inner_offset = inner;
      ev.content = ByteSpan(p + kRecordPrefixSize, static_cast<std::size_t>(len));
      switch (static_cast<Opcode>(opcode)) {
        case Opcode::kSchema:
        case Opcode::kChannel:
        case Opcode::kMessage:
          return Definition(ev);
        default:
          if (opcode != 0 && !IsKnownOpcode(opcode)) continue;  // an extension: skip it
          return Stop(ScanStatus::End::kCorrupt, chunk_offset_,
                      InnerAt(opcode, inner) + ": not allowed inside a chunk");
      }
    }
  }

  // A Stop for a record that does not fit in the file: a cut if the writer
  // did not finish, damage if the file ends with a Footer.
  ScanStatus::End CutEnd() const {
    return finished_ ? ScanStatus::End::kCorrupt : ScanStatus::End::kTruncated;
  }
  std::string CutDamage() const {
    return finished_ ? " (the file ends with a Footer: a length before this point is damaged)" : "";
  }

  // Stops when no record prefix is left before the end of the file.
  bool PrefixLeft() {
    const std::uint64_t left = size_ - pos_;
    if (left == 0) {
      return Stop(
          CutEnd(), pos_,
          "the file ends at offset " + std::to_string(pos_) + " without a Data End record" +
              (finished_ ? CutDamage() : " (the writer did not finish: killed, or still writing)"));
    }
    if (left < kRecordPrefixSize) {
      return Stop(CutEnd(), pos_,
                  "the file ends inside the record prefix at offset " + std::to_string(pos_) +
                      " (" + std::to_string(left) + " of 9 bytes)" + CutDamage());
    }
    return true;
  }

  // Reads the next top-level record's prefix and content into `ev` (opcode,
  // offset, length, content), checks its length against the limit and the
  // file, feeds the data-section CRC and moves past it.
  bool TakeRecord(Event& ev) {
    if (!PrefixLeft()) return false;
    const std::uint64_t left = size_ - pos_;
    if (check_data_crc_ && pos_ == start_)
      data_crc_.Update(win_.Get(0, start_));  // magic and Header
    const ByteSpan prefix = win_.Get(pos_, kRecordPrefixSize);
    const std::uint8_t opcode = prefix[0];
    const std::uint64_t len = LoadU64(prefix.data() + 1);
    const std::uint64_t at = pos_;
    const bool is_data_end = opcode == static_cast<std::uint8_t>(Opcode::kDataEnd);
    if (check_data_crc_ && !is_data_end) data_crc_.Update(prefix);
    if (opcode == 0) {
      return Stop(ScanStatus::End::kCorrupt, at,
                  "invalid opcode 0x00 at offset " + std::to_string(at));
    }
    if (len > opt_.max_record_size) {
      return Stop(ScanStatus::End::kCorrupt, at,
                  At(opcode, at) + " claims an absurd length of " + std::to_string(len) +
                      " bytes (limit " + std::to_string(opt_.max_record_size) + ")");
    }
    if (len > left - kRecordPrefixSize) {
      return Stop(CutEnd(), at,
                  At(opcode, at) + " is cut short: it needs " + std::to_string(len) +
                      " bytes of content, the file has " +
                      std::to_string(left - kRecordPrefixSize) + CutDamage());
    }
    ev = Event{};
    ev.opcode = opcode;
    ev.offset = at;
    ev.length = kRecordPrefixSize + len;
    ev.content = win_.Get(at + kRecordPrefixSize, len);
    if (check_data_crc_ && !is_data_end) data_crc_.Update(ev.content);
    pos_ = at + kRecordPrefixSize + len;
    return true;
  }

  bool NextTopLevel(Event& ev) {
    if (!TakeRecord(ev)) return false;
    try {
      return TopLevelRecord(ev);
    } catch (const FormatError& e) {
      return Stop(ScanStatus::End::kCorrupt, ev.offset, At(ev.opcode, ev.offset) + ": " + e.what());
    }
  }

  // Checks a top-level record by its kind and sets ev.kind. Throws
  // FormatError for a field that does not fit its record.
  bool TopLevelRecord(Event& ev) {
    switch (static_cast<Opcode>(ev.opcode)) {
      case Opcode::kHeader:
        return Stop(ScanStatus::End::kCorrupt, ev.offset,
                    At(ev.opcode, ev.offset) + ": a second Header");
      case Opcode::kSchema:
      case Opcode::kChannel:
      case Opcode::kMessage:
        return Definition(ev);
      case Opcode::kChunk:
        return Chunk(ev);
      case Opcode::kMessageIndex:
        ev.kind = Event::Kind::kMessageIndex;
        return true;
      case Opcode::kAttachment:
        return AttachmentRecord(ev);
      case Opcode::kMetadata:
        ParseMetadata(ev.content);
        ev.kind = Event::Kind::kMetadata;
        return true;
      case Opcode::kDataEnd:
        return DataEndRecord(ev);
      case Opcode::kFooter:
        return FooterRecord(ev);
      default:
        ev.kind = Event::Kind::kOther;
        return true;
    }
  }

  bool AttachmentRecord(Event& ev) {
    std::uint32_t stored = 0, computed = 0;
    ParseAttachment(ev.content, &stored, &computed);
    if (opt_.validate_crcs && stored != 0 && stored != computed) {
      return Stop(ScanStatus::End::kCorrupt, ev.offset,
                  At(ev.opcode, ev.offset) + ": CRC mismatch (stored " + Hex32(stored) +
                      ", computed " + Hex32(computed) + ")");
    }
    ev.kind = Event::Kind::kAttachment;
    return true;
  }

  // Data End ends the scan: complete, unless the data-section CRC differs.
  bool DataEndRecord(Event& ev) {
    const DataEnd de = ParseDataEnd(ev.content);
    if (check_data_crc_ && de.data_section_crc != 0 && de.data_section_crc != data_crc_.value()) {
      // Damage that no record-level check caught (unchunked messages
      // have no CRC of their own): what was read may include it.
      return Stop(ScanStatus::End::kCorrupt, ev.offset,
                  At(ev.opcode, ev.offset) + ": data section CRC mismatch (stored " +
                      Hex32(de.data_section_crc) + ", computed " + Hex32(data_crc_.value()) +
                      "): some record before it is damaged, and messages already read may be too");
    }
    ev.kind = Event::Kind::kDataEnd;
    Stop(ScanStatus::End::kComplete, ev.offset, "Data End at offset " + std::to_string(ev.offset));
    return true;
  }

  // A Footer without Data End also ends the scan, if the closing magic follows.
  bool FooterRecord(Event& ev) {
    ParseFooter(ev.content);
    if (size_ - pos_ < kMagic.size() ||
        !std::ranges::equal(win_.Get(pos_, kMagic.size()), kMagic)) {
      return Stop(ScanStatus::End::kCorrupt, ev.offset,
                  At(ev.opcode, ev.offset) + ": no closing magic after it");
    }
    ev.content = win_.Get(ev.offset + kRecordPrefixSize, ev.length - kRecordPrefixSize);
    ev.kind = Event::Kind::kFooter;
    Stop(ScanStatus::End::kComplete, ev.offset,
         "Footer at offset " + std::to_string(ev.offset) + " (no Data End)");
    return true;
  }

  // Schema, Channel and Message records, top-level or in a chunk.
  // "Channel record at offset 123", or "... at byte 45 of the Chunk at offset 123".
  std::string Where(const Event& ev) const {
    return ev.in_chunk ? InnerAt(ev.opcode, ev.inner_offset) : At(ev.opcode, ev.offset);
  }

  bool Definition(Event& ev) {
    try {
      switch (static_cast<Opcode>(ev.opcode)) {
        case Opcode::kSchema:
          return DefineSchema(ev);
        case Opcode::kChannel:
          return DefineChannel(ev);
        default:
          return MessageRecord(ev);
      }
    } catch (const FormatError& e) {
      return Stop(ScanStatus::End::kCorrupt, ev.offset, Where(ev) + ": " + e.what());
    }
  }

  // A schema may be defined again only identically.
  bool DefineSchema(Event& ev) {
    Schema s = ParseSchema(ev.content);
    ev.kind = Event::Kind::kSchema;
    if (s.id == 0) return true;  // invalid; the spec says to ignore it
    auto [it, fresh] = schemas_.try_emplace(s.id, s);
    if (!fresh && !(it->second == s)) {
      return Stop(ScanStatus::End::kCorrupt, ev.offset,
                  Where(ev) + ": schema " + std::to_string(s.id) + " redefined differently");
    }
    ev.schema = &it->second;
    return true;
  }

  // A channel's schema must come before it; a channel may be defined again
  // only identically.
  bool DefineChannel(Event& ev) {
    Channel c = ParseChannel(ev.content);
    if (c.schema_id != 0 && !schemas_.contains(c.schema_id)) {
      return Stop(ScanStatus::End::kCorrupt, ev.offset,
                  Where(ev) + ": channel " + std::to_string(c.id) + " refers to schema " +
                      std::to_string(c.schema_id) + ", which no earlier Schema record defines");
    }
    auto [it, fresh] = channels_.try_emplace(c.id, c);
    if (!fresh && !(it->second == c)) {
      return Stop(ScanStatus::End::kCorrupt, ev.offset,
                  Where(ev) + ": channel " + std::to_string(c.id) + " redefined differently");
    }
    ev.kind = Event::Kind::kChannel;
    ev.channel = &it->second;
    return true;
  }

  // A message's channel must come before it.
  bool MessageRecord(Event& ev) {
    ev.message = ParseMessage(ev.content);
    const auto it = channels_.find(ev.message.channel_id);
    if (it == channels_.end()) {
      return Stop(ScanStatus::End::kCorrupt, ev.offset,
                  Where(ev) + ": channel " + std::to_string(ev.message.channel_id) +
                      " is not defined by any earlier Channel record");
    }
    ev.kind = Event::Kind::kMessage;
    ev.channel = &it->second;
    if (it->second.schema_id != 0) ev.schema = &schemas_.at(it->second.schema_id);
    return true;
  }

  bool Chunk(Event& ev) {
    const std::string where = At(ev.opcode, ev.offset);
    ChunkView cv = ParseChunk(ev.content);  // FormatError: caught by the caller
    if (cv.uncompressed_size > opt_.max_chunk_size) {
      return Stop(ScanStatus::End::kCorrupt, ev.offset,
                  where + ": uncompressed_size " + std::to_string(cv.uncompressed_size) +
                      " is over the limit of " + std::to_string(opt_.max_chunk_size));
    }
    if (cv.compression.empty()) {
      if (cv.records.size() != cv.uncompressed_size) {
        return Stop(ScanStatus::End::kCorrupt, ev.offset,
                    where + ": uncompressed records of " + std::to_string(cv.records.size()) +
                        " bytes but uncompressed_size says " +
                        std::to_string(cv.uncompressed_size));
      }
      chunk_records_ = cv.records;
    } else if (cv.compression == "zstd") {
      if (!zstd_) zstd_ = std::make_unique<ZstdDecompressor>();
      zstd_->Decompress(cv.records, cv.uncompressed_size, decompressed_);
      chunk_records_ = decompressed_;
    } else {
      return Stop(ScanStatus::End::kCorrupt, ev.offset,
                  where + ": unsupported compression '" + cv.compression + "'");
    }
    if (opt_.validate_crcs && cv.uncompressed_crc != 0) {
      const std::uint32_t crc = ComputeCrc32(chunk_records_);
      if (crc != cv.uncompressed_crc) {
        return Stop(ScanStatus::End::kCorrupt, ev.offset,
                    where + ": CRC mismatch (stored " + Hex32(cv.uncompressed_crc) + ", computed " +
                        Hex32(crc) + ")");
      }
    }
    in_chunk_ = true;
    chunk_pos_ = 0;
    chunk_offset_ = ev.offset;
    chunk_length_ = ev.length;
    ev.kind = Event::Kind::kChunk;
    ev.chunk = std::move(cv);
    ev.chunk_data = chunk_records_;
    return true;
  }

  const ReaderOptions& opt_;
  bool finished_ = false;
  Window win_;
  std::uint64_t start_;
  std::uint64_t pos_;
  std::uint64_t size_;
  bool check_data_crc_;
  Crc32 data_crc_;  // of every byte before the current record
  bool done_ = false;
  ScanStatus status_;

  bool in_chunk_ = false;
  ByteSpan chunk_records_;
  std::size_t chunk_pos_ = 0;
  std::uint64_t chunk_offset_ = 0;
  std::uint64_t chunk_length_ = 0;
  std::vector<std::uint8_t> decompressed_;
  std::unique_ptr<ZstdDecompressor> zstd_;

  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
};

// The Chunk Index a valid chunk's record implies (message indexes not yet
// known).
ChunkIndex ChunkIndexOf(const Event& ev) {
  ChunkIndex ci;
  ci.message_start_time = ev.chunk.message_start_time;
  ci.message_end_time = ev.chunk.message_end_time;
  ci.chunk_start_offset = ev.offset;
  ci.chunk_length = ev.length;
  ci.compression = ev.chunk.compression;
  ci.compressed_size = ev.chunk.records.size();
  ci.uncompressed_size = ev.chunk.uncompressed_size;
  return ci;
}

// The Attachment Index of a valid Attachment record.
AttachmentIndex AttachmentIndexOf(const Event& ev) {
  const Attachment a = ParseAttachment(ev.content);
  return AttachmentIndex{ev.offset,     ev.length, a.log_time,  a.create_time,
                         a.data.size(), a.name,    a.media_type};
}

// Builds the Contents and Statistics of a file from the events of a scan,
// as a summary would give them.
class ScanIndexer {
 public:
  void Add(const Event& ev) {
    if (ev.in_chunk || ev.kind == Event::Kind::kChunkEnd) {
      CountDefinition(ev);
      return;
    }
    if (ev.kind != Event::Kind::kMessageIndex) after_chunk_ = false;
    switch (ev.kind) {
      case Event::Kind::kMessage:
      case Event::Kind::kChannel:
        CountDefinition(ev);
        break;
      case Event::Kind::kChunk:
        ++st_.chunk_count;
        c_.chunk_indexes.push_back(ChunkIndexOf(ev));
        after_chunk_ = true;
        index_start_ = ev.offset + ev.length;
        break;
      case Event::Kind::kMessageIndex:
        AddMessageIndex(ev);
        break;
      case Event::Kind::kAttachment:
        ++st_.attachment_count;
        c_.attachment_indexes.push_back(AttachmentIndexOf(ev));
        break;
      case Event::Kind::kMetadata:
        ++st_.metadata_count;
        c_.metadata_indexes.push_back(
            MetadataIndex{ev.offset, ev.length, ParseMetadata(ev.content).name});
        break;
      default:
        break;
    }
  }

  // The contents found, with the walker's schemas and channels; its
  // statistics are also in `stats`.
  Contents Finish(const Walker& w, Statistics& stats) {
    c_.schemas = w.schemas();
    c_.channels = w.channels();
    st_.schema_count = static_cast<std::uint16_t>(c_.schemas.size());
    st_.channel_count = static_cast<std::uint32_t>(c_.channels.size());
    c_.statistics = st_;
    stats = st_;
    return std::move(c_);
  }

 private:
  // Messages are counted; every channel has a count, zero included.
  void CountDefinition(const Event& ev) {
    if (ev.kind == Event::Kind::kMessage) {
      st_.CountMessage(ev.message.channel_id, ev.message.log_time);
    } else if (ev.kind == Event::Kind::kChannel) {
      st_.channel_message_counts.try_emplace(ev.channel->id, 0);
    }
  }

  // A message index right after a chunk (or its other indexes) belongs to it.
  void AddMessageIndex(const Event& ev) {
    if (!after_chunk_ || ev.content.size() < 2) return;
    ChunkIndex& ci = c_.chunk_indexes.back();
    const auto ch = static_cast<std::uint16_t>(ev.content[0] | ev.content[1] << 8);
    ci.message_index_offsets[ch] = ev.offset;
    ci.message_index_length = ev.offset + ev.length - index_start_;
  }

  Contents c_;
  Statistics st_;
  bool after_chunk_ = false;  // message indexes follow the last chunk
  std::uint64_t index_start_ = 0;
};

}  // namespace

std::string ScanStatus::ToString() const {
  switch (end) {
    case End::kComplete:
      return "complete (" + reason + ")";
    case End::kTruncated:
      return "truncated: " + reason;
    case End::kCorrupt:
      return "corrupt: " + reason;
  }
  return reason;
}

struct McapReader::State {
  std::unique_ptr<Source> src;
  ReaderOptions opt;
  std::uint64_t size = 0;
  Header header;
  std::uint64_t data_start = 0;
  std::optional<ScanStatus> open_stop;  // the file ends inside its magic or Header
  std::optional<Footer> footer;
  bool finished = false;  // ends with a Footer record and the closing magic

  bool has_summary = false;
  std::string summary_problem;
  Contents summary;
  std::vector<RecordRef> summary_records;
  std::vector<SummaryOffset> summary_offsets;

  bool scanned = false;
  ScanStatus scan;
  Contents scanned_contents;
  Statistics scanned_stats;

  Walker MakeWalker() {
    Walker w(*src, opt, data_start, size);
    w.SetFinished(finished);
    if (open_stop) w.StopAtOnce(*open_stop);
    return w;
  }

  void Open();
  std::vector<std::uint8_t> ReadRecord(std::uint64_t offset, std::uint64_t length,
                                       std::uint8_t opcode);

 private:
  void CutShort(ScanStatus status);
  bool ReadMagic();
  bool ReadHeader();
  void ReadSummary();
  bool ReadFooter(std::array<std::uint8_t, kFileTailSize>& tail);
  std::string FooterProblem(const Footer& f) const;
  std::optional<std::vector<std::uint8_t>> ReadSummaryBytes(
      const Footer& f, const std::array<std::uint8_t, kFileTailSize>& tail);
  void ParseSummary(const std::vector<std::uint8_t>& bytes, const Footer& f);
  std::string AddSummaryRecord(std::uint8_t opcode, std::uint64_t at, ByteSpan content,
                               const Footer& f, Contents& c) const;
};

// The file ends inside its magic or Header: no data section, no summary.
void McapReader::State::CutShort(ScanStatus status) {
  data_start = size;
  open_stop = std::move(status);
  summary_problem = "the file is cut short";
}

// Throws McapError for a bad magic; false when the file ends before the
// magic and a Header record prefix.
bool McapReader::State::ReadMagic() {
  std::array<std::uint8_t, 8> magic{};
  const std::size_t have = static_cast<std::size_t>(std::min<std::uint64_t>(size, magic.size()));
  src->ReadAt(0, std::span<std::uint8_t>(magic.data(), have));
  if (!std::equal(magic.begin(), magic.begin() + static_cast<std::ptrdiff_t>(have),
                  kMagic.begin())) {
    std::string got;
    for (std::size_t i = 0; i < have; ++i) {
      char b[4];
      std::snprintf(b, sizeof b, "%02x", magic[i]);
      got += b;
    }
    throw McapError("not an MCAP file: bad magic at offset 0 (" + got + ")");
  }
  if (have < magic.size()) {
    CutShort({ScanStatus::End::kTruncated, 0,
              "the file ends inside the leading magic (" + std::to_string(have) + " of 8 bytes)"});
    return false;
  }
  if (size < magic.size() + kRecordPrefixSize) {
    CutShort({ScanStatus::End::kTruncated, 8, "the file ends inside the Header record prefix"});
    return false;
  }
  return true;
}

// Reads the Header record at offset 8 and sets data_start after it; false
// when the file ends inside it. Throws McapError for a record that is not a
// valid Header.
bool McapReader::State::ReadHeader() {
  std::array<std::uint8_t, kRecordPrefixSize> prefix{};
  src->ReadAt(8, prefix);
  if (prefix[0] != static_cast<std::uint8_t>(Opcode::kHeader)) {
    throw McapError("corrupt MCAP file: the first record (offset 8) is a " + OpcodeName(prefix[0]) +
                    ", not a Header");
  }
  const std::uint64_t len = LoadU64(prefix.data() + 1);
  const std::uint64_t left = size - 8 - kRecordPrefixSize;
  if (len > opt.max_record_size) {
    throw McapError("corrupt MCAP file: Header record at offset 8 claims an absurd length of " +
                    std::to_string(len) + " bytes");
  }
  if (len > left) {
    CutShort({ScanStatus::End::kTruncated, 8,
              "Header record at offset 8 is cut short: it needs " + std::to_string(len) +
                  " bytes of content, the file has " + std::to_string(left)});
    return false;
  }
  std::vector<std::uint8_t> content(static_cast<std::size_t>(len));
  src->ReadAt(8 + kRecordPrefixSize, content);
  try {
    header = ParseHeader(content);
  } catch (const FormatError& e) {
    throw McapError(std::string("corrupt MCAP file: Header record at offset 8: ") + e.what());
  }
  data_start = 8 + kRecordPrefixSize + len;
  return true;
}

void McapReader::State::Open() {
  size = src->size();
  if (ReadMagic() && ReadHeader()) ReadSummary();
}

void McapReader::State::ReadSummary() {
  if (!opt.use_summary) {
    summary_problem = "the summary is not used (ReaderOptions::use_summary is false)";
  }
  std::array<std::uint8_t, kFileTailSize> tail{};
  if (!ReadFooter(tail) || !summary_problem.empty()) return;
  const Footer f = *footer;
  if (f.summary_start == 0) {
    summary_problem = "the file has no summary section";
    return;
  }
  summary_problem = FooterProblem(f);
  if (!summary_problem.empty()) {
    footer.reset();
    return;
  }
  const auto bytes = ReadSummaryBytes(f, tail);
  if (bytes) ParseSummary(*bytes, f);
}

// Reads the file's last kFileTailSize bytes into `tail`; when they are a
// Footer and the closing magic, sets `footer` and `finished`. Otherwise
// says why in summary_problem (unless it already says something).
bool McapReader::State::ReadFooter(std::array<std::uint8_t, kFileTailSize>& tail) {
  auto fail = [&](const char* why) {
    if (summary_problem.empty()) summary_problem = why;
    return false;
  };
  if (size < data_start + kFileTailSize) return fail("the file is too short to end with a Footer");
  src->ReadAt(size - kFileTailSize, tail);
  if (!std::equal(kMagic.begin(), kMagic.end(), tail.end() - kMagic.size())) {
    return fail("the file does not end with the closing magic (cut short, or still being written)");
  }
  if (tail[0] != static_cast<std::uint8_t>(Opcode::kFooter) ||
      LoadU64(tail.data() + 1) != kFooterContentSize) {
    return fail("no Footer record before the closing magic");
  }
  footer = ParseFooter(ByteSpan(tail).subspan(kRecordPrefixSize, kFooterContentSize));
  finished = true;
  return true;
}

// Why the Footer's offsets cannot be right ("" when they can).
std::string McapReader::State::FooterProblem(const Footer& f) const {
  const std::uint64_t footer_at = size - kFileTailSize;
  if (f.summary_start < data_start || f.summary_start > footer_at) {
    return "Footer.summary_start (" + std::to_string(f.summary_start) + ") is outside the file";
  }
  if (f.summary_offset_start != 0 &&
      (f.summary_offset_start < f.summary_start || f.summary_offset_start > footer_at)) {
    return "Footer.summary_offset_start (" + std::to_string(f.summary_offset_start) +
           ") is outside the summary";
  }
  return "";
}

// The summary section's bytes, within the size limit and with its CRC
// checked; nullopt (and summary_problem) otherwise.
std::optional<std::vector<std::uint8_t>> McapReader::State::ReadSummaryBytes(
    const Footer& f, const std::array<std::uint8_t, kFileTailSize>& tail) {
  const std::uint64_t footer_at = size - kFileTailSize;
  if (footer_at - f.summary_start > opt.max_summary_size) {
    summary_problem = "the summary section (" + std::to_string(footer_at - f.summary_start) +
                      " bytes) is over the limit of " + std::to_string(opt.max_summary_size);
    return std::nullopt;
  }
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(footer_at - f.summary_start));
  src->ReadAt(f.summary_start, bytes);
  if (opt.validate_crcs && f.summary_crc != 0) {
    Crc32 crc;
    crc.Update(bytes);
    crc.Update(ByteSpan(tail).first(kRecordPrefixSize + 16));
    if (crc.value() != f.summary_crc) {
      summary_problem = "summary CRC mismatch (stored " + Hex32(f.summary_crc) + ", computed " +
                        Hex32(crc.value()) + ")";
      return std::nullopt;
    }
  }
  return bytes;
}

// Parses the summary section record by record; uses it (has_summary) only
// if every record is valid and in its place, else says why.
void McapReader::State::ParseSummary(const std::vector<std::uint8_t>& bytes, const Footer& f) {
  const std::uint64_t footer_at = size - kFileTailSize;
  const std::uint64_t offsets_at = f.summary_offset_start != 0 ? f.summary_offset_start : footer_at;
  Contents c;
  std::vector<RecordRef> refs;
  std::vector<SummaryOffset> offsets;
  for (std::size_t pos = 0; pos < bytes.size();) {
    const std::uint64_t at = f.summary_start + pos;
    const std::size_t left = bytes.size() - pos;
    if (left < kRecordPrefixSize) {
      summary_problem = "summary record at offset " + std::to_string(at) + " is cut short";
      return;
    }
    const std::uint8_t opcode = bytes[pos];
    const std::uint64_t len = LoadU64(bytes.data() + pos + 1);
    if (len > left - kRecordPrefixSize) {
      summary_problem = At(opcode, at) + " in the summary runs past the Footer";
      return;
    }
    const ByteSpan content =
        ByteSpan(bytes).subspan(pos + kRecordPrefixSize, static_cast<std::size_t>(len));
    refs.push_back(RecordRef{opcode, at, kRecordPrefixSize + len});
    pos += static_cast<std::size_t>(kRecordPrefixSize + len);
    try {
      if (at < offsets_at) {
        summary_problem = AddSummaryRecord(opcode, at, content, f, c);
      } else if (opcode != static_cast<std::uint8_t>(Opcode::kSummaryOffset)) {
        summary_problem = At(opcode, at) + " in the Summary Offset section";
      } else {
        offsets.push_back(ParseSummaryOffset(content));
      }
    } catch (const FormatError& e) {
      summary_problem = "corrupt " + At(opcode, at) + " in the summary: " + e.what();
    }
    if (!summary_problem.empty()) return;
  }
  has_summary = true;
  summary = std::move(c);
  summary_records = std::move(refs);
  summary_offsets = std::move(offsets);
}

// Adds one record before the Summary Offset section to `c`: a schema,
// channel, the statistics, or an index (a chunk index must point inside the
// data section). Returns why the record is wrong ("" if it is not); throws
// FormatError for a field that does not fit.
std::string McapReader::State::AddSummaryRecord(std::uint8_t opcode, std::uint64_t at,
                                                ByteSpan content, const Footer& f,
                                                Contents& c) const {
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kSchema: {
      Schema sc = ParseSchema(content);
      if (sc.id != 0) c.schemas.insert_or_assign(sc.id, std::move(sc));
      return "";
    }
    case Opcode::kChannel: {
      Channel ch = ParseChannel(content);
      c.channels.insert_or_assign(ch.id, std::move(ch));
      return "";
    }
    case Opcode::kStatistics:
      c.statistics = ParseStatistics(content);
      return "";
    case Opcode::kChunkIndex: {
      ChunkIndex ci = ParseChunkIndex(content);
      if (ci.chunk_start_offset < data_start || ci.chunk_length > f.summary_start ||
          ci.chunk_start_offset > f.summary_start - ci.chunk_length) {
        return At(opcode, at) + " points outside the data section";
      }
      c.chunk_indexes.push_back(std::move(ci));
      return "";
    }
    case Opcode::kAttachmentIndex:
      c.attachment_indexes.push_back(ParseAttachmentIndex(content));
      return "";
    case Opcode::kMetadataIndex:
      c.metadata_indexes.push_back(ParseMetadataIndex(content));
      return "";
    default:
      if (opcode == 0 || opcode == static_cast<std::uint8_t>(Opcode::kFooter) ||
          opcode == static_cast<std::uint8_t>(Opcode::kHeader)) {
        return At(opcode, at) + " in the summary";
      }
      return "";  // other records are allowed and ignored
  }
}

std::vector<std::uint8_t> McapReader::State::ReadRecord(std::uint64_t offset, std::uint64_t length,
                                                        std::uint8_t opcode) {
  if (length < kRecordPrefixSize || offset > size || length > size - offset ||
      length > opt.max_record_size) {
    throw McapError("MCAP: the index points at a " + OpcodeName(opcode) + " record at offset " +
                    std::to_string(offset) + " (" + std::to_string(length) +
                    " bytes) outside the file");
  }
  std::vector<std::uint8_t> rec(static_cast<std::size_t>(length));
  src->ReadAt(offset, rec);
  if (rec[0] != opcode || LoadU64(rec.data() + 1) != length - kRecordPrefixSize) {
    throw McapError("MCAP: no " + OpcodeName(opcode) + " record of " + std::to_string(length) +
                    " bytes at offset " + std::to_string(offset) + " (the index is wrong)");
  }
  rec.erase(rec.begin(), rec.begin() + kRecordPrefixSize);
  return rec;
}

McapReader::McapReader(std::unique_ptr<Source> source, ReaderOptions options)
    : s_(std::make_unique<State>()) {
  if (!source) throw std::invalid_argument("McapReader: null source");
  s_->src = std::move(source);
  s_->opt = options;
  s_->Open();
}

McapReader McapReader::Open(const std::filesystem::path& path, ReaderOptions options) {
  return McapReader(std::make_unique<FileSource>(path), options);
}

McapReader McapReader::FromBytes(std::vector<std::uint8_t> bytes, ReaderOptions options) {
  return McapReader(std::make_unique<MemorySource>(std::move(bytes)), options);
}

McapReader::~McapReader() = default;
McapReader::McapReader(McapReader&&) noexcept = default;
McapReader& McapReader::operator=(McapReader&&) noexcept = default;

std::uint64_t McapReader::file_size() const { return s_->size; }
const Header& McapReader::header() const { return s_->header; }
bool McapReader::has_summary() const { return s_->has_summary; }
const std::string& McapReader::summary_problem() const { return s_->summary_problem; }
const std::optional<Footer>& McapReader::footer() const { return s_->footer; }

void McapReader::EnsureScanned() {
  State& s = *s_;
  if (s.scanned) return;
  s.scanned = true;
  Walker w = s.MakeWalker();
  Event ev;
  ScanIndexer indexer;
  while (w.Next(ev)) indexer.Add(ev);
  s.scanned_contents = indexer.Finish(w, s.scanned_stats);
  s.scan = w.status();
}

const std::map<std::uint16_t, Schema>& McapReader::schemas() {
  if (s_->has_summary && !s_->summary.channels.empty()) return s_->summary.schemas;
  EnsureScanned();
  return s_->scanned_contents.schemas;
}

const std::map<std::uint16_t, Channel>& McapReader::channels() {
  if (s_->has_summary && !s_->summary.channels.empty()) return s_->summary.channels;
  if (s_->has_summary && s_->summary.statistics && s_->summary.statistics->channel_count == 0) {
    return s_->summary.channels;
  }
  EnsureScanned();
  return s_->scanned_contents.channels;
}

const Statistics& McapReader::statistics() {
  if (s_->has_summary && s_->summary.statistics) return *s_->summary.statistics;
  EnsureScanned();
  return s_->scanned_stats;
}

const std::vector<ChunkIndex>& McapReader::chunk_indexes() {
  if (s_->has_summary) return s_->summary.chunk_indexes;
  EnsureScanned();
  return s_->scanned_contents.chunk_indexes;
}

const std::vector<AttachmentIndex>& McapReader::attachment_indexes() {
  if (s_->has_summary) return s_->summary.attachment_indexes;
  EnsureScanned();
  return s_->scanned_contents.attachment_indexes;
}

const std::vector<MetadataIndex>& McapReader::metadata_indexes() {
  if (s_->has_summary) return s_->summary.metadata_indexes;
  EnsureScanned();
  return s_->scanned_contents.metadata_indexes;
}

const ScanStatus& McapReader::scan_status() {
  EnsureScanned();
  return s_->scan;
}

// ---- messages

struct MessageCursor::Impl {
  explicit Impl(Walker w) : walker(std::move(w)) {}
  Walker walker;
  Event ev;
};

MessageCursor::MessageCursor(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MessageCursor::~MessageCursor() = default;
MessageCursor::MessageCursor(MessageCursor&&) noexcept = default;
MessageCursor& MessageCursor::operator=(MessageCursor&&) noexcept = default;

bool MessageCursor::Next() {
  Event& ev = impl_->ev;
  while (impl_->walker.Next(ev)) {
    if (ev.kind != Event::Kind::kMessage) continue;
    view_.message = ev.message;
    view_.channel = ev.channel;
    view_.schema = ev.schema;
    view_.record_offset = ev.offset;
    view_.record_length = ev.length;
    return true;
  }
  return false;
}

const ScanStatus& MessageCursor::status() const { return impl_->walker.status(); }

MessageCursor McapReader::Messages() {
  return MessageCursor(std::make_unique<MessageCursor::Impl>(s_->MakeWalker()));
}

ScanStatus McapReader::ForEachMessage(const std::function<bool(const MessageView&)>& fn) {
  MessageCursor c = Messages();
  while (c.Next()) {
    if (!fn(c.message())) break;
  }
  return c.status();
}

std::vector<Metadata> McapReader::ReadMetadata() {
  std::vector<Metadata> out;
  for (const MetadataIndex& mi : metadata_indexes()) {
    const auto content =
        s_->ReadRecord(mi.offset, mi.length, static_cast<std::uint8_t>(Opcode::kMetadata));
    try {
      out.push_back(ParseMetadata(content));
    } catch (const FormatError& e) {
      throw McapError("MCAP: corrupt " + At(0x0C, mi.offset) + ": " + e.what());
    }
  }
  return out;
}

std::vector<Attachment> McapReader::ReadAttachments() {
  std::vector<Attachment> out;
  for (const AttachmentIndex& ai : attachment_indexes()) {
    const auto content =
        s_->ReadRecord(ai.offset, ai.length, static_cast<std::uint8_t>(Opcode::kAttachment));
    std::uint32_t stored = 0, computed = 0;
    try {
      out.push_back(ParseAttachment(content, &stored, &computed));
    } catch (const FormatError& e) {
      throw McapError("MCAP: corrupt " + At(0x09, ai.offset) + ": " + e.what());
    }
    if (s_->opt.validate_crcs && stored != 0 && stored != computed) {
      throw McapError("MCAP: " + At(0x09, ai.offset) + ": CRC mismatch (stored " + Hex32(stored) +
                      ", computed " + Hex32(computed) + ")");
    }
  }
  return out;
}

// ---- info

FileInfo McapReader::Info() {
  FileInfo fi;
  fi.file_size = s_->size;
  fi.header = s_->header;
  fi.from_summary = s_->has_summary && s_->summary.statistics.has_value();
  fi.summary_problem = s_->summary_problem;
  if (!fi.from_summary) fi.scan = scan_status();
  fi.statistics = statistics();
  const auto& sch = schemas();
  for (const auto& [id, ch] : channels()) {
    TopicInfo t;
    t.channel_id = id;
    t.topic = ch.topic;
    t.message_encoding = ch.message_encoding;
    if (const auto it = sch.find(ch.schema_id); it != sch.end()) {
      t.schema_name = it->second.name;
      t.schema_encoding = it->second.encoding;
    }
    if (const auto it = fi.statistics.channel_message_counts.find(id);
        it != fi.statistics.channel_message_counts.end()) {
      t.message_count = it->second;
    }
    t.metadata = ch.metadata;
    fi.topics.push_back(std::move(t));
  }
  for (const ChunkIndex& ci : chunk_indexes()) {
    ++fi.chunks_by_compression[ci.compression];
    fi.compressed_bytes += ci.compressed_size;
    fi.uncompressed_bytes += ci.uncompressed_size;
  }
  fi.attachments = attachment_indexes();
  try {
    fi.metadata = ReadMetadata();
  } catch (const McapError&) {
    // A damaged metadata record is left out of the summary view.
  }
  return fi;
}

std::string FormatTimestamp(Timestamp t) {
  const std::time_t secs = static_cast<std::time_t>(t / 1000000000u);
  const auto nanos = static_cast<unsigned long long>(t % 1000000000u);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char b[96];
  std::snprintf(b, sizeof b, "%04d-%02d-%02dT%02d:%02d:%02d.%09lluZ (%llu.%09llu)",
                tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                nanos, static_cast<unsigned long long>(t / 1000000000u), nanos);
  return b;
}

namespace {

// "512 B", "1.50 KiB", "2.00 MiB".
std::string FormatBytes(std::uint64_t n) {
  char b[64];
  if (n >= (1u << 20)) {
    std::snprintf(b, sizeof b, "%.2f MiB", static_cast<double>(n) / (1024.0 * 1024.0));
  } else if (n >= 1024) {
    std::snprintf(b, sizeof b, "%.2f KiB", static_cast<double>(n) / 1024.0);
  } else {
    std::snprintf(b, sizeof b, "%llu B", static_cast<unsigned long long>(n));
  }
  return b;
}

// Size, library, profile, and where the index came from.
void FormatOrigin(std::ostringstream& o, const FileInfo& fi) {
  o << "size:        " << FormatBytes(fi.file_size) << " (" << fi.file_size << " bytes)\n";
  o << "library:     " << fi.header.library << "\n";
  o << "profile:     " << (fi.header.profile.empty() ? "(none)" : fi.header.profile) << "\n";
  if (fi.from_summary) {
    o << "index:       summary\n";
  } else {
    o << "index:       none (" << fi.summary_problem << "); recovered by a scan\n";
    o << "data:        " << fi.scan.ToString() << "\n";
  }
}

// The message count and, when there are messages, their time span.
void FormatMessages(std::ostringstream& o, const Statistics& st) {
  o << "messages:    " << st.message_count << "\n";
  if (st.message_count == 0) return;
  char d[64];
  const Timestamp span = st.message_end_time - st.message_start_time;
  std::snprintf(d, sizeof d, "%llu.%09llu s", static_cast<unsigned long long>(span / 1000000000u),
                static_cast<unsigned long long>(span % 1000000000u));
  o << "start:       " << FormatTimestamp(st.message_start_time) << "\n";
  o << "end:         " << FormatTimestamp(st.message_end_time) << "\n";
  o << "duration:    " << d << "\n";
}

// The chunk count, per compression, and the compression ratio.
void FormatChunks(std::ostringstream& o, const FileInfo& fi) {
  o << "chunks:      " << fi.statistics.chunk_count;
  if (!fi.chunks_by_compression.empty()) {
    o << " (";
    bool first = true;
    for (const auto& [c, n] : fi.chunks_by_compression) {
      o << (first ? "" : ", ") << (c.empty() ? "uncompressed" : c) << ": " << n;
      first = false;
    }
    o << ")";
    if (fi.uncompressed_bytes > 0) {
      char r[32];
      std::snprintf(r, sizeof r, "%.1f %%",
                    100.0 * static_cast<double>(fi.compressed_bytes) /
                        static_cast<double>(fi.uncompressed_bytes));
      o << ", " << FormatBytes(fi.compressed_bytes) << " of " << FormatBytes(fi.uncompressed_bytes)
        << " (" << r << ")";
    }
  }
  o << "\n";
}

// One line per channel, then its metadata.
void FormatTopics(std::ostringstream& o, const FileInfo& fi) {
  o << "channels:    " << fi.topics.size() << "\n";
  for (const TopicInfo& t : fi.topics) {
    o << "  " << t.channel_id << "  " << t.topic << "  " << t.message_count << " msgs  "
      << (t.schema_name.empty() ? "(no schema)" : t.schema_name) << " [" << t.schema_encoding << "/"
      << t.message_encoding << "]\n";
    for (const auto& [k, v] : t.metadata) o << "      " << k << ": " << v << "\n";
  }
}

// Attachments and Metadata records, when there are any.
void FormatAttachmentsAndMetadata(std::ostringstream& o, const FileInfo& fi) {
  if (!fi.attachments.empty()) {
    o << "attachments: " << fi.attachments.size() << "\n";
    for (const AttachmentIndex& a : fi.attachments) {
      o << "  " << a.name << "  " << a.media_type << "  " << FormatBytes(a.data_size) << "\n";
    }
  }
  if (!fi.metadata.empty()) {
    o << "metadata:    " << fi.metadata.size() << "\n";
    for (const Metadata& m : fi.metadata) {
      o << "  " << m.name << "\n";
      for (const auto& [k, v] : m.metadata) o << "      " << k << ": " << v << "\n";
    }
  }
}

}  // namespace

std::string FormatInfo(const FileInfo& fi) {
  std::ostringstream o;
  FormatOrigin(o, fi);
  FormatMessages(o, fi.statistics);
  FormatChunks(o, fi);
  FormatTopics(o, fi);
  FormatAttachmentsAndMetadata(o, fi);
  return o.str();
}

// ---- deep check

namespace {

// Follows a scan of the data section for Check(): counts what a Statistics
// record should say, rebuilds the chunk, attachment and metadata indexes,
// checks each chunk against its message indexes, and notes every record
// out of its place.
class DataSectionAudit {
 public:
  explicit DataSectionAudit(check::Problems& problems) : problems_(problems) {}

  void Add(const Event& ev) {
    if (ev.kind == Event::Kind::kMessage) {
      AddMessage(ev);
    } else if (ev.kind == Event::Kind::kChannel) {
      st_.channel_message_counts.try_emplace(ev.channel->id, 0);
    } else if (ev.in_chunk || ev.kind == Event::Kind::kSchema ||
               ev.kind == Event::Kind::kChunkEnd) {
      // Nothing to count.
    } else if (ev.kind == Event::Kind::kMessageIndex && open_) {
      AddMessageIndex(ev);
    } else {
      FinishChunk();
      AddTopLevel(ev);
    }
  }

  // What the data section holds (statistics set), once the scan has ended;
  // a scan that did not reach Data End is a problem.
  Contents Finish(const Walker& w) {
    FinishChunk();
    if (!w.status().complete()) problems_.push_back("data section: " + w.status().ToString());
    found_.schemas = w.schemas();
    found_.channels = w.channels();
    st_.schema_count = static_cast<std::uint16_t>(found_.schemas.size());
    st_.channel_count = static_cast<std::uint32_t>(found_.channels.size());
    found_.statistics = st_;
    return std::move(found_);
  }

  // The Data End record's offset and CRC, when the scan met one.
  const std::optional<std::uint64_t>& data_end_at() const { return data_end_at_; }
  std::uint32_t data_section_crc() const { return data_section_crc_; }

 private:
  void AddMessage(const Event& ev) {
    const Timestamp t = ev.message.log_time;
    st_.CountMessage(ev.message.channel_id, t);
    if (ev.in_chunk && open_)
      open_->messages[ev.message.channel_id].emplace_back(t, ev.inner_offset);
  }

  // One Message Index per channel after a chunk.
  void AddMessageIndex(const Event& ev) {
    try {
      MessageIndex mi = ParseMessageIndex(ev.content);
      if (open_->indexes.contains(mi.channel_id)) {
        problems_.push_back(At(ev.opcode, ev.offset) + ": a second Message Index for channel " +
                            std::to_string(mi.channel_id));
      }
      open_->index.message_index_offsets[mi.channel_id] = ev.offset;
      open_->index_end = ev.offset + ev.length;
      open_->indexes[mi.channel_id] = std::move(mi);
    } catch (const FormatError& e) {
      problems_.push_back(At(ev.opcode, ev.offset) + ": " + e.what());
    }
  }

  // A top-level record after the chunk and its message indexes, if any.
  void AddTopLevel(const Event& ev) {
    switch (ev.kind) {
      case Event::Kind::kChunk:
        ++st_.chunk_count;
        open_.emplace();
        open_->index = ChunkIndexOf(ev);
        break;
      case Event::Kind::kMessageIndex:
        problems_.push_back(At(ev.opcode, ev.offset) + ": not right after a chunk");
        break;
      case Event::Kind::kAttachment:
        ++st_.attachment_count;
        found_.attachment_indexes.push_back(AttachmentIndexOf(ev));
        break;
      case Event::Kind::kMetadata:
        ++st_.metadata_count;
        found_.metadata_indexes.push_back(
            MetadataIndex{ev.offset, ev.length, ParseMetadata(ev.content).name});
        break;
      case Event::Kind::kDataEnd:
        data_end_at_ = ev.offset;
        data_section_crc_ = ParseDataEnd(ev.content).data_section_crc;
        break;
      case Event::Kind::kFooter:
        problems_.push_back("no Data End record before the Footer");
        break;
      default:
        problems_.push_back(At(ev.opcode, ev.offset) + ": not expected in the data section");
        break;
    }
  }

  void FinishChunk() {
    if (!open_) return;
    found_.chunk_indexes.push_back(check::CheckChunk(*open_, problems_));
    open_.reset();
  }

  check::Problems& problems_;
  Statistics st_;
  Contents found_;
  std::optional<check::ChunkFound> open_;  // the chunk whose message indexes may follow
  std::optional<std::uint64_t> data_end_at_;
  std::uint32_t data_section_crc_ = 0;
};

}  // namespace

std::vector<std::string> McapReader::Check() {
  State& s = *s_;
  check::Problems problems;
  if (s.open_stop) {
    problems.push_back(s.open_stop->ToString());
    return problems;
  }
  Walker w = s.MakeWalker();
  Event ev;
  DataSectionAudit audit(problems);
  while (w.Next(ev)) audit.Add(ev);
  const Contents data = audit.Finish(w);
  if (audit.data_end_at()) {
    check::CheckDataSectionCrc(*s.src, *audit.data_end_at(), audit.data_section_crc(), problems);
  }
  if (!s.footer) {
    problems.push_back("no valid Footer and closing magic: " + s.summary_problem);
    return problems;
  }
  if (s.footer->summary_start == 0) return problems;
  if (!s.has_summary) {
    problems.push_back("summary: " + s.summary_problem);
    return problems;
  }
  if (audit.data_end_at() &&
      *audit.data_end_at() + kRecordPrefixSize + 4 != s.footer->summary_start) {
    problems.push_back("the summary does not start right after the Data End record");
  }
  check::CheckSummaryContents(s.summary, data, problems);
  check::CheckSummaryGroups(s.summary_records, s.summary_offsets, problems);
  return problems;
}

}  // namespace iac::mcap
