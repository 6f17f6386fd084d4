#include "common/dds/topics.h"

#include <stdexcept>

namespace iac::dds {

std::vector<std::string> DefaultStack() {
  return {std::string(kWorldBridge), std::string(kPredictor), std::string(kAssessor),
          std::string(kSelector)};
}

const std::array<TopicInfo, kTopicCount>& TopicTable() {
  static const std::array<TopicInfo, kTopicCount> table = {{
      {TopicId::kWorldSpec,
       "iac/world_spec",
       "iac_msgs::WorldSpec",
       {kPredictor, kSelector, kRecorder},
       {kWorldBridge}},
      {TopicId::kSensorState,
       "iac/sensor_state",
       "iac_msgs::SensorState",
       {kSelector, kRecorder},
       {kWorldBridge}},
      {TopicId::kMotorCommand,
       "iac/motor_command",
       "iac_msgs::MotorCommand",
       {kWorldBridge, kRecorder},
       {kSelector}},
      {TopicId::kTransition,
       "iac/transition",
       "iac_msgs::Transition",
       {kPredictor, kRecorder},
       {kWorldBridge}},
      {TopicId::kPredictionError,
       "iac/prediction_error",
       "iac_msgs::PredictionError",
       {kPredictor, kAssessor, kRecorder},
       {kPredictor}},
      {TopicId::kRegionSplit,
       "iac/region_split",
       "iac_msgs::RegionSplit",
       {kPredictor, kAssessor, kSelector, kRecorder},
       {kPredictor}},
      {TopicId::kRegionStats,
       "iac/region_stats",
       "iac_msgs::RegionStats",
       {kSelector, kRecorder},
       {kPredictor}},
      {TopicId::kLearningProgress,
       "iac/learning_progress",
       "iac_msgs::LearningProgress",
       {kSelector, kRecorder},
       {kAssessor}},
      {TopicId::kServiceStatus,
       "iac/service_status",
       "iac_msgs::ServiceStatus",
       {kWorldBridge, kSelector, kRecorder},
       {kWorldBridge, kPredictor, kAssessor, kSelector, kRecorder, kTool}},
      {TopicId::kRegionHandover,
       "iac/region_handover",
       "iac_msgs::RegionHandover",
       {kPredictor, kRecorder},
       {kPredictor}},
      {TopicId::kPredictorMembership,
       "iac/predictor_membership",
       "iac_msgs::PredictorMembership",
       {kPredictor, kRecorder, kTool},
       {kPredictor}},
  }};
  return table;
}

const TopicInfo& Info(TopicId id) {
  const auto i = static_cast<std::size_t>(id);
  if (i >= kTopicCount) throw std::out_of_range("unknown topic id");
  return TopicTable()[i];
}

Qos TopicQos(TopicId id) {
  switch (id) {
    case TopicId::kWorldSpec:
    case TopicId::kRegionSplit:
    case TopicId::kPredictorMembership:
      return LatchedQos();
    case TopicId::kSensorState:  // the latest: where a restarted selector resumes
    case TopicId::kRegionStats:
    case TopicId::kLearningProgress:
      return StateQos();
    case TopicId::kServiceStatus:
      return HeartbeatQos();
    case TopicId::kMotorCommand:
    case TopicId::kTransition:
    case TopicId::kPredictionError:
    case TopicId::kRegionHandover:
      return StreamQos();
  }
  throw std::out_of_range("unknown topic id");
}

std::string ReaderTag(std::string_view role, std::string_view run_id) {
  return "iac-reader role=" + std::string(role) + " run=" + std::string(run_id);
}

}  // namespace iac::dds
