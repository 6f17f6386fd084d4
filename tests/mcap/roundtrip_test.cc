#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>

#include "tests/mcap/mcap_test_util.h"

namespace iac::mcap {
namespace {

using testing::Msg;
using testing::ReadAll;
using testing::Sample;
using testing::TestOptions;
using testing::WriteSample;

struct Config {
  const char* name;
  bool chunked;
  Compression compression;
};

class RoundTripTest : public ::testing::TestWithParam<Config> {
 protected:
  WriterOptions Options(std::uint64_t chunk_size = 2048) const {
    return TestOptions(GetParam().chunked, GetParam().compression, chunk_size);
  }
};

// Tests that everything written (header, schemas, channels with their QoS
// metadata, messages, attachments, metadata, statistics, chunk indexes)
// reads back identically through the summary, and that the deep check
// finds the file sound.
TEST_P(RoundTripTest, EveryRecordKindReadsBack) {
  const Sample s = WriteSample(Options(), 300, 1);
  McapReader r = McapReader::FromBytes(s.bytes);
  EXPECT_TRUE(r.has_summary()) << r.summary_problem();
  ASSERT_TRUE(r.footer().has_value());
  EXPECT_NE(r.footer()->summary_start, 0u);
  EXPECT_NE(r.footer()->summary_crc, 0u);
  EXPECT_EQ(r.header(), (Header{"", "iac"}));

  ASSERT_EQ(r.schemas().size(), 2u);
  for (const Schema& x : s.schemas) EXPECT_EQ(r.schemas().at(x.id), x);
  EXPECT_EQ(r.schemas().at(1).encoding, "omgidl");
  ASSERT_EQ(r.channels().size(), 3u);
  for (const Channel& x : s.channels) EXPECT_EQ(r.channels().at(x.id), x);
  EXPECT_EQ(r.channels().at(1).metadata.at("qos.reliability"), "reliable");
  EXPECT_EQ(r.channels().at(3).schema_id, 0);

  ScanStatus status;
  const std::vector<Msg> got = ReadAll(r, &status);
  EXPECT_TRUE(status.complete()) << status.ToString();
  EXPECT_EQ(got, s.messages);

  EXPECT_EQ(r.statistics(), s.statistics);
  EXPECT_EQ(r.chunk_indexes(), s.chunk_indexes);
  EXPECT_EQ(r.ReadAttachments(), s.attachments);
  EXPECT_EQ(r.ReadMetadata(), s.metadata);
  const std::vector<std::string> problems = r.Check();
  EXPECT_TRUE(problems.empty()) << ::testing::PrintToString(problems);
}

// Tests that every record kind is in the file, where the spec puts it, as
// many times as the file's messages and chunks call for.
TEST_P(RoundTripTest, EveryRecordKindIsWhereTheSpecPutsIt) {
  const Sample s = WriteSample(Options(), 300, 1);
  std::map<std::uint8_t, int> top;
  std::uint64_t at = kMagic.size();
  while (at < s.bytes.size() - kMagic.size()) {
    const std::uint8_t op = s.bytes[at];
    ++top[op];
    at += kRecordPrefixSize + LoadU64(s.bytes.data() + at + 1);
  }
  EXPECT_EQ(at, s.bytes.size() - kMagic.size());
  auto n = [&](Opcode op) { return top[static_cast<std::uint8_t>(op)]; };
  EXPECT_EQ(n(Opcode::kHeader), 1);
  EXPECT_EQ(n(Opcode::kFooter), 1);
  EXPECT_EQ(n(Opcode::kDataEnd), 1);
  EXPECT_EQ(n(Opcode::kStatistics), 1);
  EXPECT_EQ(n(Opcode::kAttachment), 1);
  EXPECT_EQ(n(Opcode::kAttachmentIndex), 1);
  EXPECT_EQ(n(Opcode::kMetadata), 1);
  EXPECT_EQ(n(Opcode::kMetadataIndex), 1);
  EXPECT_EQ(n(Opcode::kSummaryOffset), GetParam().chunked ? 6 : 5);
  if (GetParam().chunked) {
    EXPECT_EQ(n(Opcode::kSchema), 2);  // the summary's copies; the originals are in chunks
    EXPECT_EQ(n(Opcode::kChannel), 3);
    EXPECT_EQ(n(Opcode::kMessage), 0);
    EXPECT_EQ(n(Opcode::kChunk), static_cast<int>(s.statistics.chunk_count));
    EXPECT_EQ(n(Opcode::kChunkIndex), static_cast<int>(s.statistics.chunk_count));
    EXPECT_GE(n(Opcode::kMessageIndex), n(Opcode::kChunk));
  } else {
    EXPECT_EQ(n(Opcode::kSchema), 4);  // data section and summary
    EXPECT_EQ(n(Opcode::kChannel), 6);
    EXPECT_EQ(n(Opcode::kMessage), static_cast<int>(s.messages.size()));
    EXPECT_EQ(n(Opcode::kChunk), 0);
    EXPECT_EQ(n(Opcode::kMessageIndex), 0);
    EXPECT_EQ(n(Opcode::kChunkIndex), 0);
  }
  if (GetParam().chunked) {
    EXPECT_GT(s.statistics.chunk_count, 5u);
    for (const ChunkIndex& ci : s.chunk_indexes) {
      EXPECT_EQ(ci.compression, GetParam().compression == Compression::kZstd ? "zstd" : "");
      EXPECT_FALSE(ci.message_index_offsets.empty());
    }
  } else {
    EXPECT_EQ(s.statistics.chunk_count, 0u);
  }
}

// Tests that the summary statistics agree with the messages actually in
// the file: count, per-channel counts, time span.
TEST_P(RoundTripTest, SummaryStatisticsMatchTheMessages) {
  const Sample s = WriteSample(Options(), 400, 2);
  McapReader r = McapReader::FromBytes(s.bytes);
  ASSERT_TRUE(r.has_summary());
  const Statistics& st = r.statistics();
  std::map<std::uint16_t, std::uint64_t> counts;
  for (const Channel& c : s.channels) counts[c.id] = 0;
  Timestamp lo = ~Timestamp{0}, hi = 0;
  std::uint64_t n = 0;
  r.ForEachMessage([&](const MessageView& v) {
    ++counts[v.message.channel_id];
    lo = std::min(lo, v.message.log_time);
    hi = std::max(hi, v.message.log_time);
    ++n;
    return true;
  });
  EXPECT_EQ(st.message_count, n);
  EXPECT_EQ(st.channel_message_counts, counts);
  EXPECT_EQ(st.message_start_time, lo);
  EXPECT_EQ(st.message_end_time, hi);
  EXPECT_EQ(st.schema_count, 2);
  EXPECT_EQ(st.channel_count, 3u);
  EXPECT_EQ(st.attachment_count, 1u);
  EXPECT_EQ(st.metadata_count, 1u);
}

// Tests that a scan that ignores the summary recovers the same schemas,
// channels, statistics and chunk indexes as the summary holds.
TEST_P(RoundTripTest, ScanAgreesWithTheSummary) {
  const Sample s = WriteSample(Options(), 250, 3);
  McapReader fast = McapReader::FromBytes(s.bytes);
  ReaderOptions no_summary;
  no_summary.use_summary = false;
  McapReader slow = McapReader::FromBytes(s.bytes, no_summary);
  EXPECT_FALSE(slow.has_summary());
  EXPECT_EQ(slow.schemas(), fast.schemas());
  EXPECT_EQ(slow.channels(), fast.channels());
  EXPECT_EQ(slow.statistics(), fast.statistics());
  EXPECT_EQ(slow.chunk_indexes(), fast.chunk_indexes());
  EXPECT_EQ(slow.attachment_indexes(), fast.attachment_indexes());
  EXPECT_EQ(slow.metadata_indexes(), fast.metadata_indexes());
  EXPECT_TRUE(slow.scan_status().complete()) << slow.scan_status().ToString();
  EXPECT_EQ(ReadAll(slow), s.messages);
}

// Tests that a file written without a summary (footer with zero offsets)
// is still complete and its statistics come from a scan.
TEST_P(RoundTripTest, NoSummary) {
  WriterOptions o = Options();
  o.summary = false;
  o.crcs = false;
  const Sample s = WriteSample(o, 120, 4);
  McapReader r = McapReader::FromBytes(s.bytes);
  EXPECT_FALSE(r.has_summary());
  ASSERT_TRUE(r.footer().has_value());
  EXPECT_EQ(r.footer()->summary_start, 0u);
  EXPECT_EQ(r.statistics(), s.statistics);
  EXPECT_EQ(ReadAll(r), s.messages);
  EXPECT_TRUE(r.Check().empty()) << ::testing::PrintToString(r.Check());
}

// Tests that Flush() closes the open chunk so that the bytes written so far
// already read back with every message, and that Info() describes the file.
TEST_P(RoundTripTest, FlushMakesEverythingReadableAndInfoDescribesIt) {
  auto sink = std::make_unique<MemorySink>();
  MemorySink* mem = sink.get();
  McapWriter w(std::move(sink), Options(1 << 20));
  const std::uint16_t sc = w.AddSchema("iac::msg::Transition", "omgidl", testing::kTransitionIdl);
  const std::uint16_t ch =
      w.AddChannel(sc, "iac/transition", "cdr", {{"qos.reliability", "reliable"}});
  const std::vector<std::uint8_t> data(64, 7);
  for (std::uint32_t i = 1; i <= 10; ++i) w.Write(Message{ch, i, 1000 + i, 900 + i, data});
  w.Flush();
  EXPECT_EQ(w.pending_chunk_bytes(), 0u);
  {
    McapReader r = McapReader::FromBytes(mem->data());
    EXPECT_FALSE(r.has_summary());
    ScanStatus st;
    EXPECT_EQ(ReadAll(r, &st).size(), 10u);
    EXPECT_EQ(st.end, ScanStatus::End::kTruncated);
    EXPECT_NE(st.reason.find("without a Data End"), std::string::npos) << st.reason;
    const FileInfo fi = r.Info();
    EXPECT_FALSE(fi.from_summary);
    EXPECT_EQ(fi.statistics.message_count, 10u);
  }
  w.Close();
  McapReader r = McapReader::FromBytes(mem->data());
  const FileInfo fi = r.Info();
  EXPECT_TRUE(fi.from_summary);
  ASSERT_EQ(fi.topics.size(), 1u);
  EXPECT_EQ(fi.topics[0].topic, "iac/transition");
  EXPECT_EQ(fi.topics[0].schema_name, "iac::msg::Transition");
  EXPECT_EQ(fi.topics[0].message_count, 10u);
  EXPECT_EQ(fi.statistics.message_start_time, 1001u);
  EXPECT_EQ(fi.statistics.message_end_time, 1010u);
  const std::string text = FormatInfo(fi);
  EXPECT_NE(text.find("iac/transition"), std::string::npos) << text;
  EXPECT_NE(text.find("messages:    10"), std::string::npos) << text;
  EXPECT_NE(text.find("qos.reliability: reliable"), std::string::npos) << text;
}

INSTANTIATE_TEST_SUITE_P(Modes, RoundTripTest,
                         ::testing::Values(Config{"unchunked", false, Compression::kNone},
                                           Config{"chunked", true, Compression::kNone},
                                           Config{"zstd", true, Compression::kZstd}),
                         [](const auto& p) { return std::string(p.param.name); });

// Tests that a file with no messages at all is valid and reads as empty.
TEST(WriterTest, EmptyFile) {
  auto sink = std::make_unique<MemorySink>();
  MemorySink* mem = sink.get();
  McapWriter w(std::move(sink), TestOptions(true, Compression::kZstd, 1024));
  w.Close();
  w.Close();  // idempotent
  McapReader r = McapReader::FromBytes(mem->data());
  EXPECT_TRUE(r.has_summary()) << r.summary_problem();
  EXPECT_EQ(r.statistics(), Statistics{});
  EXPECT_TRUE(ReadAll(r).empty());
  EXPECT_TRUE(r.Check().empty()) << ::testing::PrintToString(r.Check());
  EXPECT_THROW(w.Write(Message{1, 1, 1, 1, {}}), McapError);
}

// Tests that the writer refuses messages on unknown channels and channels
// on unknown schemas, without breaking the file.
TEST(WriterTest, RejectsUnknownIds) {
  auto sink = std::make_unique<MemorySink>();
  MemorySink* mem = sink.get();
  McapWriter w(std::move(sink), TestOptions(true, Compression::kNone, 1024));
  EXPECT_THROW(w.AddChannel(5, "t", "cdr"), std::invalid_argument);
  const std::uint16_t ch = w.AddChannel(0, "t", "cdr");
  EXPECT_THROW(w.Write(Message{static_cast<std::uint16_t>(ch + 1), 1, 1, 1, {}}),
               std::invalid_argument);
  EXPECT_THROW(w.Write(Message{0, 1, 1, 1, {}}), std::invalid_argument);
  w.Write(Message{ch, 1, 1, 1, {}});
  EXPECT_FALSE(w.failed());
  w.Close();
  McapReader r = McapReader::FromBytes(mem->data());
  EXPECT_EQ(ReadAll(r).size(), 1u);
  EXPECT_TRUE(r.Check().empty());
}

// A sink that keeps only the first `limit` bytes and then fails, like a
// full disk.
class FailingSink : public Sink {
 public:
  FailingSink(std::vector<std::uint8_t>* out, std::size_t limit) : out_(out), limit_(limit) {}
  void Write(ByteSpan data) override {
    const std::size_t room = limit_ - std::min(limit_, out_->size());
    out_->insert(out_->end(), data.begin(),
                 data.begin() + static_cast<std::ptrdiff_t>(std::min(room, data.size())));
    if (data.size() > room) throw McapIoError("disk full (test)");
  }
  void TruncateTo(std::uint64_t size) override { out_->resize(size); }
  // More room, as when a reserve is freed.
  void Grow(std::size_t bytes) { limit_ += bytes; }

