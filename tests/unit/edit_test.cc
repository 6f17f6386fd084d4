// iac-tool filter and merge (services/tools/edit.h) on recordings made
// here, every kept message checked exactly; the rate statistics of `hz` and
// the topic listing of `list` (services/tools/live.h) on hand-worked inputs.
// The real recordings and the live stack: tests/cli/tool_live_edit_test.sh.
#include "services/tools/edit.h"

#include <dds/ddsi/ddsi_cdrstream.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "common/dds/convert.h"
#include "common/mcap/reader.h"
#include "common/mcap/writer.h"
#include "idl/iac.h"
#include "services/tools/live.h"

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

// One recorded message: topic, step (for iac/transition), log time.
struct Msg {
  std::string topic;
  std::uint64_t step;
  mcap::Timestamp t;
  std::uint32_t seq = 0;
  bool operator==(const Msg&) const = default;
};

// Writes `msgs` on iac/transition (the schema text `schema`, channel
// metadata `meta`) and "other/bytes" (no schema, raw bytes: no step), with
// an attachment and a metadata record; chunks of two messages.
fs::path Make(const std::string& name, const std::vector<Msg>& msgs,
              const std::string& schema = "x",
              const mcap::KeyValueMap& meta = {{"qos.reliability", "reliable"}}) {
  mcap::WriterOptions o;
  o.chunk_size = 1;
  auto w = mcap::McapWriter::Create(Path(name), o);
  const std::uint16_t sid = w->AddSchema("iac_msgs::Transition", "omgidl", schema);
  const std::uint16_t tr = w->AddChannel(sid, "iac/transition", "cdr", meta);
  const std::uint16_t other = w->AddChannel(0, "other/bytes", "raw");
  w->WriteAttachment({5, 5, "experiment.json", "application/json", {'{', '}'}});
  w->WriteMetadata({"iac.recorder", {{"run_id", "r"}}});
  std::uint32_t seq = 0;
  for (const Msg& m : msgs) {
    const std::vector<std::uint8_t> data =
        m.topic == "iac/transition" ? TransitionCdr(m.step) : std::vector<std::uint8_t>{1, 2, 3};
    w->Write({m.topic == "iac/transition" ? tr : other, m.seq ? m.seq : ++seq, m.t, m.t + 1, data});
  }
  w->Close();
  return Path(name);
}

// Every message of `p` in file order (steps of the transitions).
std::vector<Msg> Read(const fs::path& p) {
  std::vector<Msg> out;
  mcap::McapReader r = mcap::McapReader::Open(p);
  const mcap::ScanStatus st = r.ForEachMessage([&](const mcap::MessageView& v) {
    EXPECT_EQ(v.message.publish_time, v.message.log_time + 1);
    out.push_back(
        {v.channel->topic, RecordedStep(v).value_or(999), v.message.log_time, v.message.sequence});
    return true;
  });
  EXPECT_TRUE(st.complete());
  EXPECT_TRUE(r.Check().empty());
  return out;
}

// Steps 0..9 on iac/transition at log times 100, 110, ..., and an
// "other/bytes" message after steps 2 and 7.
std::vector<Msg> TenSteps() {
  std::vector<Msg> m;
  for (std::uint64_t s = 0; s < 10; ++s) {
    m.push_back({"iac/transition", s, 100 + 10 * s});
    if (s == 2 || s == 7) m.push_back({"other/bytes", 999, 105 + 10 * s});
  }
  return m;
}

int Filtered(const fs::path& in, const std::string& out, const FilterOptions& o) {
  std::ostringstream report;
  return FilterRecording(in.string(), Path(out).string(), o, report);
}

TEST(ToolFilter, AStepRangeKeepsExactlyItsStepsWithTheirTimesAndSequences) {
  const fs::path in = Make("filter_in.mcap", TenSteps());
  FilterOptions o;
  o.start_step = 3;
  o.end_step = 6;
  ASSERT_EQ(Filtered(in, "filter_steps.mcap", o), 0);
  const std::vector<Msg> got = Read(Path("filter_steps.mcap"));
  // Sequences as recorded: steps 3..6 were messages 5..8 (other/bytes after step 2).
  EXPECT_EQ(got, (std::vector<Msg>{{"iac/transition", 3, 130, 5},
                                   {"iac/transition", 4, 140, 6},
                                   {"iac/transition", 5, 150, 7},
                                   {"iac/transition", 6, 160, 8}}));
  mcap::McapReader r = mcap::McapReader::Open(Path("filter_steps.mcap"));
  ASSERT_EQ(r.channels().size(), 2u);  // every channel of a kept topic, even without messages
  EXPECT_EQ(r.channels().at(1).metadata.at("qos.reliability"), "reliable");
  EXPECT_EQ(r.schemas().at(1).name, "iac_msgs::Transition");
  ASSERT_EQ(r.ReadAttachments().size(), 1u);
  EXPECT_EQ(r.ReadAttachments()[0].name, "experiment.json");
  ASSERT_EQ(r.ReadMetadata().size(), 1u);
  EXPECT_EQ(r.ReadMetadata()[0].metadata.at("run_id"), "r");
}

