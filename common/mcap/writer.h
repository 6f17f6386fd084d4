// An MCAP writer (https://mcap.dev/spec, version 0): schemas, channels and
// messages, optionally in chunks (zstd or uncompressed) each followed by its
// message indexes, attachments and metadata; then Data End, a summary
// (schemas, channels, statistics, chunk/attachment/metadata indexes), the
// summary offsets, the footer and the closing magic. See docs/mcap.md.
//
// Crash safety: every chunk is handed to the OS, with its message indexes,
// as soon as it closes, so a file cut at any point (SIGKILL, full disk)
// still reads up to its last complete chunk (McapReader recovers it).
//
// Not thread-safe: one thread writes (the recorder serialises its samples).
#pragma once

#include <chrono>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/mcap/crc32.h"
#include "common/mcap/io.h"
#include "common/mcap/records.h"

namespace iac::mcap {

class ZstdCompressor;

enum class Compression { kNone, kZstd };

struct WriterOptions {
  std::string profile;          // Header.profile ("" : no well-known profile)
  std::string library = "iac";  // Header.library
  // Messages, schemas and channels in Chunk records (otherwise written
  // straight into the data section, unindexed).
  bool chunked = true;
  // A chunk closes once its uncompressed records reach this many bytes.
  std::uint64_t chunk_size = std::uint64_t{1} << 20;
  Compression compression = Compression::kZstd;
  int zstd_level = 1;  // fast; 3 is zstd's default
  // CRC-32 of each chunk's uncompressed records, of each attachment, of the
  // whole data section (in Data End) and of the summary (in the Footer).
  bool crcs = true;
  // Summary section (schemas, channels, statistics, indexes) at Close().
  bool summary = true;
  // When a Write() finds the last flush older than this, the open chunk is
  // closed and everything buffered is handed to the OS: the most a SIGKILL
  // can lose while messages keep coming. Zero: only when a chunk fills (and
  // when the caller calls Flush()). An idle writer flushes nothing by itself.
  std::chrono::steady_clock::duration flush_period = std::chrono::seconds(1);
  // At most this often (on a flush) the file is also fsync'ed; zero: only
  // at Close() (if sync_on_close).
  std::chrono::steady_clock::duration sync_period = std::chrono::seconds(0);
  bool sync_on_close = true;
};

class McapWriter {
 public:
  // Writes the magic and the Header to `sink` at once.
  McapWriter(std::unique_ptr<Sink> sink, WriterOptions options = {});
  // Creates or truncates `path` (a FileSink).
  static std::unique_ptr<McapWriter> Create(const std::filesystem::path& path,
                                            WriterOptions options = {});
  // Closes the file if Close() was not called; errors are lost then.
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Registers a schema (e.g. name "iac_msgs::Transition", encoding "omgidl",
  // data = the IDL text) and returns its id (1, 2, ...). An identical schema
  // registered before returns the same id.
  std::uint16_t AddSchema(const std::string& name, const std::string& encoding, ByteSpan data);
  std::uint16_t AddSchema(const std::string& name, const std::string& encoding,
                          const std::string& data);
  // Registers a channel on `topic` and returns its id (1, 2, ...).
  // `schema_id` is 0 (no schema) or an id from AddSchema; throws
  // std::invalid_argument otherwise.
  std::uint16_t AddChannel(std::uint16_t schema_id, const std::string& topic,
                           const std::string& message_encoding, const KeyValueMap& metadata = {});

  // Appends a message on a channel from AddChannel (std::invalid_argument
  // otherwise). `data` is copied.
  void Write(const Message& message);
  // Attachments and metadata go into the data section outside any chunk.
  void WriteAttachment(const Attachment& attachment);
  void WriteMetadata(const Metadata& metadata);

  // Closes the open chunk (if any) and hands everything to the OS.
  void Flush();
  // Flush() and fsync.
  void Sync();
  // Closes the open chunk, writes Data End, the summary, the footer and the
  // magic, then closes the sink. Further calls do nothing.
  void Close();

  // After a sink failure (failed()): cuts the file back to where the last
  // Flush that succeeded left it (every chunk before it complete, with its
  // message indexes), forgets what came after (records, chunk, schemas,
  // channels, statistics) and makes the writer usable again, so that Close()
  // can still end the file with its summary (docs/mcap.md, "A full disk").
  // Throws McapError, and stays failed, when nothing was flushed yet or the
  // sink cannot be cut back.
  void RewindToLastFlush();
  // Closes the sink as it is, without Data End or summary (a reader finds
  // the file cut short after its last record); for a writer that cannot
  // Close() (after RewindToLastFlush: a file that ends at its last flush).
  // Further calls do nothing; errors are dropped.
  void Abandon();

  // Statistics of what was written so far (the open chunk included).
  const Statistics& statistics() const { return stats_; }
  // Bytes handed to the sink so far (the file offset of the next record).
  std::uint64_t bytes_written() const { return offset_; }
  // Uncompressed bytes waiting in the open chunk.
  std::uint64_t pending_chunk_bytes() const { return chunk_.size(); }
  const std::vector<ChunkIndex>& chunk_indexes() const { return chunk_indexes_; }
  const std::vector<Schema>& schemas() const { return schemas_; }
  const std::vector<Channel>& channels() const { return channels_; }
  // True once a sink error made the writer unusable; every call then
  // throws McapError with the first error.
  bool failed() const { return state_ == State::kFailed; }

 private:
  enum class State { kOpen, kClosed, kFailed };

  void CheckOpen() const;
  [[noreturn]] void Fail(const std::exception& e);
  void Emit(ByteSpan bytes);
  void CloseChunk();
  void MaybeFlush();
  void FlushSink();
  void WriteSummaryAndFooter();

  std::unique_ptr<Sink> sink_;
  WriterOptions opt_;
  State state_ = State::kOpen;
  std::string failure_;
  std::uint64_t offset_ = 0;
  Crc32 data_crc_;
  std::vector<std::uint8_t> scratch_;

  // The open chunk.
  std::vector<std::uint8_t> chunk_;
  Timestamp chunk_start_ = 0;
  Timestamp chunk_end_ = 0;
  bool chunk_has_messages_ = false;
  std::vector<std::vector<std::pair<Timestamp, std::uint64_t>>> index_;  // by channel id
  std::vector<std::uint16_t> chunk_channels_;  // channels with messages in the open chunk
  std::vector<std::uint8_t> compressed_;
  std::unique_ptr<ZstdCompressor> zstd_;

  // For the summary.
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<AttachmentIndex> attachment_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
  Statistics stats_;

  // What the writer had written when the last flush succeeded.
  struct Flushed {
    std::uint64_t offset = 0;
    Crc32 data_crc;
    Statistics stats;
    std::size_t schemas = 0, channels = 0, chunks = 0, attachments = 0, metadata = 0;
  };
  std::optional<Flushed> flushed_;

  std::chrono::steady_clock::time_point last_flush_;
  std::chrono::steady_clock::time_point last_sync_;
};

}  // namespace iac::mcap
