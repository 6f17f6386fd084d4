// A hostile participant on the run's domain (docs/topics.md, "Writer
// tags and pinning"): on every step it races the selector with a MotorCommand and the
// world bridge with a forged Transition, both with the right run id and step,
// from writers without a tag and from writers whose tag claims to be the
// selector and the world bridge. The run must equal the in-process run bit
// for bit; each service refuses and counts the foreign samples, logs each
// foreign writer once, and the recorder neither records them nor counts them
// as missed.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "common/dds/convert.h"
#include "common/dds/dds.h"
#include "common/dds/pins.h"
#include "common/dds/topics.h"
#include "common/iac/spec.h"
#include "tests/integration/stack.h"

namespace iac::testing {
namespace {

using namespace std::chrono_literals;

// The middle of each channel's range.
std::vector<float> Middles(const std::vector<Channel>& cs) {
  std::vector<float> v;
  for (const Channel& c : cs) v.push_back(static_cast<float>(0.5 * (c.lo + c.hi)));
  return v;
}

// The hostile participant: follows the world's steps on SensorState and
// answers each with a forged command and transition from every writer.
class Hostile {
 public:
  Hostile(std::uint32_t domain, const std::string& run)
      : run_(run),
        p_(static_cast<dds_domainid_t>(domain)),
        spec_t_(dds::MakeTopic<iac_msgs_WorldSpec>(p_)),
        sensor_t_(dds::MakeTopic<iac_msgs_SensorState>(p_)),
        command_t_(dds::MakeTopic<iac_msgs_MotorCommand>(p_)),
        transition_t_(dds::MakeTopic<iac_msgs_Transition>(p_)),
        status_t_(dds::MakeTopic<iac_msgs_ServiceStatus>(p_)),
        specs_(dds::MakeReader(p_, spec_t_, "")),
        sensors_(dds::MakeReader(p_, sensor_t_, "")) {
    const std::string selector = dds::WriterTag("selector", "selector", run);
    const std::string world = dds::WriterTag("world_bridge", "world_bridge", run);
    commands_.push_back(dds::MakeWriter(p_, command_t_));
    commands_.push_back(dds::MakeWriter(p_, command_t_, selector));
    transitions_.push_back(dds::MakeWriter(p_, transition_t_));
    transitions_.push_back(dds::MakeWriter(p_, transition_t_, world));
    statuses_.push_back(dds::MakeWriter(p_, status_t_, selector));
  }

  // Takes what came in and answers every new step; returns the steps raced.
  std::uint64_t Poll() {
    specs_.TakeAll([&](const iac_msgs_WorldSpec& m, const dds_sample_info_t&) {
      if (dds::View(m.run_id) == run_ && !spec_) spec_ = dds::ToWorldSpec(m);
    });
    sensors_.TakeAll([&](const iac_msgs_SensorState& m, const dds_sample_info_t&) {
      if (dds::View(m.run_id) != run_ || !spec_) return;
      Race(m.step, std::vector<float>(m.values._buffer, m.values._buffer + m.values._length));
    });
    return raced_;
  }
  std::string guid() const { return p_.guid(); }

 private:
  void Race(std::uint64_t step, const std::vector<float>& s) {
    const std::vector<float> motors = Middles(spec_->motors);
    std::vector<float> sm = motors;
    sm.insert(sm.end(), s.begin(), s.end());
    iac_msgs_MotorCommand c{};
    c.run_id = dds::Str(run_);
    c.step = step;
    c.values = dds::FloatSeq(motors);
    for (auto& w : commands_) w.Write(c);
    iac_msgs_Transition t{};
    t.run_id = dds::Str(run_);
    t.step = step;
    t.sm = dds::FloatSeq(sm);
    t.s_next = dds::FloatSeq(s);
    for (auto& w : transitions_) w.Write(t);
    iac_msgs_ServiceStatus st{};
    const std::string name = "selector", empty;
    st.service = dds::Str(name);
    st.role = dds::ToWire(dds::Role::kSelector);
    st.run_id = dds::Str(run_);
    st.step = step;
    st.state = dds::ToWire(dds::State::kDone);
    st.message = dds::Str(empty);
    st.waiting_for = dds::Str(empty);
    st.heartbeat = step + 1000000;
    for (auto& w : statuses_) w.Write(st);
    ++raced_;
  }

