#include "common/mcap/writer.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "common/mcap/compression.h"

namespace iac::mcap {
namespace {

constexpr std::size_t kMaxIds = std::numeric_limits<std::uint16_t>::max();

}  // namespace

McapWriter::McapWriter(std::unique_ptr<Sink> sink, WriterOptions options)
    : sink_(std::move(sink)), opt_(std::move(options)) {
  if (!sink_) throw std::invalid_argument("McapWriter: null sink");
  if (opt_.chunked && opt_.compression == Compression::kZstd) {
    zstd_ = std::make_unique<ZstdCompressor>(opt_.zstd_level);
  }
  index_.resize(1);
  last_flush_ = last_sync_ = std::chrono::steady_clock::now();
  Emit(kMagic);
  scratch_.clear();
  AppendHeader(scratch_, Header{opt_.profile, opt_.library});
  Emit(scratch_);
}

std::unique_ptr<McapWriter> McapWriter::Create(const std::filesystem::path& path,
                                               WriterOptions options) {
  return std::make_unique<McapWriter>(std::make_unique<FileSink>(path), std::move(options));
}

McapWriter::~McapWriter() {
  if (state_ == State::kOpen) {
    try {
      Close();
    } catch (const std::exception&) {
      // Nothing to report to from a destructor; call Close() to see errors.
    }
  }
}

void McapWriter::CheckOpen() const {
  if (state_ == State::kFailed) throw McapError("MCAP writer failed earlier: " + failure_);
  if (state_ == State::kClosed) throw McapError("MCAP writer is closed");
}

void McapWriter::Fail(const std::exception& e) {
  if (state_ != State::kFailed) {
    state_ = State::kFailed;
    failure_ = e.what();
  }
  throw McapError("MCAP writer: " + failure_);
}

void McapWriter::Emit(ByteSpan bytes) {
  if (opt_.crcs) data_crc_.Update(bytes);
  try {
    sink_->Write(bytes);
  } catch (const std::exception& e) {
    Fail(e);
  }
  offset_ += bytes.size();
}

std::uint16_t McapWriter::AddSchema(const std::string& name, const std::string& encoding,
                                    const std::string& data) {
  return AddSchema(name, encoding,
                   ByteSpan(reinterpret_cast<const std::uint8_t*>(data.data()), data.size()));
}

std::uint16_t McapWriter::AddSchema(const std::string& name, const std::string& encoding,
                                    ByteSpan data) {
  CheckOpen();
  for (const Schema& s : schemas_) {
    if (s.name == name && s.encoding == encoding && std::ranges::equal(s.data, data)) return s.id;
  }
  if (schemas_.size() >= kMaxIds)
    throw std::invalid_argument("McapWriter: more than 65535 schemas");
  Schema s;
  s.id = static_cast<std::uint16_t>(schemas_.size() + 1);
  s.name = name;
  s.encoding = encoding;
  s.data.assign(data.begin(), data.end());
  if (opt_.chunked) {
    AppendSchema(chunk_, s);
  } else {
    scratch_.clear();
    AppendSchema(scratch_, s);
    Emit(scratch_);
  }
  schemas_.push_back(std::move(s));
  stats_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  return schemas_.back().id;
}

std::uint16_t McapWriter::AddChannel(std::uint16_t schema_id, const std::string& topic,
                                     const std::string& message_encoding,
                                     const KeyValueMap& metadata) {
  CheckOpen();
  if (schema_id > schemas_.size()) {
    throw std::invalid_argument("McapWriter: channel " + topic + " refers to unknown schema " +
                                std::to_string(schema_id));
  }
  if (channels_.size() >= kMaxIds)
    throw std::invalid_argument("McapWriter: more than 65535 channels");
  Channel c;
  c.id = static_cast<std::uint16_t>(channels_.size() + 1);
  c.schema_id = schema_id;
  c.topic = topic;
  c.message_encoding = message_encoding;
  c.metadata = metadata;
  if (opt_.chunked) {
    AppendChannel(chunk_, c);
  } else {
    scratch_.clear();
    AppendChannel(scratch_, c);
    Emit(scratch_);
  }
  channels_.push_back(std::move(c));
  index_.resize(channels_.size() + 1);
  stats_.channel_count = static_cast<std::uint32_t>(channels_.size());
  stats_.channel_message_counts[channels_.back().id] = 0;
  return channels_.back().id;
}

void McapWriter::Write(const Message& m) {
  CheckOpen();
  if (m.channel_id == 0 || m.channel_id > channels_.size()) {
    throw std::invalid_argument("McapWriter: message on unknown channel " +
                                std::to_string(m.channel_id));
  }
  stats_.CountMessage(m.channel_id, m.log_time);

  if (opt_.chunked) {
    const std::uint64_t at = chunk_.size();
    AppendMessage(chunk_, m);
    auto& idx = index_[m.channel_id];
    if (idx.empty()) chunk_channels_.push_back(m.channel_id);
    idx.emplace_back(m.log_time, at);
    if (!chunk_has_messages_) {
      chunk_start_ = chunk_end_ = m.log_time;
      chunk_has_messages_ = true;
    } else {
      chunk_start_ = std::min(chunk_start_, m.log_time);
      chunk_end_ = std::max(chunk_end_, m.log_time);
    }
    if (chunk_.size() >= opt_.chunk_size) CloseChunk();
  } else {
    scratch_.clear();
    AppendMessage(scratch_, m);
    Emit(scratch_);
  }
  if (opt_.flush_period.count() > 0 &&
      std::chrono::steady_clock::now() - last_flush_ >= opt_.flush_period) {
    Flush();
  }
}

void McapWriter::WriteAttachment(const Attachment& a) {
  CheckOpen();
  AttachmentIndex ai;
  ai.offset = offset_;
  scratch_.clear();
  AppendAttachment(scratch_, a, opt_.crcs);
  ai.length = scratch_.size();
  ai.log_time = a.log_time;
  ai.create_time = a.create_time;
  ai.data_size = a.data.size();
  ai.name = a.name;
  ai.media_type = a.media_type;
  Emit(scratch_);
  attachment_indexes_.push_back(std::move(ai));
  ++stats_.attachment_count;
}

void McapWriter::WriteMetadata(const Metadata& md) {
  CheckOpen();
  MetadataIndex mi;
  mi.offset = offset_;
  scratch_.clear();
  AppendMetadata(scratch_, md);
  mi.length = scratch_.size();
  mi.name = md.name;
  Emit(scratch_);
  metadata_indexes_.push_back(std::move(mi));
  ++stats_.metadata_count;
}

void McapWriter::CloseChunk() {
  if (chunk_.empty()) return;
  ChunkView cv;
  cv.message_start_time = chunk_has_messages_ ? chunk_start_ : 0;
  cv.message_end_time = chunk_has_messages_ ? chunk_end_ : 0;
  cv.uncompressed_size = chunk_.size();
  cv.uncompressed_crc = opt_.crcs ? ComputeCrc32(chunk_) : 0;
  ByteSpan records = chunk_;
  if (zstd_) {
    zstd_->Compress(chunk_, compressed_);
    records = compressed_;
    cv.compression = "zstd";
  }

  ChunkIndex ci;
  ci.message_start_time = cv.message_start_time;
  ci.message_end_time = cv.message_end_time;
  ci.chunk_start_offset = offset_;
  scratch_.clear();
  AppendChunkPrefix(scratch_, cv, records.size());
  ci.chunk_length = scratch_.size() + records.size();
  Emit(scratch_);
  Emit(records);

  // One Message Index per channel that has messages in the chunk.
  std::sort(chunk_channels_.begin(), chunk_channels_.end());
  scratch_.clear();
  const std::uint64_t index_start = offset_;
  for (const std::uint16_t ch : chunk_channels_) {
    ci.message_index_offsets[ch] = index_start + scratch_.size();
    MessageIndex mi{ch, std::move(index_[ch])};
    AppendMessageIndex(scratch_, mi);
    index_[ch] = std::move(mi.records);
    index_[ch].clear();
  }
  ci.message_index_length = scratch_.size();
  Emit(scratch_);

  ci.compression = cv.compression;
  ci.compressed_size = records.size();
  ci.uncompressed_size = cv.uncompressed_size;
  chunk_indexes_.push_back(std::move(ci));
  ++stats_.chunk_count;

  chunk_.clear();
  chunk_channels_.clear();
  chunk_has_messages_ = false;
  FlushSink();
}

void McapWriter::FlushSink() {
  const auto now = std::chrono::steady_clock::now();
  try {
    sink_->Flush();
    flushed_ = Flushed{offset_,
                       data_crc_,
                       stats_,
                       schemas_.size(),
                       channels_.size(),
                       chunk_indexes_.size(),
                       attachment_indexes_.size(),
                       metadata_indexes_.size()};
    if (opt_.sync_period.count() > 0 && now - last_sync_ >= opt_.sync_period) {
      sink_->Sync();
      last_sync_ = now;
    }
  } catch (const std::exception& e) {
    Fail(e);
  }
  last_flush_ = now;
}

void McapWriter::Flush() {
  CheckOpen();
  CloseChunk();
  FlushSink();
}

void McapWriter::Sync() {
  Flush();
  try {
    sink_->Sync();
  } catch (const std::exception& e) {
    Fail(e);
  }
  last_sync_ = std::chrono::steady_clock::now();
}

void McapWriter::RewindToLastFlush() {
  if (state_ != State::kFailed) throw McapError("MCAP writer: nothing failed, nothing to rewind");
  if (!flushed_) throw McapError("MCAP writer: nothing was flushed before: " + failure_);
  try {
    sink_->TruncateTo(flushed_->offset);
  } catch (const std::exception& e) {
    throw McapError("MCAP writer: cannot cut back to the last flush: " + std::string(e.what()));
  }
  const Flushed& f = *flushed_;
  offset_ = f.offset;
  data_crc_ = f.data_crc;
  stats_ = f.stats;
  schemas_.resize(f.schemas);
  channels_.resize(f.channels);
  chunk_indexes_.resize(f.chunks);
  attachment_indexes_.resize(f.attachments);
  metadata_indexes_.resize(f.metadata);
  chunk_.clear();
  chunk_channels_.clear();
  chunk_has_messages_ = false;
  index_.assign(channels_.size() + 1, {});
  state_ = State::kOpen;
  failure_.clear();
}

void McapWriter::Abandon() {
  if (state_ == State::kClosed) return;
  try {
    sink_->Close();
  } catch (const std::exception&) {
    // Nothing more can be done with this file.
  }
  state_ = State::kClosed;
}

void McapWriter::Close() {
  if (state_ == State::kClosed) return;
  if (state_ == State::kFailed) {
    try {
      sink_->Close();
    } catch (const std::exception&) {
      // The first error is the one worth reporting.
    }
    CheckOpen();
  }
  CloseChunk();
  scratch_.clear();
  AppendDataEnd(scratch_, DataEnd{opt_.crcs ? data_crc_.value() : 0u});
  Emit(scratch_);
  WriteSummaryAndFooter();
  try {
    if (opt_.sync_on_close) sink_->Sync();
    sink_->Close();
  } catch (const std::exception& e) {
    Fail(e);
  }
  state_ = State::kClosed;
}

void McapWriter::WriteSummaryAndFooter() {
  std::vector<std::uint8_t> s;
  if (!opt_.summary) {
    AppendFooter(s, Footer{});
    s.insert(s.end(), kMagic.begin(), kMagic.end());
    Emit(s);
    return;
  }
  const std::uint64_t summary_start = offset_;
  std::vector<SummaryOffset> groups;
  auto group = [&](Opcode op, auto&& append_all) {
    const std::size_t at = s.size();
    append_all();
    if (s.size() > at) {
      groups.push_back(
          SummaryOffset{static_cast<std::uint8_t>(op), summary_start + at, s.size() - at});
    }
  };
  group(Opcode::kSchema, [&] {
    for (const Schema& x : schemas_) AppendSchema(s, x);
  });
  group(Opcode::kChannel, [&] {
    for (const Channel& x : channels_) AppendChannel(s, x);
  });
  group(Opcode::kStatistics, [&] { AppendStatistics(s, stats_); });
  group(Opcode::kChunkIndex, [&] {
    for (const ChunkIndex& x : chunk_indexes_) AppendChunkIndex(s, x);
  });
  group(Opcode::kAttachmentIndex, [&] {
    for (const AttachmentIndex& x : attachment_indexes_) AppendAttachmentIndex(s, x);
  });
  group(Opcode::kMetadataIndex, [&] {
    for (const MetadataIndex& x : metadata_indexes_) AppendMetadataIndex(s, x);
  });
  const std::uint64_t summary_offset_start = summary_start + s.size();
  for (const SummaryOffset& g : groups) AppendSummaryOffset(s, g);
  AppendFooter(s, Footer{summary_start, summary_offset_start, 0});
  if (opt_.crcs) {
    // From the summary's first byte through the footer's summary_offset_start.
    const std::uint32_t crc = ComputeCrc32(ByteSpan(s).first(s.size() - 4));
    for (std::size_t i = 0; i < 4; ++i)
      s[s.size() - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  }
  s.insert(s.end(), kMagic.begin(), kMagic.end());
  Emit(s);
}

}  // namespace iac::mcap
