// Fuzz target: every sample type of idl/iac.idl as it arrives from the wire
// (docs/topics.md). The first input byte picks the type (modulo the
// stack topics, in TopicTable() order); the rest is the serialized sample,
// encapsulation header and CDR, as DDS carries it and the recorder stores
// it. The bytes are decoded with the project's raw path (DecodedSample,
// common/dds/raw.h), printed as `iac-tool cat` prints them (SampleJson), and
// validated as the service that reads the type validates it
// (common/dds/convert.h, WorldSpec's checks), against the toy room's and the
// playground's specs. The contract under test: bad bytes throw CdrError, a
// bad sample throws SampleError or std::invalid_argument with the reason;
// nothing else escapes, and nothing crashes, leaks or hits undefined
// behaviour. docs/fuzzing.md.
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>

#include "common/dds/convert.h"
#include "common/dds/raw.h"
#include "common/dds/shard_wire.h"
#include "common/dds/status.h"
#include "common/iac/step.h"
#include "common/worlds/playground.h"
#include "common/worlds/toy_room.h"

namespace {

using namespace iac;
using dds::TopicId;

// The specs the services validate against: those of the two worlds.
const WorldSpec& SpecOf(bool playground) {
  static const WorldSpec toy = ToyRoom().spec();
  static const WorldSpec play = Playground().spec();
  return playground ? play : toy;
}

// Runs `check`, which may refuse the sample with std::invalid_argument
// (SampleError is one).
template <class F>
void Refusable(F&& check) {
  try {
    check();
  } catch (const std::invalid_argument&) {
  }
}

// The checks of the services that read the sample, against `spec`.
void Validate(TopicId id, const void* sample, const WorldSpec& spec) {
  switch (id) {
    case TopicId::kWorldSpec:
      return Refusable([&] { dds::ToWorldSpec(*static_cast<const iac_msgs_WorldSpec*>(sample)); });
    case TopicId::kSensorState: {
      const auto& m = *static_cast<const iac_msgs_SensorState*>(sample);
      return Refusable([&] { spec.CheckSensors(dds::Values(m.values)); });
    }
    case TopicId::kMotorCommand: {
      const auto& m = *static_cast<const iac_msgs_MotorCommand*>(sample);
      return Refusable([&] { spec.CheckAction(dds::Values(m.values)); });
    }
    case TopicId::kTransition:
      return Refusable(
          [&] { dds::CheckTransition(*static_cast<const iac_msgs_Transition*>(sample), spec); });
    case TopicId::kPredictionError: {
      const auto& m = *static_cast<const iac_msgs_PredictionError*>(sample);
      return Refusable([&] {
        dds::CheckFinite(m.error, "error");
        dds::CheckFinite(m.progress, "progress");
      });
    }
    case TopicId::kRegionSplit: {
      const auto& m = *static_cast<const iac_msgs_RegionSplit*>(sample);
      return Refusable([&] {
        CheckSplitFits(dds::ToSplitEvent(m), spec);
        dds::LeftOwners(m);
        dds::RightOwners(m);
      });
    }
    case TopicId::kPredictorMembership:
      return Refusable(
          [&] { dds::ToMembership(*static_cast<const iac_msgs_PredictorMembership*>(sample)); });
    case TopicId::kRegionHandover:
      return Refusable(
          [&] { dds::ToHandover(*static_cast<const iac_msgs_RegionHandover*>(sample), spec); });
    case TopicId::kRegionStats:
      return Refusable([&] {
        CheckOutcomeFits(
            dds::ToStatsRecord(*static_cast<const iac_msgs_RegionStats*>(sample)).mean_outcome,
            spec);
      });
    case TopicId::kLearningProgress:
      return Refusable(
          [&] { dds::ToProgressRecord(*static_cast<const iac_msgs_LearningProgress*>(sample)); });
    case TopicId::kServiceStatus: {
      const auto& m = *static_cast<const iac_msgs_ServiceStatus*>(sample);
      (void)dds::ToString(dds::RoleOf(m));
      (void)dds::ToString(dds::StateOf(m));
      return Refusable([&] { dds::CheckRun(m.run_id, "run"); });
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto& topics = dds::StackRawTopics();
  const dds::RawTopic& topic = topics[data[0] % topics.size()];
  try {
    const dds::DecodedSample s(topic.desc, std::span<const std::uint8_t>(data + 1, size - 1));
    // As iac-tool cat prints it (invalid UTF-8 replaced).
    (void)dds::SampleJson(*topic.id, s.get())
        .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    Validate(*topic.id, s.get(), SpecOf(false));
    Validate(*topic.id, s.get(), SpecOf(true));
  } catch (const dds::CdrError&) {
  }
  return 0;
}