  std::string run_;
  dds::Participant p_;
  dds::Topic<iac_msgs_WorldSpec> spec_t_;
  dds::Topic<iac_msgs_SensorState> sensor_t_;
  dds::Topic<iac_msgs_MotorCommand> command_t_;
  dds::Topic<iac_msgs_Transition> transition_t_;
  dds::Topic<iac_msgs_ServiceStatus> status_t_;
  dds::Reader<iac_msgs_WorldSpec> specs_;
  dds::Reader<iac_msgs_SensorState> sensors_;
  std::vector<dds::Writer<iac_msgs_MotorCommand>> commands_;
  std::vector<dds::Writer<iac_msgs_Transition>> transitions_;
  std::vector<dds::Writer<iac_msgs_ServiceStatus>> statuses_;
  std::optional<WorldSpec> spec_;
  std::uint64_t raced_ = 0;
};

// The log lines of `path` that match `re`.
std::size_t CountLines(const std::filesystem::path& path, const std::regex& re) {
  std::ifstream f(path);
  std::size_t n = 0;
  for (std::string line; std::getline(f, line);) n += std::regex_search(line, re);
  return n;
}

TEST_F(StackTest, ForeignCommandsAndTransitionsOnEveryStepChangeNothing) {
  config_.steps = 1500;
  const CapturedRun ref = RunInProcess(config_);
  stack_ = std::make_unique<Stack>(dir_, config_, domain_);
  stack_->StartAll(0.5);
  // The stack's services hold their slots before the hostile's writers
  // appear: the first participant seen in a role holds it (common/dds/pins.h),
  // so the hostile comes once every service has seen every other, when the
  // world bridge starts the run.
  const std::regex started("every service of the stack is ready");
  ASSERT_TRUE(WaitUntil(60s, [&] {
    return CountLines(stack_->at("world_bridge").log(), started) > 0;
  })) << "the run did not start";
  Hostile hostile(domain_, config_.run_id);
  std::uint64_t raced = 0;
  WaitUntil(60s, [&] {
    raced = hostile.Poll();
    return !stack_->at("world_bridge").running();
  });
  ExpectCleanExit(30s, kAll);
  EXPECT_GE(raced, config_.steps / 2) << "the hostile raced too few steps to prove anything";

  const Recording rec = Recording::Load(stack_->recording(), hostile.guid());
  EXPECT_TRUE(rec.excluded.empty()) << "the recorder recorded foreign samples";
  ExpectSameRun(rec, ref);
  const auto status = rec.LastStatus();
  // The world bridge refuses both command writers, the predictor both
  // transition writers; every service refuses the forged status.
  for (const char* name : {"world_bridge", "predictor", "recorder"}) {
    ASSERT_TRUE(status.count(name)) << name;
    EXPECT_GT(status.at(name).at("foreign").get<std::uint64_t>(), raced) << name;
    EXPECT_EQ(status.at(name).at("refused"), 0u) << name << ": " << status.at(name).dump();
  }
  EXPECT_EQ(status.at("selector").at("state"), "done");
  // Each foreign writer is logged once, with its GUID.
  const std::regex command_line(
      R"(refused iac/motor_command from a foreign writer: writer [0-9a-f]{32})");
  EXPECT_EQ(CountLines(stack_->at("world_bridge").log(), command_line), 2u);
  const std::regex transition_line(
      R"(refused iac/transition from a foreign writer: writer [0-9a-f]{32})");
  EXPECT_EQ(CountLines(stack_->at("predictor").log(), transition_line), 2u);
  // The forged command writer and the forged status writer claim the
  // selector's slot, which the selector holds.
  EXPECT_EQ(CountLines(stack_->at("world_bridge").log(),
                       std::regex("declares to be the selector of run .* which participant")),
            2u);
  // The recorder: no sample of the run missed on any data topic (a
  // best-effort heartbeat may be lost under load, and is counted), and the
  // foreign samples counted apart, never as missed.
  EXPECT_EQ(CountLines(stack_->at("recorder").log(),
                       std::regex(R"(\] iac/(?!service_status)[a-z_]+: \d+ sample\(s\) missing)")),
            0u);
  EXPECT_EQ(
      CountLines(
          stack_->at("recorder").log(),
          std::regex(R"(missed samples: \d+ \(sequence gaps \d+, queue full 0, lost in DDS 0\))")),
      1u);
  EXPECT_EQ(CountLines(stack_->at("recorder").log(),
                       std::regex(R"(refused \d+ samples of writers not of the run)")),
            1u);
}

}  // namespace
}  // namespace iac::testing
