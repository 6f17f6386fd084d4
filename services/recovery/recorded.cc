#include "services/recovery/recorded.h"

#include <spdlog/spdlog.h>

#include <stdexcept>
#include <thread>
#include <tuple>

#include "common/dds/convert.h"
#include "common/dds/raw.h"
#include "common/dds/shard_wire.h"
#include "common/mcap/reader.h"

namespace iac::svc {
namespace {

template <class Seq>
auto Copy(const Seq& s) {
  using V = std::remove_cv_t<std::remove_pointer_t<decltype(s._buffer)>>;
  return std::vector<V>(s._buffer, s._buffer + s._length);
}

// Keeps `v` under `key` in `m`, or checks it equals the one kept (`step`
// names it in the error).
template <class M, class K, class V>
void Keep(M& m, K key, V v, const char* what, std::uint64_t step,
          const std::filesystem::path& path) {
  const auto [it, fresh] = m.emplace(key, v);
  if (!fresh && !(it->second == v)) {
    throw std::runtime_error(path.string() + ": two different " + what + " samples of step " +
                             std::to_string(step));
  }
}

// Decodes `v` as T and hands it to `keep` if it is of run `run_id`; returns
// whether it was.
template <class T, class F>
bool OfRun(const dds_topic_descriptor_t* desc, const mcap::MessageView& v,
           const std::string& run_id, F keep) {
  dds::DecodedSample d(desc, v.message.data);
  const auto& m = d.as<T>();
  if (dds::View(m.run_id) != run_id) return false;
  keep(m);
  return true;
}

}  // namespace

RecordedRun ReadRecordedRun(const std::filesystem::path& path, const std::string& run_id) {
  RecordedRun run;
  try {
    mcap::McapReader r = mcap::McapReader::Open(path);
    const mcap::ScanStatus st = r.ForEachMessage([&](const mcap::MessageView& v) {
      const std::string& topic = v.channel->topic;
      bool ours = false;
      if (topic == "iac/transition") {
        ours = OfRun<iac_msgs_Transition>(&iac_msgs_Transition_desc, v, run_id, [&](const auto& m) {
          Keep(run.transitions, m.step, RecordedTransition{Copy(m.sm), Copy(m.s_next)},
               "transition", m.step, path);
        });
      } else if (topic == "iac/prediction_error") {
        ours = OfRun<iac_msgs_PredictionError>(
            &iac_msgs_PredictionError_desc, v, run_id, [&](const auto& m) {
              Keep(run.errors, m.step,
                   RecordedError{m.region, m.error, m.progress, m.mean_error, m.caused_split},
                   "error", m.step, path);
            });
      } else if (topic == "iac/motor_command") {
        ours = OfRun<iac_msgs_MotorCommand>(
            &iac_msgs_MotorCommand_desc, v, run_id, [&](const auto& m) {
              Keep(run.commands, m.step,
                   RecordedCommand{Copy(m.values), m.policy_draws, Copy(m.policy_visits)},
                   "command", m.step, path);
            });
      } else if (topic == "iac/region_split") {
        ours =
            OfRun<iac_msgs_RegionSplit>(&iac_msgs_RegionSplit_desc, v, run_id, [&](const auto& m) {
              Keep(run.splits, m.step, dds::ToSplitEvent(m), "split", m.step, path);
              Keep(run.split_owners, m.step,
                   std::make_pair(dds::LeftOwners(m), dds::RightOwners(m)), "split", m.step, path);
            });
      } else if (topic == "iac/predictor_membership") {
        ours = OfRun<iac_msgs_PredictorMembership>(
            &iac_msgs_PredictorMembership_desc, v, run_id, [&](const auto&) {
              run.membership.emplace_back(v.message.data.begin(), v.message.data.end());
            });
      } else if (topic == "iac/region_handover") {
        ours = OfRun<iac_msgs_RegionHandover>(
            &iac_msgs_RegionHandover_desc, v, run_id, [&](const auto&) {
              run.handovers.emplace_back(v.message.data.begin(), v.message.data.end());
            });
      } else if (topic == "iac/learning_progress") {
        ours = OfRun<iac_msgs_LearningProgress>(
            &iac_msgs_LearningProgress_desc, v, run_id, [&](const auto& m) {
              Keep(run.progress, std::make_pair(m.step, static_cast<RegionId>(m.region)),
                   m.progress, "learning progress", m.step, path);
            });
      }
      if (ours) ++run.messages;
      return true;
    });
    run.scan_end = st.complete() ? "complete" : st.reason;
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot recover from " + path.string() + ": " + e.what());
  }
  return run;
}

RecordedRun ReadSettledRun(const std::filesystem::path& path, const std::string& run_id,
                           std::chrono::milliseconds settle, std::chrono::milliseconds deadline) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  RecordedRun last = ReadRecordedRun(path, run_id);
  for (;;) {
    std::this_thread::sleep_for(settle);
    RecordedRun now = ReadRecordedRun(path, run_id);
    const auto size = [](const RecordedRun& r) {
      return std::make_tuple(r.transitions.size(), r.errors.size(), r.commands.size(),
                             r.splits.size(), r.progress.size(), r.handovers.size(),
                             r.membership.size());
    };
    if (size(now) == size(last)) return now;
    if (std::chrono::steady_clock::now() >= end) {
      throw std::runtime_error("the recording " + path.string() +
                               " is still growing: it does not hold the run's state yet");
    }
    last = std::move(now);
  }
}

RecordedRun ReadRunToRecover(const std::filesystem::path& path, const std::string& run_id) {
  using namespace std::chrono_literals;
  return ReadSettledRun(path, run_id, 1500ms, 30s);
}

}  // namespace iac::svc
