// iac-tool's runner-layout export (services/tools/runner_layout.h): which
// recorded steps become rows, the first sample of each kind winning, the
// greedy flag, the labels, and where the splits go; the world that labels.
// And the exit codes of info, cat and export on damaged files and unknown
// topics (docs/cli.md).
#include "services/tools/tools.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "common/dds/convert.h"
#include "common/mcap/writer.h"
#include "services/tools/runner_layout.h"

namespace iac::tools {
namespace {

// What a TraceSink received, in order: a step (copied) or a split.
struct Row {
  std::uint64_t step;
  std::vector<float> m, s, s_next;
  RegionId region;
  double error, progress;
  bool greedy;
  std::vector<int> labels;
};
using Event = std::variant<Row, SplitEvent>;

class RecordingSink final : public TraceSink {
 public:
  void OnStep(const StepRow& r) override {
    events.push_back(Row{r.step,
                         {r.m.begin(), r.m.end()},
                         {r.s.begin(), r.s.end()},
                         {r.s_next.begin(), r.s_next.end()},
                         r.region,
                         r.error,
                         r.progress,
                         r.greedy,
                         {r.labels.begin(), r.labels.end()}});
  }
  void OnSplit(const SplitEvent& s) override { events.push_back(s); }
  std::vector<Event> events;
};

// Builds samples as the services publish them (views of local storage).
class Samples {
 public:
  Samples() {
    Experiment e;
    e.world = WorldKind::kToyRoom;
    world_ = MakeWorld(e);
  }
  const World& world() const { return *world_; }

  void Spec(RecordedRun& run) {
    const dds::WorldSpecSample s(world_->spec(), run_id_, 10);
    run.OnWorldSpec(s.get());
  }
  void Transition(RecordedRun& run, std::uint64_t step, std::vector<float> sm,
                  std::vector<float> s_next) {
    iac_msgs_Transition m{};
    m.run_id = dds::Str(run_id_);
    m.step = step;
    m.sm = dds::FloatSeq(sm);
    m.s_next = dds::FloatSeq(s_next);
    run.OnTransition(m);
  }
  void Error(RecordedRun& run, std::uint64_t step, RegionId region, double error) {
    iac_msgs_PredictionError m{};
    m.run_id = dds::Str(run_id_);
    m.step = step;
    m.region = region;
    m.error = error;
    m.progress = error / 10;
    run.OnPredictionError(m);
  }
  void Command(RecordedRun& run, std::uint64_t step, bool greedy) {
    iac_msgs_MotorCommand m{};
    m.run_id = dds::Str(run_id_);
    m.step = step;
    m.greedy = greedy;
    run.OnMotorCommand(m);
  }
  static SplitEvent Split(std::uint64_t step, RegionId parent) {
    return SplitEvent{.step = step,
                      .parent = parent,
                      .left = 2 * parent + 1,
                      .right = 2 * parent + 2,
                      .dim = 2,
                      .cut = 0.5,
                      .left_count = 1,
                      .right_count = 1};
  }
  void Split(RecordedRun& run, const SplitEvent& s) {
    run.OnRegionSplit(dds::ToSample(s, run_id_));
  }

