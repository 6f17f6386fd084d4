// Shared by the MCAP tests: sample files written with fixed seeds, and the
// messages a reader is expected to give back.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "common/mcap/conventions.h"
#include "common/mcap/reader.h"
#include "common/mcap/writer.h"

namespace iac::mcap::testing {

// A message as the test wrote it, and the file offset at which the record
// holding it (its chunk, or the message record itself) is complete.
struct Msg {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  Timestamp log_time = 0;
  Timestamp publish_time = 0;
  std::vector<std::uint8_t> data;
  std::uint64_t complete_at = 0;
  bool operator==(const Msg& o) const {
    return channel_id == o.channel_id && sequence == o.sequence && log_time == o.log_time &&
           publish_time == o.publish_time && data == o.data;
  }
};

struct Sample {
  std::vector<std::uint8_t> bytes;
  std::vector<Msg> messages;
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::vector<Attachment> attachments;
  std::vector<Metadata> metadata;
  Statistics statistics;  // the writer's
  std::vector<ChunkIndex> chunk_indexes;
};

inline const char* kTransitionIdl =
    "module iac { module msg {\n"
    "  @appendable struct Transition {\n"
    "    @key string run_id;\n"
    "    uint64 step;\n"
    "    sequence<float> sensori_motor;\n"
    "    sequence<float> next_sensors;\n"
    "  };\n"
    "}; };\n";

inline const char* kProgressIdl =
    "module iac { module msg {\n"
    "  @appendable struct LearningProgress { @key string run_id; uint64 step; @key uint32 region; "
    "double lp; };\n"
    "}; };\n";

// Deterministic (seeded) default options with no time-based flushing, so
// chunk boundaries depend only on the data.
inline WriterOptions TestOptions(bool chunked, Compression compression, std::uint64_t chunk_size) {
  WriterOptions o;
  o.chunked = chunked;
  o.compression = compression;
  o.chunk_size = chunk_size;
  o.flush_period = std::chrono::seconds(0);
  o.sync_on_close = false;
  return o;
}

// Adds the sample's two schemas (the first one twice: one id) and three
// channels (QoS in the first one's metadata, none on the third, which has no
// schema); returns the channel ids.
inline std::array<std::uint16_t, 3> AddSampleChannels(McapWriter& w) {
  const std::string idl(kSchemaEncodingOmgIdl);
  const std::string cdr(kMessageEncodingCdr);
  const std::uint16_t s1 = w.AddSchema("iac::msg::Transition", idl, kTransitionIdl);
  const std::uint16_t s2 = w.AddSchema("iac::msg::LearningProgress", idl, kProgressIdl);
  const std::uint16_t again = w.AddSchema("iac::msg::Transition", idl, kTransitionIdl);
  if (again != s1) throw std::logic_error("schema not deduplicated");
  namespace key = channel_key;
  const KeyValueMap qos = {{std::string(key::kReliability), "reliable"},
                           {std::string(key::kDurability), "volatile"},
                           {std::string(key::kHistory), "keep_last"},
                           {std::string(key::kHistoryDepth), "16"},
                           {std::string(key::kTypeName), "iac::msg::Transition"}};
  const std::uint16_t c1 = w.AddChannel(s1, "iac/transition", cdr, qos);
  const std::uint16_t c2 = w.AddChannel(s2, "iac/learning_progress", cdr,
                                        {{std::string(key::kDurability), "transient_local"}});
  const std::uint16_t c3 = w.AddChannel(0, "iac/raw", cdr, {});
  return {c1, c2, c3};
}

// Writes an attachment (the experiment config) and a metadata record at
// time `t`, and notes them in `s`.
inline void WriteSampleExtras(McapWriter& w, Timestamp t, Sample& s) {
  Attachment a;
  a.log_time = t;
  a.create_time = t - 5;
  a.name = "experiment.json";
  a.media_type = "application/json";
  const std::string json = R"({"world":"toy_room","seed":1})";
  a.data.assign(json.begin(), json.end());
  w.WriteAttachment(a);
  s.attachments.push_back(a);
  Metadata md{"iac.run", {{"run_id", "test-run"}, {"missed_samples", "0"}}};
  w.WriteMetadata(md);
  s.metadata.push_back(md);
}

// Marks the messages from `closed` on as complete at the end of the
// writer's last chunk; returns the new count of messages in closed chunks.
inline std::size_t MarkCompleteAtLastChunk(const McapWriter& w, Sample& s, std::size_t closed) {
  const ChunkIndex& ci = w.chunk_indexes().back();
  for (; closed < s.messages.size(); ++closed)
    s.messages[closed].complete_at = ci.chunk_start_offset + ci.chunk_length;
  return closed;
}

// Writes a sample file: two schemas, three channels (one without schema,
// QoS in the metadata), `n` messages with random sizes (some empty, one
// bigger than a chunk), and with `extras` an attachment and a metadata
// record in the middle.
inline Sample WriteSample(const WriterOptions& options, int n, std::uint64_t seed,
                          bool extras = true) {
  Sample s;
  auto sink = std::make_unique<MemorySink>();
  MemorySink* mem = sink.get();
  McapWriter w(std::move(sink), options);
  std::mt19937_64 rng(seed);
  const std::array<std::uint16_t, 3> ids = AddSampleChannels(w);
  std::uint32_t seq[4] = {0, 0, 0, 0};
  Timestamp t = 1714564800000000000ull;  // 2024-05-01T12:00:00Z
  std::size_t closed = 0;                // messages in closed chunks
  std::uint64_t chunks = 0;
  for (int i = 0; i < n; ++i) {
    Msg m;
    m.channel_id = ids[rng() % 3];
    m.sequence = ++seq[m.channel_id];
    t += 1000 + rng() % 5000000;
    m.log_time = t;
    m.publish_time = t - rng() % 100000;
    std::size_t size = rng() % 7 == 0 ? 0 : static_cast<std::size_t>(rng() % 300);
    if (i == n / 2) size = static_cast<std::size_t>(options.chunk_size + 100);
    m.data.resize(size);
    for (auto& b : m.data) b = static_cast<std::uint8_t>(rng() % 16);  // compressible
    w.Write(Message{m.channel_id, m.sequence, m.log_time, m.publish_time, m.data});
    s.messages.push_back(std::move(m));
    if (!options.chunked) {
      s.messages.back().complete_at = w.bytes_written();
    } else if (w.statistics().chunk_count != chunks) {
      chunks = w.statistics().chunk_count;
      closed = MarkCompleteAtLastChunk(w, s, closed);
    }
    if (extras && i == n / 3) WriteSampleExtras(w, t, s);
  }
  w.Close();
  if (options.chunked && closed < s.messages.size()) MarkCompleteAtLastChunk(w, s, closed);
  s.bytes = mem->data();
  s.schemas = w.schemas();
  s.channels = w.channels();
  s.statistics = w.statistics();
  s.chunk_indexes = w.chunk_indexes();
  return s;
}

// Every message the reader yields, and how its scan ended.
inline std::vector<Msg> ReadAll(McapReader& r, ScanStatus* status = nullptr) {
  std::vector<Msg> out;
  MessageCursor c = r.Messages();
  while (c.Next()) {
    const MessageView& v = c.message();
    Msg m;
    m.channel_id = v.message.channel_id;
    m.sequence = v.message.sequence;
    m.log_time = v.message.log_time;
    m.publish_time = v.message.publish_time;
    m.data.assign(v.message.data.begin(), v.message.data.end());
    m.complete_at = v.record_offset + v.record_length;
    out.push_back(std::move(m));
  }
  if (status != nullptr) *status = c.status();
  return out;
}

inline std::vector<std::uint8_t> Prefix(const std::vector<std::uint8_t>& b, std::size_t n) {
  return std::vector<std::uint8_t>(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(n));
}

}  // namespace iac::mcap::testing
