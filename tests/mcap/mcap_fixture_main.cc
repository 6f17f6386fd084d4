// Writes sample MCAP files with our writer, and next to each a JSON
// manifest of everything in it, for check_with_mcap_core.mjs to compare
// with what the independent reader @mcap/core finds.
//   mcap_fixture OUT_DIR
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/mcap/mcap_test_util.h"

namespace {

using iac::mcap::Compression;
using iac::mcap::testing::Sample;

std::string Hex(const std::vector<std::uint8_t>& b) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string s;
  s.reserve(b.size() * 2);
  for (const std::uint8_t x : b) {
    s += kHex[x >> 4];
    s += kHex[x & 0xF];
  }
  return s;
}

nlohmann::json Manifest(const Sample& s, const std::string& file, bool chunked,
                        const std::string& compression) {
  using nlohmann::json;
  json j;
  j["file"] = file;
  j["size"] = s.bytes.size();
  j["profile"] = "";
  j["library"] = "iac";
  j["chunked"] = chunked;
  j["compression"] = compression;
  j["schemas"] = json::array();
  for (const auto& x : s.schemas) {
    j["schemas"].push_back(
        {{"id", x.id}, {"name", x.name}, {"encoding", x.encoding}, {"data_hex", Hex(x.data)}});
  }
  j["channels"] = json::array();
  for (const auto& x : s.channels) {
    j["channels"].push_back({{"id", x.id},
                             {"schema_id", x.schema_id},
                             {"topic", x.topic},
                             {"message_encoding", x.message_encoding},
                             {"metadata", x.metadata}});
  }
  j["messages"] = json::array();
  for (const auto& m : s.messages) {
    j["messages"].push_back({{"channel_id", m.channel_id},
                             {"sequence", m.sequence},
                             {"log_time", std::to_string(m.log_time)},
                             {"publish_time", std::to_string(m.publish_time)},
                             {"data_hex", Hex(m.data)},
                             {"complete_at", m.complete_at}});
  }
  j["attachments"] = json::array();
  for (const auto& a : s.attachments) {
    j["attachments"].push_back({{"name", a.name},
                                {"media_type", a.media_type},
                                {"log_time", std::to_string(a.log_time)},
                                {"create_time", std::to_string(a.create_time)},
                                {"data_hex", Hex(a.data)}});
  }
  j["metadata"] = json::array();
  for (const auto& m : s.metadata)
    j["metadata"].push_back({{"name", m.name}, {"metadata", m.metadata}});
  const auto& st = s.statistics;
  json counts = json::object();
  for (const auto& [id, n] : st.channel_message_counts)
    counts[std::to_string(id)] = std::to_string(n);
  j["statistics"] = {{"message_count", std::to_string(st.message_count)},
                     {"schema_count", st.schema_count},
                     {"channel_count", st.channel_count},
                     {"attachment_count", st.attachment_count},
                     {"metadata_count", st.metadata_count},
                     {"chunk_count", st.chunk_count},
                     {"message_start_time", std::to_string(st.message_start_time)},
                     {"message_end_time", std::to_string(st.message_end_time)},
                     {"channel_message_counts", counts}};
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  struct Variant {
    const char* name;
    bool chunked;
    Compression compression;
    std::uint64_t chunk_size;
  };
  const Variant variants[] = {
      {"zstd", true, Compression::kZstd, 4096},
      {"uncompressed_chunks", true, Compression::kNone, 4096},
      {"unchunked", false, Compression::kNone, 4096},
  };
  std::uint64_t seed = 100;
  for (const Variant& v : variants) {
    const Sample s = iac::mcap::testing::WriteSample(
        iac::mcap::testing::TestOptions(v.chunked, v.compression, v.chunk_size), 1500, ++seed);
    const std::string file = std::string(v.name) + ".mcap";
    std::ofstream(dir / file, std::ios::binary)
        .write(reinterpret_cast<const char*>(s.bytes.data()),
               static_cast<std::streamsize>(s.bytes.size()));
    std::ofstream(dir / (std::string(v.name) + ".json"))
        << Manifest(s, file, v.chunked, v.compression == Compression::kZstd ? "zstd" : "").dump(1)
        << "\n";
    std::printf("%s: %zu bytes, %zu messages, %u chunks\n", file.c_str(), s.bytes.size(),
                s.messages.size(), s.statistics.chunk_count);
  }
  return 0;
}