 private:
  std::string run_id_ = "r";
  std::unique_ptr<World> world_;
};

const Row& RowAt(const std::vector<Event>& ev, std::size_t i) { return std::get<Row>(ev.at(i)); }
const SplitEvent& SplitAt(const std::vector<Event>& ev, std::size_t i) {
  return std::get<SplitEvent>(ev.at(i));
}

// Toy room: SM = (left, right, frequency, distance), S(t+1) = (distance).
// Steps 0, 2, 5 complete; 1 has no error, 3 no transition, 4 a short SM.
RecordedRun ExampleRun(Samples& x) {
  RecordedRun run;
  x.Spec(run);
  x.Transition(run, 0, {0.1f, 0.2f, 0.1f, 0.3f}, {0.4f});
  x.Transition(run, 0, {0.9f, 0.9f, 0.9f, 0.9f}, {0.9f});  // a second one: ignored
  x.Error(run, 0, 0, 0.5);
  x.Error(run, 0, 7, 0.9);  // ignored
  x.Transition(run, 1, {0.1f, 0.1f, 0.5f, 0.1f}, {0.1f});
  x.Transition(run, 2, {-0.5f, 0.5f, 0.5f, 0.2f}, {0.25f});
  x.Command(run, 2, false);
  x.Command(run, 2, true);  // ignored
  x.Error(run, 2, 1, 0.25);
  x.Error(run, 3, 1, 0.125);
  x.Command(run, 3, false);
  x.Transition(run, 4, {0.1f, 0.1f, 0.5f}, {0.1f});
  x.Error(run, 4, 1, 0.125);
  x.Transition(run, 5, {0.0f, 0.0f, 0.9f, 0.5f}, {-5.0f});  // S(t+1) out of range
  x.Error(run, 5, 2, 0.0625);
  // Out of step order; two at step 2 keep their order.
  x.Split(run, Samples::Split(9, 5));
  x.Split(run, Samples::Split(2, 1));
  x.Split(run, Samples::Split(0, 0));
  x.Split(run, Samples::Split(2, 2));
  return run;
}

TEST(RecordedRun, WritesCompleteStepsInOrderWithSplitsAfterTheirStep) {
  Samples x;
  const RecordedRun run = ExampleRun(x);
  ASSERT_TRUE(run.spec().has_value());
  EXPECT_EQ(run.world_name(), "toy_room");
  EXPECT_EQ(run.splits(), 4u);
  RecordingSink sink;
  const RecordedRun::Written n = run.WriteTo(sink, &x.world());
  EXPECT_EQ(n.steps, 3u);
  EXPECT_EQ(n.incomplete, 3u);
  const auto& ev = sink.events;
  ASSERT_EQ(ev.size(), 7u);
  EXPECT_EQ(RowAt(ev, 0).step, 0u);
  EXPECT_EQ(SplitAt(ev, 1).step, 0u);
  EXPECT_EQ(RowAt(ev, 2).step, 2u);
  EXPECT_EQ(SplitAt(ev, 3).parent, 1u);
  EXPECT_EQ(SplitAt(ev, 4).parent, 2u);
  EXPECT_EQ(RowAt(ev, 5).step, 5u);
  EXPECT_EQ(SplitAt(ev, 6).step, 9u);
  EXPECT_EQ(SplitAt(ev, 6), Samples::Split(9, 5));
}

TEST(RecordedRun, TheFirstSampleOfEachKindCounts) {
  Samples x;
  RecordingSink sink;
  ExampleRun(x).WriteTo(sink, &x.world());
  const Row& r0 = RowAt(sink.events, 0);
  EXPECT_EQ(r0.m, (std::vector<float>{0.1f, 0.2f, 0.1f}));
  EXPECT_EQ(r0.s, (std::vector<float>{0.3f}));
  EXPECT_EQ(r0.s_next, (std::vector<float>{0.4f}));
  EXPECT_EQ(r0.region, 0u);
  EXPECT_EQ(r0.error, 0.5);
  EXPECT_EQ(r0.progress, 0.05);
  EXPECT_TRUE(r0.greedy);  // no command recorded
  const Row& r2 = RowAt(sink.events, 2);
  EXPECT_EQ(r2.region, 1u);
  EXPECT_EQ(r2.error, 0.25);
  EXPECT_FALSE(r2.greedy);  // the first command's flag
}

TEST(RecordedRun, LabelsComeFromTheWorldAndMinusOneWhereItRefuses) {
  Samples x;
  RecordingSink sink;
  ExampleRun(x).WriteTo(sink, &x.world());
  EXPECT_EQ(RowAt(sink.events, 0).labels, std::vector<int>{0});   // frequency 0.1: f1
  EXPECT_EQ(RowAt(sink.events, 2).labels, std::vector<int>{1});   // 0.5: f2
  EXPECT_EQ(RowAt(sink.events, 5).labels, std::vector<int>{-1});  // distance -5 refused
  RecordingSink unlabelled;
  ExampleRun(x).WriteTo(unlabelled, nullptr);
  ASSERT_EQ(unlabelled.events.size(), 7u);
  EXPECT_TRUE(RowAt(unlabelled.events, 0).labels.empty());
}

TEST(RecordedRun, TheFirstWorldSpecCounts) {
  Samples x;
  RecordedRun run;
  EXPECT_FALSE(run.spec().has_value());
  x.Spec(run);
  Experiment e;
  e.world = WorldKind::kPlayground;
  const dds::WorldSpecSample other(MakeWorld(e)->spec(), "r", 10);
  run.OnWorldSpec(other.get());
  EXPECT_EQ(run.world_name(), "toy_room");
  EXPECT_EQ(*run.spec(), x.world().spec());
}

TEST(LabelWorld, TheRecordedWorldUnlessTheConfigNamesAnother) {
  EXPECT_NE(LabelWorld(std::nullopt, "toy_room"), nullptr);
  EXPECT_EQ(LabelWorld(std::nullopt, "toy_room")->LabelNames(), std::vector<std::string>{"zone"});
  Experiment play;
  play.world = WorldKind::kPlayground;
  EXPECT_NE(LabelWorld(play, "playground"), nullptr);
  EXPECT_EQ(LabelWorld(play, "toy_room"), nullptr);
  EXPECT_EQ(LabelWorld(std::nullopt, "a_real_robot"), nullptr);
}

}  // namespace
}  // namespace iac::tools

