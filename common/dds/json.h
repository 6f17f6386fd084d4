// Every topic's sample as JSON, field for field with the IDL's names (the
// first recorder writes these as JSON lines; tests read them back). Floats
// are written so that they read back to the same value.
#pragma once

#include <nlohmann/json.hpp>

#include "idl/iac.h"

namespace iac::dds {

nlohmann::json ToJson(const iac_msgs_WorldSpec& m);
nlohmann::json ToJson(const iac_msgs_SensorState& m);
nlohmann::json ToJson(const iac_msgs_MotorCommand& m);
nlohmann::json ToJson(const iac_msgs_Transition& m);
nlohmann::json ToJson(const iac_msgs_PredictionError& m);
nlohmann::json ToJson(const iac_msgs_RegionSplit& m);
nlohmann::json ToJson(const iac_msgs_RegionStats& m);
nlohmann::json ToJson(const iac_msgs_LearningProgress& m);
nlohmann::json ToJson(const iac_msgs_ServiceStatus& m);
nlohmann::json ToJson(const iac_msgs_RegionHandover& m);
nlohmann::json ToJson(const iac_msgs_PredictorMembership& m);

}  // namespace iac::dds