TEST(ToolFilter, ATimeRangeIsHalfOpenAndTopicsAreGlobs) {
  const fs::path in = Make("filter_in2.mcap", TenSteps());
  FilterOptions o;
  o.start_time = 125;  // [125, 180): other/bytes at 125, steps 3..7, other/bytes at 175
  o.end_time = 180;
  ASSERT_EQ(Filtered(in, "filter_time.mcap", o), 0);
  std::vector<Msg> got = Read(Path("filter_time.mcap"));
  ASSERT_EQ(got.size(), 7u);
  EXPECT_EQ(got.front(), (Msg{"other/bytes", 999, 125, 4}));
  EXPECT_EQ(got[1], (Msg{"iac/transition", 3, 130, 5}));
  EXPECT_EQ(got[5], (Msg{"iac/transition", 7, 170, 9}));
  EXPECT_EQ(got[6], (Msg{"other/bytes", 999, 175, 10}));
  o.topics.include = {"other/*"};
  o.start_time = 126;  // 125 is out now
  ASSERT_EQ(Filtered(in, "filter_other.mcap", o), 0);
  EXPECT_EQ(Read(Path("filter_other.mcap")), (std::vector<Msg>{{"other/bytes", 999, 175, 10}}));
  EXPECT_EQ(mcap::McapReader::Open(Path("filter_other.mcap")).channels().size(), 1u);
}

TEST(ToolFilter, BadRangesUnknownTopicsAndTheInputAsOutputAreUsageErrors) {
  const fs::path in = Make("filter_in3.mcap", TenSteps());
  FilterOptions o;
  o.start_step = 5;
  o.end_step = 4;
  EXPECT_EQ(Filtered(in, "x.mcap", o), 2);
  o = {};
  o.start_time = o.end_time = 100;
  EXPECT_EQ(Filtered(in, "x.mcap", o), 2);
  o = {};
  o.topics.include = {"iac/no_such"};
  EXPECT_EQ(Filtered(in, "x.mcap", o), 2);
  EXPECT_EQ(Filtered(in, "filter_in3.mcap", FilterOptions{}), 2);  // -o is the input
  std::ostringstream report;
  EXPECT_EQ(FilterRecording(Path("no-such.mcap").string(), Path("x.mcap").string(), {}, report), 2);
  EXPECT_EQ(FilterRecording(in.string(), Path("no-dir/x.mcap").string(), {}, report), 1);
}

TEST(ToolMerge, OrdersByLogTimeTiesToTheEarlierInputAndIdenticalChannelsBecomeOne) {
  const fs::path a = Make("merge_a.mcap", {{"iac/transition", 0, 100}, {"iac/transition", 2, 120}});
  const fs::path b = Make("merge_b.mcap", {{"iac/transition", 1, 110}, {"iac/transition", 3, 120}});
  std::ostringstream report;
  ASSERT_EQ(MergeRecordings({a.string(), b.string()}, Path("merged.mcap").string(), report), 0);
  EXPECT_EQ(Read(Path("merged.mcap")), (std::vector<Msg>{{"iac/transition", 0, 100, 1},
                                                         {"iac/transition", 1, 110, 1},
                                                         {"iac/transition", 2, 120, 2},
                                                         {"iac/transition", 3, 120, 2}}));
  mcap::McapReader r = mcap::McapReader::Open(Path("merged.mcap"));
  EXPECT_EQ(r.channels().size(), 2u);  // iac/transition and other/bytes, once each
  EXPECT_EQ(r.schemas().size(), 1u);
  EXPECT_EQ(r.ReadAttachments().size(), 1u);  // identical in both: once
  EXPECT_EQ(r.ReadMetadata().size(), 1u);
}