// ---- exit codes of info, cat and export on damaged files and unknown topics

namespace iac::tools {
namespace {

// A small complete recording: one channel, "iac/transition", two messages.
std::filesystem::path SmallRecording(const std::string& name) {
  const auto path = std::filesystem::path(::testing::TempDir()) / name;
  auto w = mcap::McapWriter::Create(path);
  const std::uint16_t schema = w->AddSchema("t", "omgidl", std::string("struct t { long x; };"));
  const std::uint16_t ch = w->AddChannel(schema, "iac/transition", "cdr");
  const std::vector<std::uint8_t> data = {0, 1, 0, 0, 7, 0, 0, 0};
  for (std::uint32_t i = 0; i < 2; ++i) w->Write(mcap::Message{ch, i, 1 + i, 1 + i, data});
  w->Close();
  return path;
}

TEST(ToolExitCodes, InfoOfAnEmptyOrCorruptFileFails) {
  const auto good = SmallRecording("good.mcap");
  std::ostringstream out;
  EXPECT_EQ(Info(good.string(), false, out), 0);
  const auto empty = std::filesystem::path(::testing::TempDir()) / "empty.mcap";
  std::ofstream(empty).close();
  EXPECT_EQ(Info(empty.string(), false, out), 1);
  // The good file with one byte of its first chunk flipped and no summary
  // (cut before the footer): the scan meets a bad CRC.
  std::ifstream in(good, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  bytes = bytes.substr(0, bytes.size() - 40);
  bytes[bytes.size() / 3] = static_cast<char>(bytes[bytes.size() / 3] ^ 0x5a);
  const auto bad = std::filesystem::path(::testing::TempDir()) / "bad.mcap";
  std::ofstream(bad, std::ios::binary) << bytes;
  EXPECT_NE(Info(bad.string(), false, out), 0);
}

TEST(ToolExitCodes, AnUnknownTopicIsAUsageError) {
  const auto good = SmallRecording("topics.mcap");
  Filter f;
  f.include = {"iac/no_such_topic"};
  std::ostringstream out;
  EXPECT_EQ(Cat(good.string(), f, 0, out), 2);
  EXPECT_EQ(out.str(), "");  // nothing printed
  const auto dir = std::filesystem::path(::testing::TempDir()) / "export";
  EXPECT_EQ(Export(good.string(), f, "csv", dir.string(), out), 2);
  f.include = {"iac/trans*"};
  EXPECT_EQ(Cat(good.string(), f, 0, out), 0);
  EXPECT_NE(out.str().find("iac/transition"), std::string::npos);
}

TEST(ToolExitCodes, UnmatchedNamesThePatternThatMatchesNothing) {
  Filter f;
  f.include = {"iac/*", "x/y"};
  EXPECT_EQ(f.Unmatched({"iac/transition"}), std::optional<std::string>("x/y"));
  f.include = {"iac/*"};
  EXPECT_EQ(f.Unmatched({"iac/transition"}), std::nullopt);
  f.include = {};
  EXPECT_EQ(f.Unmatched({}), std::nullopt);
}

}  // namespace
}  // namespace iac::tools
