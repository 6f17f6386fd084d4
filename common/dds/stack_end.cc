#include "common/dds/stack_end.h"

#include <spdlog/spdlog.h>

#include "common/dds/convert.h"
#include "common/dds/raw.h"

namespace iac::dds {

void StackEnd::Note(std::span<const std::uint8_t> bytes, const std::string& run_id,
                    Clock::time_point at) {
  try {
    DecodedSample s(&iac_msgs_ServiceStatus_desc, bytes);
    const auto& m = s.as<iac_msgs_ServiceStatus>();
    if (View(m.run_id) == run_id)
      services_[std::string(View(m.service))] = {RoleOf(m), StateOf(m), at};
  } catch (const CdrError& e) {
    spdlog::warn("an undecodable ServiceStatus: {}", e.what());
  }
}

bool StackEnd::Done(const std::vector<Role>& stack, Clock::time_point now,
                    std::optional<Role> except) const {
  for (const Role role : stack) {
    if (role == except) continue;
    bool done = false;
    for (const auto& [name, h] : services_) {
      if (h.role != role) continue;
      if (h.state == State::kDone) {
        done = true;
      } else if (now - h.at < gone_) {
        return false;
      }
    }
    if (!done) return false;
  }
  return true;
}

}  // namespace iac::dds
