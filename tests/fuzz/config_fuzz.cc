// Fuzz target: the experiment config parser (common/config,
// docs/configuration.md) on any text. The whole input goes to
// ParseExperimentJson; its lines go to LoadExperiment as "a.b.c=value"
// overrides (the --set path, from an empty config). A config that parses is
// printed with ToJson, parsed back (it must be equal: ToJson's contract)
// and given to MakeWorld. The contract under test: bad text throws
// ConfigError naming the field or the problem; nothing else escapes, and
// nothing crashes, leaks or hits undefined behaviour. docs/fuzzing.md.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/config/config.h"

namespace {

using iac::ConfigError;
using iac::Experiment;

// What the programs do with a config once it parsed.
void UseConfig(const Experiment& e) {
  const std::string printed = iac::ToJson(e);
  if (!(iac::ParseExperimentJson(printed) == e)) {
    std::fprintf(stderr, "ToJson does not read back as the same config:\n%s", printed.c_str());
    std::abort();
  }
  try {
    (void)iac::MakeWorld(e);
  } catch (const ConfigError&) {
  }
}

// The input's lines, each one an override.
std::vector<std::string> Lines(std::string_view text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start <= text.size() && lines.size() < 64) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    lines.emplace_back(text.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    UseConfig(iac::ParseExperimentJson(text));
  } catch (const ConfigError&) {
  }
  try {
    UseConfig(iac::LoadExperiment(std::nullopt, Lines(text)));
  } catch (const ConfigError&) {
  }
  return 0;
}
