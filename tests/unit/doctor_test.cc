// `iac-tool doctor` (services/tools/doctor.h) on small recordings made here:
// ten transitions, steps 0..9, three to a chunk (four chunks). Healthy: exit
// 0 and every count exact; cut inside the third chunk: exactly the two
// chunks, six messages and steps 0..5 before the cut, and where it was cut;
// a flipped byte in the second chunk: corrupt, the CRC named, the first
// chunk readable; an empty file, a file that is not MCAP, a channel whose
// log times go back. And `info` of a cut file exits 1 saying what is readable.
#include "services/tools/doctor.h"

#include <dds/ddsi/ddsi_cdrstream.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/dds/convert.h"
#include "common/mcap/writer.h"
#include "idl/iac.h"
#include "services/tools/tools.h"

namespace iac::tools {
namespace {

namespace fs = std::filesystem;

// A Transition of `step` as DDS carries it (encapsulation header, XCDR2 LE).
std::vector<std::uint8_t> TransitionCdr(std::uint64_t step) {
  std::vector<float> sm = {0.5f, 0.25f}, next = {0.75f};
  const std::string run = "r";
  iac_msgs_Transition m{};
  m.run_id = dds::Str(run);
  m.step = step;
  m.sm = dds::FloatSeq(sm);
  m.s_next = dds::FloatSeq(next);
  std::vector<std::uint8_t> out{0x00, 0x09, 0, 0};
  dds_ostream_t os;
  dds_ostream_init(&os, 0, 2);
  dds_stream_writeLE(reinterpret_cast<dds_ostreamLE_t*>(&os), reinterpret_cast<const char*>(&m),
                     iac_msgs_Transition_desc.m_ops);
  out.insert(out.end(), os.m_buffer, os.m_buffer + os.m_index);
  dds_ostream_fini(&os);
  return out;
}

fs::path Path(const std::string& name) { return fs::path(::testing::TempDir()) / name; }

// Steps 0..9 on iac/transition, log times 100, 110, ... (or `times`), three
// messages to a chunk, uncompressed.
fs::path TenSteps(const std::string& name, std::vector<mcap::Timestamp> times = {}) {
  mcap::WriterOptions o;
  o.compression = mcap::Compression::kNone;
  o.flush_period = {};  // chunks close on Flush() only
  auto w = mcap::McapWriter::Create(Path(name), o);
  const std::uint16_t schema = w->AddSchema("iac_msgs::Transition", "omgidl", std::string("x"));
  const std::uint16_t ch = w->AddChannel(schema, "iac/transition", "cdr");
  for (std::uint32_t i = 0; i < 10; ++i) {
    const std::vector<std::uint8_t> data = TransitionCdr(i);
    const mcap::Timestamp t = times.empty() ? 100 + 10 * i : times[i];
    w->Write(mcap::Message{ch, i + 1, t, t, data});
    if (i % 3 == 2) w->Flush();
  }
  w->Close();
  return Path(name);
}

std::string Bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

fs::path Write(const std::string& name, const std::string& bytes) {
  std::ofstream(Path(name), std::ios::binary) << bytes;
  return Path(name);
}

Diagnosis DiagnoseFile(const fs::path& p) {
  mcap::McapReader r = mcap::McapReader::Open(p);
  return Diagnose(r);
}

std::vector<mcap::ChunkIndex> Chunks(const fs::path& p) {
  return mcap::McapReader::Open(p).chunk_indexes();
}

TEST(Doctor, AHealthyRecordingExits0WithEveryCount) {
  const fs::path p = TenSteps("healthy.mcap");
  const Diagnosis d = DiagnoseFile(p);
  EXPECT_EQ(d.verdict, Diagnosis::Verdict::kHealthy);
  EXPECT_TRUE(d.problems.empty()) << d.problems.front();
  EXPECT_EQ(d.messages, 10u);
  EXPECT_EQ(d.chunks, Chunks(p).size());
  EXPECT_EQ(d.steps, 10u);
  EXPECT_EQ(d.first_step, 0u);
  EXPECT_EQ(d.last_step, 9u);
  EXPECT_EQ(d.readable_end, fs::file_size(p));
  EXPECT_EQ(d.summary_problem, "");
  std::ostringstream out;
  EXPECT_EQ(Doctor(p.string(), false, out), 0);
  EXPECT_NE(out.str().find("verdict    healthy\n"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("10 steps of iac/transition (0..9)"), std::string::npos) << out.str();
}

TEST(Doctor, ACutRecordingSaysWhereAndWhatIsReadable) {
  const fs::path whole = TenSteps("whole.mcap");
  const std::vector<mcap::ChunkIndex> chunks = Chunks(whole);
  ASSERT_GE(chunks.size(), 4u);
  // Inside the third chunk.
  const std::uint64_t third = chunks[2].chunk_start_offset;
  const fs::path p = Write("cut.mcap", Bytes(whole).substr(0, third + 20));
  const Diagnosis d = DiagnoseFile(p);
  EXPECT_EQ(d.verdict, Diagnosis::Verdict::kTruncated);
  EXPECT_EQ(d.chunks, 2u);
  EXPECT_EQ(d.messages, 6u);
  EXPECT_EQ(d.steps, 6u);
  EXPECT_EQ(d.last_step, 5u);
  EXPECT_EQ(d.readable_end, third);
  EXPECT_NE(d.summary_problem, "");
  std::ostringstream out;
  EXPECT_EQ(Doctor(p.string(), false, out), 1);
  const std::string want = "verdict    damaged: cut short at byte " + std::to_string(third) +
                           " of " + std::to_string(third + 20) +
                           " (20 bytes lost); readable up to its last complete chunk: 2 chunks, "
                           "6 messages, 6 steps of iac/transition (0..5)\n";
  EXPECT_NE(out.str().find(want), std::string::npos) << out.str();
  std::ostringstream json;
  EXPECT_EQ(Doctor(p.string(), true, json), 1);
  const auto j = nlohmann::json::parse(json.str());
  EXPECT_EQ(j["verdict"], "truncated");
  EXPECT_EQ(j["steps"], 6);
  EXPECT_EQ(j["readable_end"], third);
  // info says it too, and fails.
  std::ostringstream info;
  EXPECT_EQ(Info(p.string(), false, info), 1);
}

TEST(Doctor, AFlippedByteInAChunkIsCorruptAndTheChunksBeforeItRead) {
  const fs::path whole = TenSteps("flip-src.mcap");
  const std::vector<mcap::ChunkIndex> chunks = Chunks(whole);
  std::string bytes = Bytes(whole);
  // The last byte of the second chunk's records (uncompressed: the record's end).
  const std::uint64_t at = chunks[1].chunk_start_offset + chunks[1].chunk_length - 1;
  bytes[at] = static_cast<char>(bytes[at] ^ 0x01);
  const fs::path p = Write("flip.mcap", bytes);
  const Diagnosis d = DiagnoseFile(p);
  EXPECT_EQ(d.verdict, Diagnosis::Verdict::kCorrupt);
  EXPECT_EQ(d.messages, 3u);
  EXPECT_EQ(d.chunks, 1u);
  EXPECT_EQ(d.readable_end, chunks[1].chunk_start_offset);
  std::ostringstream out;
  EXPECT_EQ(Doctor(p.string(), false, out), 1);
  EXPECT_NE(out.str().find("CRC mismatch"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("verdict    damaged: corrupt; readable up to byte " +
                           std::to_string(chunks[1].chunk_start_offset) + ": 1 chunks, 3 messages"),
            std::string::npos)
      << out.str();
}

TEST(Doctor, AnEmptyFileIsCutShortAndAFileThatIsNotMcapExits2) {
  std::ostringstream out;
  EXPECT_EQ(Doctor(Write("empty.mcap", "").string(), false, out), 1);
  EXPECT_NE(out.str().find("cut short at byte 0 of 0"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("0 chunks, 0 messages, no iac/transition step"), std::string::npos)
      << out.str();
  std::ostringstream out2;
  EXPECT_EQ(Doctor(Write("text.mcap", "hello, not a recording\n").string(), false, out2), 2);
  EXPECT_EQ(out2.str(), "");
  EXPECT_EQ(Doctor(Path("no-such.mcap").string(), false, out2), 2);
}

TEST(Doctor, LogTimesThatGoBackOnAChannelAreNamed) {
  const fs::path p = TenSteps("back.mcap", {100, 110, 120, 130, 125, 140, 150, 160, 170, 180});
  const Diagnosis d = DiagnoseFile(p);
  EXPECT_EQ(d.verdict, Diagnosis::Verdict::kCorrupt);
  ASSERT_EQ(d.problems.size(), 1u);
  EXPECT_EQ(d.problems[0],
            "channel 1 (iac/transition): the message of sequence 5 has log_time 125, before 130 "
            "of the one before it");
  EXPECT_EQ(d.messages, 10u);
}

}  // namespace
}  // namespace iac::tools
