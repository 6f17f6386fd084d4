#include "common/dds/json.h"

#include "common/dds/convert.h"
#include "common/dds/status.h"

namespace iac::dds {
namespace {

nlohmann::json U64s(const dds_sequence_uint64& s) {
  const auto v = Values(s);
  return nlohmann::json(std::vector<std::uint64_t>(v.begin(), v.end()));
}

// A float array; each float widens exactly to a double, which nlohmann
// prints in its shortest round-trip form, so the float reads back unchanged.
nlohmann::json Floats(const dds_sequence_float& s) {
  nlohmann::json a = nlohmann::json::array();
  for (float v : Values(s)) a.push_back(static_cast<double>(v));
  return a;
}

nlohmann::json U32s(const dds_sequence_uint32& s) {
  return nlohmann::json(
      std::vector<std::uint32_t>(s._buffer, s._buffer + (s._buffer ? s._length : 0u)));
}

nlohmann::json Channels(const dds_sequence_iac_msgs_Channel& s) {
  nlohmann::json a = nlohmann::json::array();
  for (std::uint32_t i = 0; i < s._length; ++i) {
    a.push_back(
        {{"name", View(s._buffer[i].name)}, {"lo", s._buffer[i].lo}, {"hi", s._buffer[i].hi}});
  }
  return a;
}

}  // namespace

nlohmann::json ToJson(const iac_msgs_WorldSpec& m) {
  nlohmann::json prims = nlohmann::json::array();
  for (std::uint32_t i = 0; i < m.primitives._length; ++i) {
    const iac_msgs_Primitive& p = m.primitives._buffer[i];
    nlohmann::json dims = nlohmann::json::array();
    for (std::uint32_t j = 0; j < p.motor_dims._length; ++j)
      dims.push_back(p.motor_dims._buffer[j]);
    prims.push_back({{"name", View(p.name)}, {"motor_dims", dims}, {"off_value", p.off_value}});
  }
  return {{"run_id", View(m.run_id)},
          {"step", m.step},
          {"world", View(m.world)},
          {"motors", Channels(m.motors)},
          {"sensors", Channels(m.sensors)},
          {"primitives", prims},
          {"exclusive_primitives", m.exclusive_primitives},
          {"steps", m.steps}};
}

nlohmann::json ToJson(const iac_msgs_SensorState& m) {
  return {{"run_id", View(m.run_id)},
          {"step", m.step},
          {"values", Floats(m.values)},
          {"policy_draws", m.policy_draws},
          {"policy_visits", U64s(m.policy_visits)}};
}

nlohmann::json ToJson(const iac_msgs_MotorCommand& m) {
  return {{"run_id", View(m.run_id)},
          {"step", m.step},
          {"values", Floats(m.values)},
          {"greedy", m.greedy},
          {"region", m.region},
          {"expected_reward", m.expected_reward},
          {"progress_age", m.progress_age},
          {"policy_draws", m.policy_draws},
          {"policy_visits", U64s(m.policy_visits)}};
}

nlohmann::json ToJson(const iac_msgs_Transition& m) {
  return {{"run_id", View(m.run_id)},
          {"step", m.step},
          {"sm", Floats(m.sm)},
          {"s_next", Floats(m.s_next)}};
}

nlohmann::json ToJson(const iac_msgs_PredictionError& m) {
  return {{"run_id", View(m.run_id)},
          {"step", m.step},
          {"region", m.region},
          {"error", m.error},
          {"progress", m.progress},
          {"mean_error", m.mean_error},
          {"caused_split", m.caused_split}};
}

nlohmann::json ToJson(const iac_msgs_RegionSplit& m) {
  return {{"region", m.region},
          {"run_id", View(m.run_id)},
          {"step", m.step},
          {"left", m.left},
          {"right", m.right},
          {"dim", m.dim},
          {"cut", m.cut},
          {"left_count", m.left_count},
          {"right_count", m.right_count},
          {"left_owners", U32s(m.left_owners)},
          {"right_owners", U32s(m.right_owners)}};
}

nlohmann::json ToJson(const iac_msgs_RegionHandover& m) {
  return {
      {"region", m.region},
      {"run_id", View(m.run_id)},
      {"step", m.step},
      {"owners", U32s(m.owners)},
      {"rows", Floats(m.rows)},
      {"error_ring", std::vector<double>(m.error_ring._buffer,
                                         m.error_ring._buffer +
                                             (m.error_ring._buffer ? m.error_ring._length : 0u))},
      {"errors", m.errors},
      {"recent_sum", m.recent_sum},
      {"older_sum", m.older_sum},
      {"retry_at", m.retry_at}};
}

nlohmann::json ToJson(const iac_msgs_PredictorMembership& m) {
  return {{"run_id", View(m.run_id)}, {"epoch", m.epoch},   {"kind", m.kind}, {"change", m.change},
          {"subject", m.subject},     {"sender", m.sender}, {"step", m.step}, {"splits", m.splits}};
}

nlohmann::json ToJson(const iac_msgs_RegionStats& m) {
  return {{"region", m.region},
          {"run_id", View(m.run_id)},
          {"step", m.step},
          {"exemplars", m.exemplars},
          {"mean_outcome", Floats(m.mean_outcome)},
          {"step_samples", m.step_samples}};
}

nlohmann::json ToJson(const iac_msgs_LearningProgress& m) {
  return {{"region", m.region},
          {"run_id", View(m.run_id)},
          {"step", m.step},
          {"progress", m.progress},
          {"mean_error", m.mean_error},
          {"errors", m.errors},
          {"step_error", m.step_error},
          {"step_region", m.step_region},
          {"split", m.split},
          {"step_samples", m.step_samples}};
}

nlohmann::json ToJson(const iac_msgs_ServiceStatus& m) {
  return {{"service", View(m.service)},
          {"role", ToString(RoleOf(m))},
          {"run_id", View(m.run_id)},
          {"step", m.step},
          {"state", ToString(StateOf(m))},
          {"heartbeat", m.heartbeat},
          {"received", m.received},
          {"published", m.published},
          {"refused", m.refused},
          {"progress_age", m.progress_age},
          {"pid", m.pid},
          {"message", View(m.message)},
          {"waiting_for", View(m.waiting_for)},
          {"foreign", m.foreign}};
}

}  // namespace iac::dds
