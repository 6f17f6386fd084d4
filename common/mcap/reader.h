// An MCAP reader (https://mcap.dev/spec, version 0) that survives damage.
//
// Opening checks the magic and the Header, then takes the fast path: the
// footer, the summary (CRC checked) and its statistics and indexes. Without
// a usable summary (a writer killed mid-file, a garbage tail, a bad CRC)
// schemas, channels and statistics come from a scan of the data section.
//
// Messages are always read by a scan of the data section in file order. A
// scan yields every message of every complete, valid record (chunk or
// top-level message) and stops cleanly at the first record that is cut
// short or corrupt, with a ScanStatus that says where and why. Nothing in a
// file can make it crash or allocate more than the file's size (plus the
// uncompressed chunk, bounded by ReaderOptions).
//
// Not thread-safe; views (message data) stay valid until the next call on
// the cursor they came from.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/mcap/io.h"
#include "common/mcap/records.h"

namespace iac::mcap {

struct ReaderOptions {
  // Largest record accepted (a chunk's compressed bytes, an attachment).
  std::uint64_t max_record_size = std::uint64_t{1} << 30;
  // Largest uncompressed chunk accepted.
  std::uint64_t max_chunk_size = std::uint64_t{1} << 30;
  // Largest summary section read (a bigger one is ignored: scan instead).
  std::uint64_t max_summary_size = std::uint64_t{256} << 20;
  // Check chunk, attachment and summary CRCs when the file has them.
  bool validate_crcs = true;
  // Read the summary when the file has one; false: always scan.
  bool use_summary = true;
};

// How a scan of the data section ended.
struct ScanStatus {
  enum class End {
    kComplete,   // reached Data End (or the Footer): nothing was lost
    kTruncated,  // the file ends before Data End, maybe inside a record
    kCorrupt,    // a record is invalid (bad length, CRC, field, compression)
  };
  End end = End::kComplete;
  std::uint64_t offset = 0;  // file offset of the record where the scan stopped
  std::string reason;        // e.g. "Chunk record at offset 1234: CRC mismatch ..."

  bool complete() const { return end == End::kComplete; }
  std::string ToString() const;
};

// A message read from the file; `data` views the reader's buffer.
struct MessageView {
  Message message;
  const Channel* channel = nullptr;  // never null: unknown channels stop the scan
  const Schema* schema = nullptr;    // null when the channel has no schema
  // The top-level record that holds the message: its Chunk, or the Message
  // record itself (offset and whole length, prefix included).
  std::uint64_t record_offset = 0;
  std::uint64_t record_length = 0;
};

class McapReader;

// Messages in file order: while (cursor.Next()) use(cursor.message());
// then cursor.status() says how the scan ended.
class MessageCursor {
 public:
  ~MessageCursor();
  MessageCursor(MessageCursor&&) noexcept;
  MessageCursor& operator=(MessageCursor&&) noexcept;

  bool Next();
  const MessageView& message() const { return view_; }
  const ScanStatus& status() const;

 private:
  friend class McapReader;
  struct Impl;
  explicit MessageCursor(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  MessageView view_;
};

// What `info FILE` shows.
struct TopicInfo {
  std::uint16_t channel_id = 0;
  std::string topic;
  std::string message_encoding;
  std::string schema_name;      // "" without a schema
  std::string schema_encoding;  // "" without a schema
  std::uint64_t message_count = 0;
  KeyValueMap metadata;  // the channel's metadata (the recorder puts the QoS here)
};

struct FileInfo {
  std::uint64_t file_size = 0;
  Header header;
  bool from_summary = false;    // false: recovered by a scan
  std::string summary_problem;  // why the summary was not used (empty if it was)
  ScanStatus scan;              // when scanned: where the data ends
  Statistics statistics;
  std::vector<TopicInfo> topics;                               // by channel id
  std::map<std::string, std::uint64_t> chunks_by_compression;  // "" for uncompressed
  std::uint64_t compressed_bytes = 0;                          // chunks' records fields
  std::uint64_t uncompressed_bytes = 0;
  std::vector<AttachmentIndex> attachments;
  std::vector<Metadata> metadata;  // every Metadata record (run id, missed samples, ...)
};

// Human-readable text of `info` (topics, types, counts, time span, ...).
std::string FormatInfo(const FileInfo& info);
// "2024-05-01T12:00:00.123456789Z (1714564800.123456789)"
std::string FormatTimestamp(Timestamp t);

class McapReader {
 public:
  // Throws McapError when the file cannot be read, is not MCAP (bad magic)
  // or its Header is corrupt. A file cut short anywhere, even inside the
  // magic or the Header, opens (with no messages).
  static McapReader Open(const std::filesystem::path& path, ReaderOptions options = {});
  static McapReader FromBytes(std::vector<std::uint8_t> bytes, ReaderOptions options = {});
  explicit McapReader(std::unique_ptr<Source> source, ReaderOptions options = {});
  ~McapReader();
  McapReader(McapReader&&) noexcept;
  McapReader& operator=(McapReader&&) noexcept;

  std::uint64_t file_size() const;
  const Header& header() const;
  // Whether the summary was read and is used; if not, why.
  bool has_summary() const;
  const std::string& summary_problem() const;
  // Footer, when the file ends with a valid one.
  const std::optional<Footer>& footer() const;

  // From the summary, or from a scan of the data section (done once, on
  // the first call that needs it).
  const std::map<std::uint16_t, Schema>& schemas();
  const std::map<std::uint16_t, Channel>& channels();
  const Statistics& statistics();
  const std::vector<ChunkIndex>& chunk_indexes();
  const std::vector<AttachmentIndex>& attachment_indexes();
  const std::vector<MetadataIndex>& metadata_indexes();
  // How the scan ended; a file with a summary is scanned only for this.
  const ScanStatus& scan_status();

  MessageCursor Messages();
  // Calls `fn` for every message in file order until it returns false;
  // returns how the scan ended.
  ScanStatus ForEachMessage(const std::function<bool(const MessageView&)>& fn);

  // Records read through the indexes (throw McapError on a bad record).
  std::vector<Metadata> ReadMetadata();
  std::vector<Attachment> ReadAttachments();

  FileInfo Info();

  // A deep consistency check of the whole file: every CRC (data section,
  // chunks, attachments, summary), each chunk's times against its messages,
  // message indexes against the chunk contents, chunk/attachment/metadata
  // indexes against the records, summary schemas and channels against the
  // data section, statistics against the messages, summary offsets against
  // the groups. Returns the problems found (empty: the file is sound).
  std::vector<std::string> Check();

 private:
  struct State;
  std::unique_ptr<State> s_;
  void EnsureScanned();
};

}  // namespace iac::mcap
