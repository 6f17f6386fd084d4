// Fuzz target: the MCAP reader (common/mcap, docs/mcap.md) on any bytes.
// The input is opened as a recording twice, with the summary (the fast
// path) and without it (a scan of the data section); each time it runs what
// `iac-tool info` runs (Info, FormatInfo), iterates every message, reads the
// metadata and attachments through the indexes, and runs the deep Check().
// The contract under test: a bad file throws McapError (what() says why) or
// opens with a ScanStatus that says where it ends; nothing else escapes, and
// nothing crashes, leaks or reads out of bounds. docs/fuzzing.md.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/mcap/reader.h"

namespace {

using iac::mcap::McapError;
using iac::mcap::McapReader;
using iac::mcap::MessageView;
using iac::mcap::ReaderOptions;

// Touches every byte a caller could touch, so that a view out of bounds is
// a read ASan sees.
std::uint32_t Touch(const MessageView& v) {
  std::uint32_t sum = 0;
  for (std::uint8_t b : v.message.data) sum += b;
  sum += static_cast<std::uint32_t>(v.channel->topic.size());
  if (v.schema) sum += static_cast<std::uint32_t>(v.schema->name.size());
  return sum;
}

// One reading of the bytes with `options`; McapError is the expected
// refusal of a bad file.
void ReadAll(const std::uint8_t* data, std::size_t size, const ReaderOptions& options) {
  try {
    McapReader r = McapReader::FromBytes(std::vector<std::uint8_t>(data, data + size), options);
    const std::string text = iac::mcap::FormatInfo(r.Info());
    volatile std::uint32_t sink = static_cast<std::uint32_t>(text.size());
    r.ForEachMessage([&](const MessageView& v) {
      sink = sink + Touch(v);
      return true;
    });
    for (const auto& m : r.ReadMetadata()) sink = sink + static_cast<std::uint32_t>(m.name.size());
    for (const auto& a : r.ReadAttachments())
      sink = sink + static_cast<std::uint32_t>(a.data.size());
    sink = sink + static_cast<std::uint32_t>(r.Check().size());
  } catch (const McapError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ReadAll(data, size, ReaderOptions{});
  ReaderOptions scan;
  scan.use_summary = false;
  ReadAll(data, size, scan);
  return 0;
}