TEST(ToolMerge, ADifferentSchemaIsRefusedAndDifferentQosKeptApart) {
  const fs::path a = Make("merge_c.mcap", {{"iac/transition", 0, 100}});
  const fs::path b = Make("merge_d.mcap", {{"iac/transition", 1, 110}}, "y");
  std::ostringstream report;
  EXPECT_EQ(MergeRecordings({a.string(), b.string()}, Path("m2.mcap").string(), report), 2);
  EXPECT_FALSE(fs::exists(Path("m2.mcap")));
  const fs::path c =
      Make("merge_e.mcap", {{"iac/transition", 1, 110}}, "x", {{"qos.reliability", "best_effort"}});
  ASSERT_EQ(MergeRecordings({a.string(), c.string()}, Path("m3.mcap").string(), report), 0);
  mcap::McapReader r = mcap::McapReader::Open(Path("m3.mcap"));
  EXPECT_EQ(r.channels().size(), 3u);  // iac/transition twice (two QoS), other/bytes
  EXPECT_EQ(Read(Path("m3.mcap")).size(), 2u);
  EXPECT_EQ(
      MergeRecordings({a.string(), Path("nope.mcap").string()}, Path("m4.mcap").string(), report),
      2);
}

TEST(ToolHzRate, HandWorkedPeriods) {
  // Periods 1 s and 2 s: mean 1.5 s, std 0.5 s, 1/1.5 Hz; any order in.
  const RateStats r = Rate({3'000'000'000, 0, 1'000'000'000});
  EXPECT_EQ(r.samples, 3u);
  EXPECT_DOUBLE_EQ(r.mean_s, 1.5);
  EXPECT_DOUBLE_EQ(r.min_s, 1.0);
  EXPECT_DOUBLE_EQ(r.max_s, 2.0);
  EXPECT_DOUBLE_EQ(r.std_s, 0.5);
  EXPECT_DOUBLE_EQ(r.rate_hz, 1 / 1.5);
  EXPECT_EQ(r.first_ns, 0);
  EXPECT_EQ(r.last_ns, 3'000'000'000);
  const RateStats one = Rate({5});
  EXPECT_EQ(one.samples, 1u);
  EXPECT_EQ(one.rate_hz, 0.0);
  EXPECT_EQ(Rate({}).samples, 0u);
}

TEST(ToolList, GroupsEndpointsByTopicWithTheirTags) {
  const std::string p1 = "0110aaaa0000000000000001000001c1",
                    p2 = "0110bbbb0000000000000002000001c1";
  const std::vector<dds::Endpoint> writers = {
      {"iac/transition", "iac_msgs::Transition", "0110aaaa000000000000000100000102", p1,
       "iac-writer role=world_bridge name=world_bridge run=r1"},
      {"ddsperf", "KS", "0110bbbb000000000000000200000102", p2, ""}};
  const std::vector<dds::Endpoint> readers = {{"iac/transition", "iac_msgs::Transition",
                                               "0110bbbb000000000000000200000204", p2,
                                               "iac-reader role=predictor run=r1"}};
  const nlohmann::json j = Listing(writers, readers);
  ASSERT_EQ(j["topics"].size(), 2u);
  EXPECT_EQ(j["topics"][0]["topic"], "ddsperf");  // sorted by name
  const nlohmann::json& t = j["topics"][1];
  EXPECT_EQ(t["types"], nlohmann::json::array({"iac_msgs::Transition"}));
  EXPECT_EQ(t["writers"][0]["role"], "world_bridge");
  EXPECT_EQ(t["writers"][0]["name"], "world_bridge");
  EXPECT_EQ(t["writers"][0]["run"], "r1");
  EXPECT_EQ(t["writers"][0]["participant"], "0110aaaa0000000000000001");  // the GUID prefix
  EXPECT_EQ(t["readers"][0]["role"], "predictor");
  EXPECT_FALSE(j["topics"][0]["writers"][0].contains("role"));
  EXPECT_EQ(FormatListing(j),
            "ddsperf  [KS]  1 writer, 0 readers\n"
            "  writer  untagged  participant 0110bbbb0000000000000002  guid "
            "0110bbbb000000000000000200000102\n"
            "iac/transition  [iac_msgs::Transition]  1 writer, 1 reader\n"
            "  writer  world_bridge (world_bridge) run r1  participant 0110aaaa0000000000000001  "
            "guid 0110aaaa000000000000000100000102\n"
            "  reader  predictor run r1  participant 0110bbbb0000000000000002  guid "
            "0110bbbb000000000000000200000204\n");
}

}  // namespace
}  // namespace iac::tools
