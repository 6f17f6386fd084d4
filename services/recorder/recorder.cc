#include "services/recorder/recorder.h"

#include <spdlog/spdlog.h>

#include <stdexcept>
#include <type_traits>

#include "common/dds/convert.h"
#include "common/dds/json.h"

namespace iac::svc {

namespace {
// How long the topics must be quiet, once the stack is done, before the
// recorder is done too (the last samples may trail the last status).
constexpr auto kQuiet = std::chrono::milliseconds(300);
constexpr auto kFlushPeriod = std::chrono::milliseconds(100);
}  // namespace

Recorder::Recorder(const dds::ServiceOptions& opts, const Experiment& config,
                   const std::string& out)
    : Service(std::string(dds::kRecorder), opts, config),
      out_path_(out),
      spec_topic_(dds::MakeTopic<iac_msgs_WorldSpec>(participant_)),
      sensor_topic_(dds::MakeTopic<iac_msgs_SensorState>(participant_)),
      command_topic_(dds::MakeTopic<iac_msgs_MotorCommand>(participant_)),
      transition_topic_(dds::MakeTopic<iac_msgs_Transition>(participant_)),
      error_topic_(dds::MakeTopic<iac_msgs_PredictionError>(participant_)),
      split_topic_(dds::MakeTopic<iac_msgs_RegionSplit>(participant_)),
      stats_topic_(dds::MakeTopic<iac_msgs_RegionStats>(participant_)),
      progress_topic_(dds::MakeTopic<iac_msgs_LearningProgress>(participant_)),
      spec_reader_(AddReader(spec_topic_)),
      sensor_reader_(AddReader(sensor_topic_)),
      command_reader_(AddReader(command_topic_)),
      transition_reader_(AddReader(transition_topic_)),
      error_reader_(AddReader(error_topic_)),
      split_reader_(AddReader(split_topic_)),
      stats_reader_(AddReader(stats_topic_)),
      progress_reader_(AddReader(progress_topic_)),
      status_reader_(AddReader(status_topic_)) {
  out_ = std::fopen(out_path_.c_str(), "w");
  if (!out_) throw std::runtime_error("cannot write the recording '" + out_path_ + "'");
  buf_.resize(1 << 20);
  std::setvbuf(out_, buf_.data(), _IOFBF, buf_.size());
  last_sample_ = last_flush_ = std::chrono::steady_clock::now();
  spdlog::info("recording every topic into {}", out_path_);
}

Recorder::~Recorder() {
  if (out_) std::fclose(out_);
  std::string counts;
  for (std::size_t i = 0; i < dds::kTopicCount; ++i) {
    counts += std::string(i ? ", " : "") + dds::TopicTable()[i].name + " " + std::to_string(counts_[i]);
  }
  spdlog::info("recorded: {}", counts);
}

template <class T>
void Recorder::Drain(dds::Reader<T>& reader) {
  const dds::TopicId id = dds::TopicTraits<T>::kId;
  const auto index = static_cast<std::size_t>(id);
  const char* name = dds::Info(id).name;
  const std::size_t n = reader.TakeAll([&](const T& m, const dds_sample_info_t& info) {
    const auto recv = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
    auto w = writers_.find(info.publication_handle);
    if (w == writers_.end() || w->second.empty()) {
      w = writers_.insert_or_assign(info.publication_handle,
                                    reader.WriterParticipant(info.publication_handle)).first;
    }
    nlohmann::json line = {{"topic", name},
                           {"seq", counts_[index]++},
                           {"recv_ns", recv},
                           {"source_ns", info.source_timestamp},
                           {"writer", w->second},
                           {"sample", dds::ToJson(m)}};
    // Replace, not throw, on a malformed string in a sample.
    const std::string text = line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    std::fwrite(text.data(), 1, text.size(), out_);
    std::fputc('\n', out_);
    if constexpr (std::is_same_v<T, iac_msgs_ServiceStatus>) {
      if (dds::View(m.run_id) == run_id_) {
        services_[std::string(dds::View(m.service))] = {std::string(dds::View(m.role)),
                                                        std::string(dds::View(m.state))};
      }
    }
  });
  if (n == 0) return;
  CountReceived(n);
  dirty_ = true;
  if constexpr (!std::is_same_v<T, iac_msgs_ServiceStatus>) {
    last_sample_ = std::chrono::steady_clock::now();
  }
}

void Recorder::Flush() {
  if (!dirty_) return;
  if (std::fflush(out_) != 0) throw std::runtime_error("cannot write the recording '" + out_path_ + "'");
  dirty_ = false;
}

bool Recorder::StackDone() const {
  for (const std::string& role : opts_.stack) {
    if (role == dds::kRecorder) continue;
    bool seen = false;
    for (const auto& [name, rs] : services_) {
      if (rs.first != role) continue;
      seen = true;
      if (rs.second != "done") return false;
    }
    if (!seen) return false;
  }
  return true;
}

void Recorder::Poll() {
  Drain(spec_reader_);
  Drain(sensor_reader_);
  Drain(command_reader_);
  Drain(transition_reader_);
  Drain(error_reader_);
  Drain(split_reader_);
  Drain(stats_reader_);
  Drain(progress_reader_);
  Drain(status_reader_);
  const auto now = std::chrono::steady_clock::now();
  if (now - last_flush_ >= kFlushPeriod) {
    Flush();
    last_flush_ = now;
  }
  if (state() == "ready" && counts_[static_cast<std::size_t>(dds::TopicId::kSensorState)] > 0) {
    SetState("running");
  }
  if (state() == "running" && StackDone() && now - last_sample_ >= kQuiet) {
    Flush();
    SetState("done");
  }
}

}  // namespace iac::svc
