// The MCAP recorder as a process (docs/mcap.md, "The recorder"): a test
// participant publishes hand-made samples on a domain of its own, the real
// iac-recorder records them, and the file is read back with our reader:
// gaps in a writer's sequence are counted exactly, SIGKILL leaves every
// flushed chunk readable, a cut at any byte yields exactly the messages of
// the complete chunks, and iac-tool names a corrupt file's damage.
#include <gtest/gtest.h>
#include <signal.h>

#include <fstream>
#include <numeric>
#include <set>
#include <thread>

#include "common/dds/convert.h"
#include "common/dds/pins.h"
#include "common/dds/raw.h"
#include "common/dds/recording_idl.h"
#include "common/dds/topics.h"
#include "common/mcap/reader.h"
#include "tests/integration/stack.h"

namespace iac::testing {
namespace {

using namespace std::chrono_literals;

struct Publisher {
  // Its writers declare the tags of run `run` (pins.h), as a world bridge
  // and a tool would.
  Publisher(std::uint32_t domain, const std::string& run)
      : p(static_cast<dds_domainid_t>(domain)),
        transition_topic(dds::MakeTopic<iac_msgs_Transition>(p)),
        status_topic(dds::MakeTopic<iac_msgs_ServiceStatus>(p)),
        transitions(dds::MakeWriter(p, transition_topic,
                                    dds::WriterTag("world_bridge", "world_bridge", run))),
        status(dds::MakeWriter(p, status_topic, dds::WriterTag("tool", "tester", run))) {}
  void Transition(std::uint64_t step, const std::string& run) {
    std::vector<float> sm = {0.1f, 0.2f, 0.3f, static_cast<float>(step)}, next = {0.5f};
    iac_msgs_Transition m{};
    m.run_id = dds::Str(run);
    m.step = step;
    m.sm = dds::FloatSeq(sm);
    m.s_next = dds::FloatSeq(next);
    transitions.Write(m);
  }
  void Status(std::uint64_t heartbeat, const std::string& run) {
    iac_msgs_ServiceStatus m{};
    const std::string name = "tester", empty;
    m.service = dds::Str(name);
    m.role = dds::ToWire(dds::Role::kTool);
    m.run_id = dds::Str(run);
    m.state = dds::ToWire(dds::State::kRunning);
    m.message = dds::Str(empty);
    m.heartbeat = heartbeat;
    status.Write(m);
  }
  bool WaitMatched(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (transitions.matched() > 0 && status.matched() > 0) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }
  dds::Participant p;
  dds::Topic<iac_msgs_Transition> transition_topic;
  dds::Topic<iac_msgs_ServiceStatus> status_topic;
  dds::Writer<iac_msgs_Transition> transitions;
  dds::Writer<iac_msgs_ServiceStatus> status;
};

std::unique_ptr<ChildProcess> StartRecorder(const std::filesystem::path& dir, std::uint32_t domain,
                                            const std::string& run,
                                            std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {
      "--domain", std::to_string(domain), "--run-id",    run,     "--stack",
      "recorder", "--dds-config",         LoopbackXml(), "--out", (dir / "rec.mcap").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  return std::make_unique<ChildProcess>(ServiceExe("recorder"), args, dir / "recorder.log");
}

std::vector<std::uint64_t> TransitionSteps(const std::filesystem::path& file,
                                           mcap::ScanStatus* st = nullptr) {
  std::vector<std::uint64_t> steps;
  mcap::McapReader r = mcap::McapReader::Open(file);
  const mcap::ScanStatus s = r.ForEachMessage([&](const mcap::MessageView& v) {
    if (v.channel->topic == "iac/transition") {
      dds::DecodedSample d(&iac_msgs_Transition_desc, v.message.data);
      steps.push_back(d.as<iac_msgs_Transition>().step);
    }
    return true;
  });
  if (st) *st = s;
  return steps;
}

std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

TEST(RecorderTest, CountsEverySampleMissingFromAWritersSequence) {
  UseLoopback();
  const auto dir = TestDir();
  const std::uint32_t domain = TestDomain();
  const std::string run = TestRunId();
  auto rec = StartRecorder(dir, domain, run);
  Publisher pub(domain, run);
  ASSERT_TRUE(pub.WaitMatched(20s)) << ReadFile(rec->log());
  // The heartbeats are best-effort: the writer matching the recorder's
  // reader does not mean that reader has matched the writer yet. Heartbeat 1
  // goes out until the recorder reports a sample received (a repeat of it is
  // no gap).
  auto statuses = dds::MakeReader(pub.p, pub.status_topic, "");
  bool heard = false;
  for (int i = 0; i < 400 && !heard; ++i) {
    pub.Status(1, run);
    std::this_thread::sleep_for(25ms);
    statuses.TakeAll([&](const iac_msgs_ServiceStatus& m, const dds_sample_info_t&) {
      heard = heard || (dds::RoleOf(m) == dds::Role::kRecorder && m.received > 0);
    });
  }
  ASSERT_TRUE(heard) << ReadFile(rec->log());
  // Transitions 0 1 2 _ _ 5 6 _ 8: three missing; heartbeats 1 2 _ 4: one.
  for (std::uint64_t s : {0u, 1u, 2u, 5u, 6u, 8u}) pub.Transition(s, run);
  for (std::uint64_t h : {2u, 4u}) pub.Status(h, run);
  std::this_thread::sleep_for(500ms);
  rec->Signal(SIGTERM);
  ASSERT_TRUE(rec->Wait(20s));
  EXPECT_EQ(rec->exit_code(), 0) << ReadFile(rec->log());

  mcap::McapReader r = mcap::McapReader::Open(dir / "rec.mcap");
  EXPECT_TRUE(r.has_summary()) << r.summary_problem();
  EXPECT_TRUE(r.Check().empty());
  std::map<std::string, std::string> meta;
  for (const mcap::Metadata& m : r.ReadMetadata()) {
    if (m.name == "iac.recorder") meta = m.metadata;
  }
  EXPECT_EQ(meta["missed_samples"], "4");
  EXPECT_EQ(meta["gaps.iac/transition"], "3");
  EXPECT_EQ(meta["gaps.iac/service_status"], "1");
  EXPECT_EQ(TransitionSteps(dir / "rec.mcap"), (std::vector<std::uint64_t>{0, 1, 2, 5, 6, 8}));
  // Every schema is the IDL with its DHEADER members (docs/mcap.md), every
  // channel cdr with its QoS.
  const std::string idl = dds::WithSequenceDheaders(
      ReadFile(std::string(std::getenv("IAC_SOURCE_DIR")) + "/idl/iac.idl"));
  for (const auto& [id, s] : r.schemas()) {
    EXPECT_EQ(s.encoding, "omgidl");
    EXPECT_EQ(std::string(s.data.begin(), s.data.end()), idl) << s.name;
  }
  EXPECT_EQ(r.channels().size(), dds::kTopicCount);
  for (const auto& [id, c] : r.channels()) {
    EXPECT_EQ(c.message_encoding, "cdr");
    const dds::RawTopic* t = dds::FindStackTopic(c.topic);
    ASSERT_NE(t, nullptr) << c.topic;
    EXPECT_EQ(c.metadata.at("dds.type_name"), t->type_name);
    EXPECT_EQ(c.metadata.at("qos.reliability"),
              *t->id == dds::TopicId::kServiceStatus ? "best_effort" : "reliable");
  }
  // info shows it.
  ChildProcess info(IAC_TOOL_EXE, {"info", (dir / "rec.mcap").string()}, dir / "info.txt");
  ASSERT_TRUE(info.Wait(20s));
  EXPECT_EQ(info.exit_code(), 0);
  EXPECT_NE(ReadFile(dir / "info.txt").find("missed samples: 4 (sequence gaps 4"),
            std::string::npos)
      << ReadFile(dir / "info.txt");
}

// The file offset at which each chunk of a recording ends, with the count
// of messages up to it (cumulative).
std::vector<std::pair<std::uint64_t, std::uint64_t>> ChunkEndsAndCounts(
    const std::filesystem::path& file) {
  mcap::McapReader full = mcap::McapReader::Open(file);
  std::vector<std::pair<std::uint64_t, std::uint64_t>> out;
  std::uint64_t total = 0, last_end = 0;
  full.ForEachMessage([&](const mcap::MessageView& v) {
    const std::uint64_t end = v.record_offset + v.record_length;
    if (end != last_end && last_end) out.emplace_back(last_end, total);
    last_end = end;
    ++total;
    return true;
  });
  out.emplace_back(last_end, total);
  return out;
}

// Every byte of the first 4 KiB and 8 bytes either side of every 4th
// chunk's end, and every 997th byte elsewhere.
std::set<std::size_t> CutsToTry(
    std::size_t size, const std::vector<std::pair<std::uint64_t, std::uint64_t>>& chunk_ends) {
  std::set<std::size_t> cuts;
  for (std::size_t c = 0; c <= size; c += c < 4096 ? 1 : 997) cuts.insert(c);
  for (std::size_t k = 0; k < chunk_ends.size(); k += 4) {
    const std::size_t end = chunk_ends[k].first;
    for (std::size_t c = end - 8; c <= end + 8 && c <= size; ++c) cuts.insert(c);
  }
  return cuts;
}

// The messages our reader yields from the first `cut` bytes of a file (an
// McapError is a test failure).
std::uint64_t MessagesBefore(const std::string& bytes, std::size_t cut) {
  std::vector<std::uint8_t> prefix(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(cut));
  std::uint64_t got = 0;
  try {
    mcap::McapReader r = mcap::McapReader::FromBytes(std::move(prefix));
    r.ForEachMessage([&](const mcap::MessageView&) { return ++got, true; });
  } catch (const mcap::McapError& e) {
    ADD_FAILURE() << "cut at " << cut << ": " << e.what();
  }
  return got;
}

// Records `steps` with a recorder of its own into dir/rec.mcap (or the
// name it picks), then stops it.
void RecordSteps(const std::filesystem::path& dir, std::uint32_t domain, const std::string& run,
                 std::uint64_t from, std::uint64_t to) {
  auto rec = StartRecorder(dir, domain, run);
  Publisher pub(domain, run);
  ASSERT_TRUE(pub.WaitMatched(20s)) << ReadFile(rec->log());
  for (std::uint64_t s = from; s < to; ++s) pub.Transition(s, run);
  std::this_thread::sleep_for(500ms);
  rec->Signal(SIGTERM);
  ASSERT_TRUE(rec->Wait(20s));
  EXPECT_EQ(rec->exit_code(), 0) << ReadFile(rec->log());
}

TEST(RecorderTest, ARestartedRecorderWritesANewFileAndLeavesTheOldOneWhole) {
  UseLoopback();
  const auto dir = TestDir();
  const std::uint32_t domain = TestDomain();
  const std::string run = TestRunId();
  RecordSteps(dir, domain, run, 0, 50);
  const std::string first = ReadFile(dir / "rec.mcap");
  ASSERT_FALSE(first.empty());
  std::filesystem::rename(dir / "recorder.log", dir / "recorder-1.log");
  RecordSteps(dir, domain, run, 50, 80);  // the same --out
  EXPECT_EQ(ReadFile(dir / "rec.mcap"), first) << "the first recording was changed";
  std::vector<std::uint64_t> want(50);
  std::iota(want.begin(), want.end(), 0u);
  EXPECT_EQ(TransitionSteps(dir / "rec.mcap"), want);
  want.resize(30);
  std::iota(want.begin(), want.end(), 50u);
  EXPECT_EQ(TransitionSteps(dir / "rec.1.mcap"), want);
  EXPECT_NE(ReadFile(dir / "recorder.log").find("rec.mcap exists: recording into"),
            std::string::npos)
      << ReadFile(dir / "recorder.log");
}

TEST(RecorderTest, SigkillLeavesEveryFlushedChunkReadableAndACutAtAnyByteYieldsTheCompleteChunks) {
  UseLoopback();
  const auto dir = TestDir();
  const std::uint32_t domain = TestDomain();
  const std::string run = TestRunId();
  auto rec = StartRecorder(dir, domain, run, {"--chunk-kib", "4", "--flush-seconds", "0.2"});
  Publisher pub(domain, run);
  ASSERT_TRUE(pub.WaitMatched(20s)) << ReadFile(rec->log());
  constexpr std::uint64_t kSteps = 2000;
  for (std::uint64_t s = 0; s < kSteps; ++s) pub.Transition(s, run);
  // Idle for longer than the flush period: the open chunk reaches the disk.
  // Under load (ASan, a busy machine) the recorder may take longer to take
  // every sample: wait, bounded, until the file holds them all.
  std::this_thread::sleep_for(1000ms);
  WaitUntil(20s, [&] {
    std::error_code ec;
    if (std::filesystem::file_size(dir / "rec.mcap", ec) == 0 || ec) return false;
    try {
      return TransitionSteps(dir / "rec.mcap").size() == kSteps;
    } catch (const std::exception&) {
      return false;  // caught between two writes
    }
  });
  rec->Signal(SIGKILL);
  ASSERT_TRUE(rec->Wait(20s));
  EXPECT_EQ(rec->exit_code(), 128 + SIGKILL);

  mcap::ScanStatus st;
  const auto steps = TransitionSteps(dir / "rec.mcap", &st);
  EXPECT_EQ(st.end, mcap::ScanStatus::End::kTruncated) << st.ToString();
  ASSERT_EQ(steps.size(), kSteps) << st.ToString();
  for (std::uint64_t s = 0; s < kSteps; ++s) ASSERT_EQ(steps[s], s);
  // iac-tool doctor says it was cut and that every step is readable.
  ChildProcess doctor(IAC_TOOL_EXE, {"doctor", (dir / "rec.mcap").string()}, dir / "doctor.txt");
  ASSERT_TRUE(doctor.Wait(20s));
  EXPECT_EQ(doctor.exit_code(), 1);
  const std::string said = ReadFile(dir / "doctor.txt");
  EXPECT_NE(said.find("verdict    damaged: cut short at byte "), std::string::npos) << said;
  EXPECT_NE(said.find(" messages, 2000 steps of iac/transition (0..1999)"), std::string::npos)
      << said;

  // Cut the killed file at every byte of its first 4 KiB and of 8 bytes
  // either side of every 4th chunk's end, and at every 997th byte elsewhere:
  // the messages read are exactly those of the chunks that end before the cut.
  const std::string bytes = ReadFile(dir / "rec.mcap");
  const auto chunk_end_and_count = ChunkEndsAndCounts(dir / "rec.mcap");
  ASSERT_GT(chunk_end_and_count.size(), 3u) << "several chunks";
  for (const std::size_t cut : CutsToTry(bytes.size(), chunk_end_and_count)) {
    std::uint64_t want = 0;
    for (const auto& [end, n] : chunk_end_and_count) {
      if (end <= cut) want = n;
    }
    ASSERT_EQ(MessagesBefore(bytes, cut), want) << "cut at " << cut;
  }
}

TEST(RecorderTest, ToolNamesTheDamageOfACorruptRecordingAndNeverCrashes) {
  UseLoopback();
  const auto dir = TestDir();
  const std::uint32_t domain = TestDomain();
  const std::string run = TestRunId();
  auto rec = StartRecorder(dir, domain, run, {"--chunk-kib", "2", "--compression", "none"});
  Publisher pub(domain, run);
  ASSERT_TRUE(pub.WaitMatched(20s)) << ReadFile(rec->log());
  for (std::uint64_t s = 0; s < 400; ++s) pub.Transition(s, run);
  std::this_thread::sleep_for(500ms);
  rec->Signal(SIGTERM);
  ASSERT_TRUE(rec->Wait(20s));
  // The recording closed by SIGTERM is healthy.
  ChildProcess healthy(IAC_TOOL_EXE, {"doctor", (dir / "rec.mcap").string()}, dir / "ok.txt");
  ASSERT_TRUE(healthy.Wait(20s));
  EXPECT_EQ(healthy.exit_code(), 0) << ReadFile(dir / "ok.txt");
  EXPECT_NE(ReadFile(dir / "ok.txt").find("400 steps of iac/transition (0..399)"),
            std::string::npos)
      << ReadFile(dir / "ok.txt");
  std::string bytes = ReadFile(dir / "rec.mcap");
  ASSERT_GT(bytes.size(), 20000u);
  // Damage one byte in the middle of the data section (inside a chunk).
  bytes[bytes.size() / 3] = static_cast<char>(bytes[bytes.size() / 3] ^ 0x5a);
  std::ofstream(dir / "bad.mcap", std::ios::binary) << bytes;
  ChildProcess cat(IAC_TOOL_EXE, {"cat", (dir / "bad.mcap").string()}, dir / "cat.txt");
  ASSERT_TRUE(cat.Wait(20s));
  EXPECT_EQ(cat.exit_code(), 1);
  const std::string out = ReadFile(dir / "cat.txt");
  EXPECT_NE(out.find("is corrupt: Chunk record at offset"), std::string::npos)
      << out.substr(out.size() - 500);
  EXPECT_NE(out.find("CRC mismatch"), std::string::npos);
  ChildProcess doctor(IAC_TOOL_EXE, {"doctor", (dir / "bad.mcap").string()}, dir / "doctor.txt");
  ASSERT_TRUE(doctor.Wait(20s));
  EXPECT_EQ(doctor.exit_code(), 1);
  EXPECT_NE(ReadFile(dir / "doctor.txt").find("verdict    damaged: corrupt; readable up to byte"),
            std::string::npos)
      << ReadFile(dir / "doctor.txt");
  EXPECT_NE(ReadFile(dir / "doctor.txt").find("CRC mismatch"), std::string::npos);
  // Not MCAP at all: a clear error, status 2.
  std::ofstream(dir / "text.mcap") << "hello, not a recording\n";
  ChildProcess info(IAC_TOOL_EXE, {"info", (dir / "text.mcap").string()}, dir / "info.txt");
  ASSERT_TRUE(info.Wait(20s));
  EXPECT_EQ(info.exit_code(), 2);
  EXPECT_NE(ReadFile(dir / "info.txt").find("not an MCAP file: bad magic"), std::string::npos)
      << ReadFile(dir / "info.txt");
  ChildProcess not_mcap(IAC_TOOL_EXE, {"doctor", (dir / "text.mcap").string()}, dir / "nm.txt");
  ASSERT_TRUE(not_mcap.Wait(20s));
  EXPECT_EQ(not_mcap.exit_code(), 2);
  EXPECT_NE(ReadFile(dir / "nm.txt").find("not an MCAP file: bad magic"), std::string::npos)
      << ReadFile(dir / "nm.txt");
  // A sample whose CDR is cut short decodes to a clear error, not a crash.
  const std::vector<std::uint8_t> cdr = {0x00, 0x09, 0x00, 0x00, 0x40, 0x00, 0x00, 0x00, 0x05};
  EXPECT_THROW(dds::DecodedSample(&iac_msgs_Transition_desc, cdr), dds::CdrError);
  const std::vector<std::uint8_t> enc = {0x12, 0x34, 0x00, 0x00};
  EXPECT_THROW(dds::DecodedSample(&iac_msgs_Transition_desc, enc), dds::CdrError);
}

}  // namespace
}  // namespace iac::testing
