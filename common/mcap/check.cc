#include "common/mcap/check.h"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <set>
#include <sstream>

#include "common/mcap/crc32.h"

namespace iac::mcap::check {
namespace {

constexpr std::uint64_t kCrcBlock = std::uint64_t{1} << 20;

// The smallest and largest log time of the chunk's messages (0/0: none).
std::pair<Timestamp, Timestamp> MessageSpan(const ChunkFound& chunk) {
  Timestamp lo = 0, hi = 0;
  bool any = false;
  for (const auto& [ch, list] : chunk.messages) {
    for (const auto& [t, off] : list) {
      lo = any ? std::min(lo, t) : t;
      hi = any ? std::max(hi, t) : t;
      any = true;
    }
  }
  return {lo, hi};
}

void CheckChunkTimes(const ChunkFound& chunk, const std::string& where, Problems& problems) {
  const auto [lo, hi] = MessageSpan(chunk);
  const ChunkIndex& ci = chunk.index;
  if (ci.message_start_time != lo || ci.message_end_time != hi) {
    problems.push_back(where + ": message_start_time/end_time " +
                       std::to_string(ci.message_start_time) + "/" +
                       std::to_string(ci.message_end_time) + " but its messages span " +
                       std::to_string(lo) + "/" + std::to_string(hi));
  }
}

void CheckMessageIndexes(const ChunkFound& chunk, const std::string& where, Problems& problems) {
  for (const auto& [ch, list] : chunk.messages) {
    const auto it = chunk.indexes.find(ch);
    if (it == chunk.indexes.end()) {
      problems.push_back(where + ": no Message Index for channel " + std::to_string(ch));
      continue;
    }
    auto a = list;
    auto b = it->second.records;
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    if (a != b) {
      problems.push_back(where + ": the Message Index of channel " + std::to_string(ch) +
                         " does not match its messages");
    }
  }
  for (const auto& [ch, mi] : chunk.indexes) {
    if (!chunk.messages.contains(ch)) {
      problems.push_back(where + ": Message Index for channel " + std::to_string(ch) +
                         ", which has no message in it");
    }
  }
}

void CheckChunkIndexes(const std::vector<ChunkIndex>& summary, const std::vector<ChunkIndex>& data,
                       Problems& problems) {
  if (summary.size() != data.size()) {
    problems.push_back("summary has " + std::to_string(summary.size()) + " chunk indexes for " +
                       std::to_string(data.size()) + " chunks");
    return;
  }
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (!(summary[i] == data[i])) {
      problems.push_back("Chunk Index " + std::to_string(i) +
                         " does not match the chunk at offset " +
                         std::to_string(data[i].chunk_start_offset));
    }
  }
}

}  // namespace

std::string Hex32(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08" PRIx32, v);
  return b;
}

std::string At(std::uint8_t opcode, std::uint64_t offset) {
  return OpcodeName(opcode) + " record at offset " + std::to_string(offset);
}

ChunkIndex CheckChunk(const ChunkFound& chunk, Problems& problems) {
  const std::string where = "Chunk at offset " + std::to_string(chunk.index.chunk_start_offset);
  CheckChunkTimes(chunk, where, problems);
  CheckMessageIndexes(chunk, where, problems);
  ChunkIndex ci = chunk.index;
  ci.message_index_length =
      chunk.index_end == 0 ? 0 : chunk.index_end - (ci.chunk_start_offset + ci.chunk_length);
  return ci;
}

void CheckDataSectionCrc(Source& src, std::uint64_t data_end_at, std::uint32_t stored,
                         Problems& problems) {
  if (stored == 0) return;
  Crc32 crc;
  std::vector<std::uint8_t> block(static_cast<std::size_t>(std::min(kCrcBlock, data_end_at)));
  for (std::uint64_t at = 0; at < data_end_at;) {
    const std::uint64_t n = std::min<std::uint64_t>(block.size(), data_end_at - at);
    src.ReadAt(at, std::span<std::uint8_t>(block.data(), static_cast<std::size_t>(n)));
    crc.Update(ByteSpan(block.data(), static_cast<std::size_t>(n)));
    at += n;
  }
  if (crc.value() != stored) {
    problems.push_back("data section CRC mismatch (Data End says " + Hex32(stored) + ", computed " +
                       Hex32(crc.value()) + ")");
  }
}

std::string DescribeStatisticsDifference(const Statistics& a, const Statistics& st) {
  std::ostringstream d;
  d << "summary statistics differ from the data: messages " << a.message_count << " vs "
    << st.message_count << ", schemas " << a.schema_count << " vs " << st.schema_count
    << ", channels " << a.channel_count << " vs " << st.channel_count << ", attachments "
    << a.attachment_count << " vs " << st.attachment_count << ", metadata " << a.metadata_count
    << " vs " << st.metadata_count << ", chunks " << a.chunk_count << " vs " << st.chunk_count
    << ", times " << a.message_start_time << "-" << a.message_end_time << " vs "
    << st.message_start_time << "-" << st.message_end_time << ", per-channel counts "
    << (a.channel_message_counts == st.channel_message_counts ? "equal" : "differ");
  return d.str();
}

void CheckSummaryContents(const Contents& summary, const Contents& data, Problems& problems) {
  if (!summary.statistics) {
    problems.push_back("the summary has no Statistics record");
  } else if (!(*summary.statistics == *data.statistics)) {
    problems.push_back(DescribeStatisticsDifference(*summary.statistics, *data.statistics));
  }
  if (summary.schemas != data.schemas) {
    problems.push_back("summary schemas differ from the data section's");
  }
  if (summary.channels != data.channels) {
    problems.push_back("summary channels differ from the data section's");
  }
  CheckChunkIndexes(summary.chunk_indexes, data.chunk_indexes, problems);
  if (summary.attachment_indexes != data.attachment_indexes) {
    problems.push_back("attachment indexes do not match the attachments");
  }
  if (summary.metadata_indexes != data.metadata_indexes) {
    problems.push_back("metadata indexes do not match the metadata records");
  }
}

void CheckSummaryGroups(const std::vector<RecordRef>& records,
                        const std::vector<SummaryOffset>& offsets, Problems& problems) {
  std::set<std::uint8_t> seen;
  std::uint8_t last = 0;
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> groups;  // opcode -> [start, end)
  for (const RecordRef& r : records) {
    if (r.opcode == static_cast<std::uint8_t>(Opcode::kSummaryOffset)) continue;
    if (r.opcode != last && seen.contains(r.opcode)) {
      problems.push_back(At(r.opcode, r.offset) + ": summary records are not grouped by opcode");
    }
    seen.insert(r.opcode);
    last = r.opcode;
    auto [it, fresh] = groups.try_emplace(r.opcode, r.offset, r.offset + r.length);
    if (!fresh) it->second.second = r.offset + r.length;
  }
  if (offsets.size() != groups.size()) {
    problems.push_back("summary has " + std::to_string(groups.size()) + " groups but " +
                       std::to_string(offsets.size()) + " Summary Offset records");
  }
  for (const SummaryOffset& so : offsets) {
    const auto it = groups.find(so.group_opcode);
    if (it == groups.end() || it->second.first != so.group_start ||
        it->second.second - it->second.first != so.group_length) {
      problems.push_back("the Summary Offset for " + OpcodeName(so.group_opcode) +
                         " does not match its group");
    }
  }
}

}  // namespace iac::mcap::check