 private:
  std::vector<std::uint8_t>* out_;
  std::size_t limit_;
};

// A FileSink on a full device (/dev/full: every write fails with ENOSPC)
// names the file and what statvfs says of the free space of its folder.
TEST(FileSinkTest, AFullDiskNamesTheFileAndTheFreeSpace) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  FileSink sink("/dev/full", FileSink::Existing::kTruncate, 16);
  const std::vector<std::uint8_t> bytes(64, 0x5a);
  try {
    sink.Write(bytes);
    FAIL() << "a write to /dev/full did not fail";
  } catch (const McapIoError& e) {
    const std::string want =
        "MCAP: cannot write /dev/full: No space left on device (" + FreeSpaceOf("/dev/full") + ")";
    EXPECT_EQ(e.what(), want);
    EXPECT_NE(want.find(" bytes free of "), std::string::npos) << want;
    EXPECT_NE(want.find(" on /dev)"), std::string::npos) << want;
  }
}

// Tests that a sink failure (a full disk) is reported, leaves the writer
// failed for good, and leaves a file that still reads up to its last
// complete chunk.
TEST(WriterTest, SinkFailureLeavesARecoverableFile) {
  const Sample full = WriteSample(TestOptions(true, Compression::kZstd, 1024), 200, 5, false);
  const std::size_t limit = full.bytes.size() / 2;
  std::vector<std::uint8_t> kept;
  bool threw = false;
  {
    McapWriter w(std::make_unique<FailingSink>(&kept, limit),
                 TestOptions(true, Compression::kZstd, 1024));
    const Sample replay = full;  // same seed, same calls
    const std::uint16_t s1 = w.AddSchema("iac::msg::Transition", "omgidl", testing::kTransitionIdl);
    const std::uint16_t s2 =
        w.AddSchema("iac::msg::LearningProgress", "omgidl", testing::kProgressIdl);
    w.AddSchema("iac::msg::Transition", "omgidl", testing::kTransitionIdl);
    w.AddChannel(s1, "iac/transition", "cdr", full.channels[0].metadata);
    w.AddChannel(s2, "iac/learning_progress", "cdr", full.channels[1].metadata);
    w.AddChannel(0, "iac/raw", "cdr", {});
    try {
      for (const Msg& m : replay.messages)
        w.Write(Message{m.channel_id, m.sequence, m.log_time, m.publish_time, m.data});
      w.Close();
    } catch (const McapError& e) {
      threw = true;
      EXPECT_NE(std::string(e.what()).find("disk full"), std::string::npos) << e.what();
    }
    EXPECT_TRUE(w.failed());
    EXPECT_THROW(w.Write(Message{1, 1, 1, 1, {}}), McapError);
    EXPECT_THROW(w.Flush(), McapError);
    EXPECT_THROW(w.Close(), McapError);
  }
  ASSERT_TRUE(threw);
  ASSERT_EQ(kept.size(), limit);
  EXPECT_TRUE(std::equal(kept.begin(), kept.end(), full.bytes.begin()));
  McapReader r = McapReader::FromBytes(kept);
  std::vector<Msg> expected;
  for (const Msg& m : full.messages) {
    if (m.complete_at <= limit) expected.push_back(m);
  }
  EXPECT_FALSE(expected.empty());
  EXPECT_EQ(ReadAll(r), expected);
}

// Makes `full`'s schemas and channels in `w`, then writes its messages
// until the sink fails, which it must before the last.
void WriteUntilTheSinkFails(McapWriter& w, const Sample& full) {
  const std::uint16_t s1 = w.AddSchema("iac::msg::Transition", "omgidl", testing::kTransitionIdl);
  const std::uint16_t s2 =
      w.AddSchema("iac::msg::LearningProgress", "omgidl", testing::kProgressIdl);
  w.AddChannel(s1, "iac/transition", "cdr", full.channels[0].metadata);
  w.AddChannel(s2, "iac/learning_progress", "cdr", full.channels[1].metadata);
  w.AddChannel(0, "iac/raw", "cdr", {});
  EXPECT_THROW(
      {
        for (const Msg& m : full.messages)
          w.Write(Message{m.channel_id, m.sequence, m.log_time, m.publish_time, m.data});
      },
      McapError);
}

// Tests that after a full disk the writer cuts the file back to its last
// flush and, given room again, ends it with a metadata record and a summary:
// a complete file with exactly the messages of the chunks flushed before.
TEST(WriterTest, RewindToLastFlushClosesACompleteFileAfterAFullDisk) {
  const Sample full = WriteSample(TestOptions(true, Compression::kZstd, 1024), 200, 5, false);
  const std::size_t limit = full.bytes.size() / 2;
  std::vector<std::uint8_t> kept;
  auto owned = std::make_unique<FailingSink>(&kept, limit);
  FailingSink* sink = owned.get();
  McapWriter w(std::move(owned), TestOptions(true, Compression::kZstd, 1024));
  EXPECT_THROW(w.RewindToLastFlush(), McapError);  // nothing failed
  WriteUntilTheSinkFails(w, full);
  ASSERT_TRUE(w.failed());
  sink->Grow(1 << 20);
  w.RewindToLastFlush();
  EXPECT_FALSE(w.failed());
  const std::size_t cut = kept.size();
  EXPECT_EQ(w.bytes_written(), cut);
  EXPECT_TRUE(std::equal(kept.begin(), kept.end(), full.bytes.begin()));
  Metadata md;
  md.name = "after.a.full.disk";
  md.metadata = {{"k", "v"}};
  w.WriteMetadata(md);
  w.Close();

  McapReader r = McapReader::FromBytes(kept);
  EXPECT_TRUE(r.has_summary()) << r.summary_problem();
  const std::vector<std::string> problems = r.Check();
  EXPECT_TRUE(problems.empty()) << problems.front();
  std::vector<Msg> expected;
  for (const Msg& m : full.messages) {
    if (m.complete_at <= cut) expected.push_back(m);
  }
  ASSERT_FALSE(expected.empty());
  EXPECT_LT(expected.size(), full.messages.size());
  EXPECT_EQ(ReadAll(r), expected);
  EXPECT_EQ(r.statistics().message_count, expected.size());
  ASSERT_EQ(r.ReadMetadata().size(), 1u);
  EXPECT_EQ(r.ReadMetadata()[0].name, "after.a.full.disk");
}

// Tests that a rewind when the disk filled before the first flush fails and
// leaves the writer failed.
TEST(WriterTest, RewindNeedsAFlushFirst) {
  std::vector<std::uint8_t> kept;
  McapWriter w(std::make_unique<FailingSink>(&kept, 40), TestOptions(true, Compression::kNone, 64));
  const std::uint16_t ch = w.AddChannel(0, "t", "cdr");
  const std::vector<std::uint8_t> data(100, 7);
  EXPECT_THROW(w.Write(Message{ch, 1, 1, 1, data}), McapError);  // the first chunk does not fit
  ASSERT_TRUE(w.failed());
  EXPECT_THROW(w.RewindToLastFlush(), McapError);
  EXPECT_TRUE(w.failed());
  w.Abandon();
  EXPECT_FALSE(w.failed());
  w.Abandon();  // nothing more
}

// Tests that a rewound writer that cannot close abandons the file at its
// last flush: a reader finds it cut short there, every flushed chunk whole.
TEST(WriterTest, AbandonAfterARewindLeavesTheFileAtItsLastFlush) {
  const Sample full = WriteSample(TestOptions(true, Compression::kNone, 1024), 200, 6, false);
  std::vector<std::uint8_t> kept;
  McapWriter w(std::make_unique<FailingSink>(&kept, full.bytes.size() / 2),
               TestOptions(true, Compression::kNone, 1024));
  WriteUntilTheSinkFails(w, full);
  w.RewindToLastFlush();
  const std::size_t cut = kept.size();
  EXPECT_THROW(w.Close(), McapError);  // still no room for the summary
  w.RewindToLastFlush();
  w.Abandon();
  ASSERT_EQ(kept.size(), cut);
  McapReader r = McapReader::FromBytes(kept);
  ScanStatus st;
  const std::vector<Msg> got = ReadAll(r, &st);
  EXPECT_EQ(st.end, ScanStatus::End::kTruncated) << st.ToString();
  EXPECT_EQ(st.offset, cut);
  std::vector<Msg> expected;
  for (const Msg& m : full.messages) {
    if (m.complete_at <= cut) expected.push_back(m);
  }
  ASSERT_FALSE(expected.empty());
  EXPECT_EQ(got, expected);
}

// Tests that a recording process killed with SIGKILL leaves a file that
// reads back every message of every chunk it had completed.
TEST(WriterTest, SigkillLeavesEveryCompleteChunk) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("iac_mcap_sigkill_" + std::to_string(::getpid()) + ".mcap");
  constexpr int kMessages = 500;
  const WriterOptions o = TestOptions(true, Compression::kZstd, 4096);
  auto write_all = [&](McapWriter& w) {
    const std::uint16_t sc = w.AddSchema("iac::msg::Transition", "omgidl", testing::kTransitionIdl);
    const std::uint16_t ch =
        w.AddChannel(sc, "iac/transition", "cdr", {{"qos.reliability", "reliable"}});
    std::vector<std::uint8_t> data(100);
    std::size_t closed = 0;  // messages in complete chunks
    for (int i = 0; i < kMessages; ++i) {
      for (std::size_t k = 0; k < data.size(); ++k)
        data[k] = static_cast<std::uint8_t>(static_cast<std::size_t>(i) + k);
      const auto before = w.statistics().chunk_count;
      w.Write(Message{ch, static_cast<std::uint32_t>(i + 1), 1000u + static_cast<Timestamp>(i),
                      1000, data});
      if (w.statistics().chunk_count != before) closed = static_cast<std::size_t>(i + 1);
    }
    return closed;
  };
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    auto w = McapWriter::Create(path, o);
    write_all(*w);
    ::kill(::getpid(), SIGKILL);
    ::_exit(1);  // not reached
  }
  int wstatus = 0;
  ASSERT_EQ(::waitpid(pid, &wstatus, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(wstatus));
  ASSERT_EQ(WTERMSIG(wstatus), SIGKILL);

  McapWriter mirror(std::make_unique<MemorySink>(), o);  // the same calls, to know the chunks
  const std::size_t closed = write_all(mirror);
  ASSERT_GT(closed, 0u);
  ASSERT_LT(closed, static_cast<std::size_t>(kMessages));  // the last chunk was still open

  McapReader r = McapReader::Open(path);
  EXPECT_FALSE(r.has_summary());
  ScanStatus st;
  const std::vector<Msg> got = ReadAll(r, &st);
  EXPECT_EQ(st.end, ScanStatus::End::kTruncated) << st.ToString();
  ASSERT_EQ(got.size(), closed);
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].sequence, i + 1);
  EXPECT_EQ(r.statistics().message_count, closed);
  std::filesystem::remove(path);
}

