#include "common/dds/status.h"

#include <array>
#include <utility>

namespace iac::dds {
namespace {

constexpr std::array<std::pair<Role, std::string_view>, 6> kRoles = {{
    {Role::kWorldBridge, "world_bridge"},
    {Role::kPredictor, "predictor"},
    {Role::kAssessor, "assessor"},
    {Role::kSelector, "selector"},
    {Role::kRecorder, "recorder"},
    {Role::kTool, "tool"},
}};

constexpr std::array<std::pair<State, std::string_view>, 7> kStates = {{
    {State::kStarting, "starting"},
    {State::kReady, "ready"},
    {State::kRunning, "running"},
    {State::kDone, "done"},
    {State::kStopping, "stopping"},
    {State::kFailed, "failed"},
    {State::kWaiting, "waiting"},
}};

template <class E, std::size_t N>
std::string_view Name(const std::array<std::pair<E, std::string_view>, N>& names, E value) {
  for (const auto& [e, text] : names) {
    if (e == value) return text;
  }
  return "unknown";
}

template <class E, std::size_t N>
std::optional<E> Parse(const std::array<std::pair<E, std::string_view>, N>& names,
                       std::string_view text) {
  for (const auto& [e, name] : names) {
    if (name == text) return e;
  }
  return std::nullopt;
}

}  // namespace

std::string_view ToString(Role role) { return Name(kRoles, role); }
std::string_view ToString(State state) { return Name(kStates, state); }
std::optional<Role> RoleFromString(std::string_view text) { return Parse(kRoles, text); }
std::optional<State> StateFromString(std::string_view text) { return Parse(kStates, text); }

}  // namespace iac::dds
