// iac-tool filter and merge (docs/tools.md): new recordings made of the
// messages of others, written with the project's McapWriter from what
// McapReader reads, so that the output is a valid MCAP file with the same
// schemas, channels (metadata included), attachments and metadata records.
// Each returns the exit code (docs/cli.md): 0 written; 1 an input damaged
// (corrupt: what precedes the damage is written) or the output not
// writable; 2 a bad command line or an input that is not MCAP or lacks what
// was asked for.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "services/tools/tools.h"

namespace iac::mcap {
struct MessageView;
}  // namespace iac::mcap

namespace iac::tools {

// The `step` field of a recorded stack sample, decoded with Cyclone's CDR
// code (every stack type has one; the recorder's sequence checks and
// `export` read the same field); nullopt for a topic that is not the
// stack's, a message that is not `cdr`, or bytes that do not decode.
std::optional<std::uint64_t> RecordedStep(const mcap::MessageView& v);

struct FilterOptions {
  Filter topics;
  // Inclusive step range: a message is kept when its step lies in
  // [start_step, end_step]; messages without a step are then left out.
  std::optional<std::uint64_t> start_step, end_step;
  // Log-time range in nanoseconds, as `mcap filter`: [start_time, end_time).
  std::optional<std::uint64_t> start_time, end_time;
  // Keep every iac/world_spec sample whatever the ranges (export
  // --runner-layout and replay need it; its step is 0).
  bool with_world_spec = false;
};

// Writes the messages of `in` that `o` keeps, in file order, into `out`
// (created or truncated; never `in` itself). Every channel of a kept topic
// is written, with or without messages.
int FilterRecording(const std::string& in, const std::string& out, const FilterOptions& o,
                    std::ostream& report);

// Writes the messages of every input into `out`, ordered by log time (ties:
// the earlier input first; each input is read in file order). Identical
// schemas and channels become one; channels of one topic whose schemas
// differ are refused (exit 2), naming both files; channels of one topic and
// schema whose metadata (QoS) differ are kept apart, with a warning.
// Identical attachments and metadata records are written once.
int MergeRecordings(const std::vector<std::string>& in, const std::string& out,
                    std::ostream& report);

}  // namespace iac::tools
