// The first recorder (DESIGN §4; the MCAP recorder is the next issue):
// subscribes to every topic and writes every sample it receives as one JSON
// line, {"topic", "seq", "recv_ns", "source_ns", "writer", "sample"} (writer:
// the GUID of the writing participant), flushing at least
// every 100 ms. It stops once every other role of the stack reports done and
// the topics have been quiet for a moment, or on SIGINT/SIGTERM.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "common/dds/service.h"

namespace iac::svc {

class Recorder final : public dds::Service {
 public:
  // Throws std::runtime_error if `out` cannot be written.
  Recorder(const dds::ServiceOptions& opts, const Experiment& config, const std::string& out);
  ~Recorder() override;

  // Samples written per topic, in TopicTable() order.
  const std::array<std::uint64_t, dds::kTopicCount>& counts() const { return counts_; }

 protected:
  void Poll() override;

 private:
  template <class T>
  void Drain(dds::Reader<T>& reader);
  void Flush();
  bool StackDone() const;

  std::string out_path_;
  std::FILE* out_ = nullptr;
  std::vector<char> buf_;
  dds::Topic<iac_msgs_WorldSpec> spec_topic_;
  dds::Topic<iac_msgs_SensorState> sensor_topic_;
  dds::Topic<iac_msgs_MotorCommand> command_topic_;
  dds::Topic<iac_msgs_Transition> transition_topic_;
  dds::Topic<iac_msgs_PredictionError> error_topic_;
  dds::Topic<iac_msgs_RegionSplit> split_topic_;
  dds::Topic<iac_msgs_RegionStats> stats_topic_;
  dds::Topic<iac_msgs_LearningProgress> progress_topic_;
  dds::Reader<iac_msgs_WorldSpec> spec_reader_;
  dds::Reader<iac_msgs_SensorState> sensor_reader_;
  dds::Reader<iac_msgs_MotorCommand> command_reader_;
  dds::Reader<iac_msgs_Transition> transition_reader_;
  dds::Reader<iac_msgs_PredictionError> error_reader_;
  dds::Reader<iac_msgs_RegionSplit> split_reader_;
  dds::Reader<iac_msgs_RegionStats> stats_reader_;
  dds::Reader<iac_msgs_LearningProgress> progress_reader_;
  dds::Reader<iac_msgs_ServiceStatus> status_reader_;

  std::array<std::uint64_t, dds::kTopicCount> counts_{};
  // The participant GUID of each writer seen, by publication handle.
  std::map<dds_instance_handle_t, std::string> writers_;
  std::map<std::string, std::pair<std::string, std::string>> services_;  // name -> (role, state)
  std::chrono::steady_clock::time_point last_sample_, last_flush_;
  bool dirty_ = false;
};

}  // namespace iac::svc