// Tests that the file sink writes exactly the bytes of the memory sink.
TEST(WriterTest, FileAndMemoryAgree) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("iac_mcap_file_" + std::to_string(::getpid()) + ".mcap");
  const WriterOptions o = TestOptions(true, Compression::kZstd, 1500);
  const Sample s = WriteSample(o, 100, 6);
  {
    auto w = McapWriter::Create(path, o);
    const std::uint16_t s1 =
        w->AddSchema("iac::msg::Transition", "omgidl", testing::kTransitionIdl);
    const std::uint16_t s2 =
        w->AddSchema("iac::msg::LearningProgress", "omgidl", testing::kProgressIdl);
    w->AddSchema("iac::msg::Transition", "omgidl", testing::kTransitionIdl);
    w->AddChannel(s1, "iac/transition", "cdr", s.channels[0].metadata);
    w->AddChannel(s2, "iac/learning_progress", "cdr", s.channels[1].metadata);
    w->AddChannel(0, "iac/raw", "cdr", {});
    for (std::size_t i = 0; i < s.messages.size(); ++i) {
      const Msg& m = s.messages[i];
      w->Write(Message{m.channel_id, m.sequence, m.log_time, m.publish_time, m.data});
      if (i == s.messages.size() / 3) {
        w->WriteAttachment(s.attachments[0]);
        w->WriteMetadata(s.metadata[0]);
      }
    }
    w->Close();
  }
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  EXPECT_EQ(bytes, s.bytes);
  McapReader r = McapReader::Open(path);
  EXPECT_EQ(ReadAll(r), s.messages);
  std::filesystem::remove(path);
}

