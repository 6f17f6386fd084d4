// The topics of the stack (docs/topics.md is the table in prose):
// their names, types, QoS profiles and which service roles read them, so that
// a writer can tell when every reader the run needs has matched it.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "common/dds/dds.h"
#include "common/dds/status.h"
#include "idl/iac.h"

namespace iac::dds {

// The service roles' text (ToString(Role)): on the command line (--stack),
// in the topic table and in reader tags.
inline constexpr std::string_view kWorldBridge = "world_bridge";
inline constexpr std::string_view kPredictor = "predictor";
inline constexpr std::string_view kAssessor = "assessor";
inline constexpr std::string_view kSelector = "selector";
inline constexpr std::string_view kRecorder = "recorder";
inline constexpr std::string_view kTool = "tool";
// The roles a lockstep run cannot do without.
std::vector<std::string> DefaultStack();

enum class TopicId {
  kWorldSpec,
  kSensorState,
  kMotorCommand,
  kTransition,
  kPredictionError,
  kRegionSplit,
  kRegionStats,
  kLearningProgress,
  kServiceStatus,
  kRegionHandover,
  kPredictorMembership,
};
inline constexpr std::size_t kTopicCount = 11;

// One row of the topic table.
struct TopicInfo {
  TopicId id;
  const char* name;                       // the DDS topic name
  const char* type;                       // the IDL type
  std::vector<std::string_view> readers;  // roles that subscribe to it
  std::vector<std::string_view> writers;  // the only roles that may write it (pins.h)
};

const std::array<TopicInfo, kTopicCount>& TopicTable();
const TopicInfo& Info(TopicId id);
// The QoS profile of topic `id` (dds.h), for writers and readers alike.
Qos TopicQos(TopicId id);

// The user data a reader of `role` in run `run_id` declares, and the test
// a writer applies to it.
std::string ReaderTag(std::string_view role, std::string_view run_id);
inline std::string ReaderTag(Role role, std::string_view run_id) {
  return ReaderTag(ToString(role), run_id);
}

#define IAC_DDS_TOPIC(T, ID)                                                \
  template <>                                                               \
  struct TopicTraits<T> {                                                   \
    static const dds_topic_descriptor_t* descriptor() { return &T##_desc; } \
    static constexpr TopicId kId = ID;                                      \
  };
IAC_DDS_TOPIC(iac_msgs_WorldSpec, TopicId::kWorldSpec)
IAC_DDS_TOPIC(iac_msgs_SensorState, TopicId::kSensorState)
IAC_DDS_TOPIC(iac_msgs_MotorCommand, TopicId::kMotorCommand)
IAC_DDS_TOPIC(iac_msgs_Transition, TopicId::kTransition)
IAC_DDS_TOPIC(iac_msgs_PredictionError, TopicId::kPredictionError)
IAC_DDS_TOPIC(iac_msgs_RegionSplit, TopicId::kRegionSplit)
IAC_DDS_TOPIC(iac_msgs_RegionStats, TopicId::kRegionStats)
IAC_DDS_TOPIC(iac_msgs_LearningProgress, TopicId::kLearningProgress)
IAC_DDS_TOPIC(iac_msgs_ServiceStatus, TopicId::kServiceStatus)
IAC_DDS_TOPIC(iac_msgs_RegionHandover, TopicId::kRegionHandover)
IAC_DDS_TOPIC(iac_msgs_PredictorMembership, TopicId::kPredictorMembership)
#undef IAC_DDS_TOPIC

// Creates the topic of type T with its table name and QoS.
template <class T>
Topic<T> MakeTopic(const Participant& p) {
  const TopicId id = TopicTraits<T>::kId;
  return Topic<T>(p, Info(id).name, TopicQos(id));
}

// A writer of T with its topic's QoS, declaring `tag` (WriterTag, pins.h) in
// its user data; an empty tag declares none (its samples are foreign to every
// service, docs/topics.md).
template <class T>
Writer<T> MakeWriter(const Participant& p, const Topic<T>& topic, const std::string& tag = "") {
  Qos q = TopicQos(TopicTraits<T>::kId);
  if (!tag.empty()) q.UserData(tag);
  return Writer<T>(p, topic, q);
}

// A reader of T with its topic's QoS, declaring `tag` (ReaderTag) in its user
// data; an empty tag declares none (a monitor that no writer waits for).
// With `ignore_own`, it never receives what `p` writes.
template <class T>
Reader<T> MakeReader(const Participant& p, const Topic<T>& topic, const std::string& tag,
                     const Listener* listener = nullptr, bool ignore_own = false) {
  Qos q = TopicQos(TopicTraits<T>::kId);
  if (!tag.empty()) q.UserData(tag);
  if (ignore_own) q.IgnoreOwnParticipant();
  return Reader<T>(p, topic, q, listener);
}

}  // namespace iac::dds
