// The pieces of McapReader::Check (docs/mcap.md, "Crash safety and
// recovery"): each compares one part of an MCAP file with another and
// appends one sentence per problem it finds to a list. They work on what
// the reader has already parsed, so each can be tested on hand-built values.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/mcap/io.h"
#include "common/mcap/records.h"

namespace iac::mcap::check {

using Problems = std::vector<std::string>;

// "0x0000abcd": how CRCs are written in problems and scan statuses.
std::string Hex32(std::uint32_t v);
// "Chunk record at offset 1234": where a top-level record is.
std::string At(std::uint8_t opcode, std::uint64_t offset);

// The schemas, channels, statistics and indexes of a file: as its summary
// says, or as a scan of its data section finds them.
struct Contents {
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::optional<Statistics> statistics;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<MetadataIndex> metadata_indexes;
};

// A record of the summary section: its opcode, offset and whole length.
struct RecordRef {
  std::uint8_t opcode = 0;
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
};

// A chunk as the data section holds it: the index its record implies
// (times, offset, sizes, compression), the messages found in it, and the
// Message Index records that follow it.
struct ChunkFound {
  ChunkIndex index;
  // channel -> (log_time, offset of the Message record in the chunk's records)
  std::map<std::uint16_t, std::vector<std::pair<Timestamp, std::uint64_t>>> messages;
  std::map<std::uint16_t, MessageIndex> indexes;
  std::uint64_t index_end = 0;  // file offset after the last message index (0: none)
};

// Checks a chunk's message_start_time/end_time against its messages and its
// message indexes against its messages (one per channel with messages, none
// for another channel). Returns the chunk's index as a Chunk Index record
// should give it (message_index_length filled from `index_end`).
ChunkIndex CheckChunk(const ChunkFound& chunk, Problems& problems);

// Recomputes the CRC of the bytes [0, data_end_at) of `src` and compares it
// with `stored`, the Data End record's (not checked when 0).
void CheckDataSectionCrc(Source& src, std::uint64_t data_end_at, std::uint32_t stored,
                         Problems& problems);

// The sentence that says how two Statistics records differ (every count, the
// time span, whether the per-channel counts are equal).
std::string DescribeStatisticsDifference(const Statistics& summary, const Statistics& data);

// Checks the summary's statistics, schemas, channels and chunk, attachment
// and metadata indexes against those found in the data section (`data` has
// its statistics set).
void CheckSummaryContents(const Contents& summary, const Contents& data, Problems& problems);

// Checks that the summary's records are grouped by opcode and that the
// Summary Offset records cover exactly those groups.
void CheckSummaryGroups(const std::vector<RecordRef>& records,
                        const std::vector<SummaryOffset>& offsets, Problems& problems);

}  // namespace iac::mcap::check