// Tests that timestamps print as UTC with nanoseconds and as raw seconds.
TEST(ReaderTest, FormatTimestamp) {
  EXPECT_EQ(FormatTimestamp(1714564800123456789ull),
            "2024-05-01T12:00:00.123456789Z (1714564800.123456789)");
  EXPECT_EQ(FormatTimestamp(5), "1970-01-01T00:00:00.000000005Z (0.000000005)");
}

// Tests that records the reader does not know (extension opcodes), in the
// data section and inside chunks, are skipped.
TEST(ReaderTest, SkipsUnknownRecords) {
  std::vector<std::uint8_t> f(kMagic.begin(), kMagic.end());
  AppendHeader(f, Header{"", "hand"});
  f.push_back(0x80);  // an extension record of 3 bytes
  for (int i = 0; i < 8; ++i) f.push_back(i == 0 ? 3 : 0);
  f.insert(f.end(), {1, 2, 3});
  std::vector<std::uint8_t> records;
  AppendChannel(records, Channel{1, 0, "t", "cdr", {}});
  records.push_back(0x99);
  for (int i = 0; i < 8; ++i) records.push_back(0);
  const std::vector<std::uint8_t> data = {5, 6};
  AppendMessage(records, Message{1, 1, 10, 10, data});
  AppendChunkPrefix(f, ChunkView{10, 10, records.size(), 0, "", {}}, records.size());
  f.insert(f.end(), records.begin(), records.end());
  AppendDataEnd(f, DataEnd{});
  AppendFooter(f, Footer{});
  f.insert(f.end(), kMagic.begin(), kMagic.end());
  McapReader r = McapReader::FromBytes(f);
  ScanStatus st;
  const auto got = ReadAll(r, &st);
  EXPECT_TRUE(st.complete()) << st.ToString();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].data, data);
  EXPECT_EQ(r.header().library, "hand");
}

}  // namespace
}  // namespace iac::mcap
