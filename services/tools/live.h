// iac-tool list and hz (docs/tools.md): what runs on a domain, as
// `ros2 topic list -v` and `ros2 topic hz` show it. Each returns the exit
// code (docs/cli.md) and writes its results to `out`, its messages to
// stderr.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/dds/discovery.h"
#include "services/tools/tools.h"

namespace iac::tools {

struct ListOptions {
  LiveOptions live;
  double window = 1.0;  // seconds of discovery before the list is read
  bool json = false;
};
// Every topic that a writer or reader of another participant has on the
// domain. 1 when none is seen within the window.
int List(const ListOptions& o, std::ostream& out);

// The topics of `writers` and `readers`, sorted by name, as `list --json`
// prints them: {"topics": [{topic, types, writers [...], readers [...]}]},
// each endpoint {guid, participant (the GUID prefix), user_data, and role,
// name, run where it declares the stack's tag}.
nlohmann::json Listing(const std::vector<dds::Endpoint>& writers,
                       const std::vector<dds::Endpoint>& readers);
// The text of `list`: a line per topic, then a line per endpoint.
std::string FormatListing(const nlohmann::json& listing);

// The rate of a series of timestamps (ns, any order): samples, and the
// periods between consecutive ones in time order (seconds): mean, min,
// max, population standard deviation; rate_hz = 1 / mean. With fewer than
// two samples every period and the rate are 0.
struct RateStats {
  std::uint64_t samples = 0;
  double rate_hz = 0, mean_s = 0, min_s = 0, max_s = 0, std_s = 0;
  std::int64_t first_ns = 0, last_ns = 0;
};
RateStats Rate(std::vector<std::int64_t> times_ns);

struct HzOptions {
  LiveOptions live;
  std::string topic;
  double window = 2.0;      // seconds of samples per report
  std::uint64_t count = 1;  // reports, then exit
  double wait = 5.0;        // seconds to wait for a writer
  bool json = false;
};
// Reports the rate of a live topic once per window, `count` times. 2 for a
// topic that is not the stack's; 1 when no writer is seen within `wait` or
// no sample comes.
int Hz(const HzOptions& o, std::ostream& out);

}  // namespace iac::tools
