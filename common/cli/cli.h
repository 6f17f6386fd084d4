// The command-line contract of every executable (docs/cli.md): exit 0 on
// success (and for --help), 1 on a runtime failure, 2 on a usage or
// configuration error; IAC_DOMAIN is the default DDS domain.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

namespace iac::cli {

inline constexpr int kOk = 0;
inline constexpr int kFailure = 1;
inline constexpr int kUsage = 2;

// Parses the command line into `app`. Returns nullopt when the program is to
// go on; otherwise the code to exit with: 0 after printing --help, 2 after
// printing a usage error (CLI11's own codes, such as 105 for a missing file,
// are folded into 2). Usage errors read "PROGRAM: error: WHAT".
inline std::optional<int> Parse(CLI::App& app, int argc, char** argv) {
  const std::string program =
      argc > 0 ? std::filesystem::path(argv[0]).filename().string() : app.get_name();
  app.failure_message([program](const CLI::App* a, const CLI::Error& e) {
    return program + ": error: " + CLI::FailureMessage::simple(a, e);
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kUsage;
  }
  return std::nullopt;
}

// The DDS domain to use when no --domain is given: IAC_DOMAIN if it is set to
// a number in [0, 232], else `fallback`. Throws CLI::ValidationError (a usage
// error) for any other value of IAC_DOMAIN.
inline std::uint32_t DefaultDomain(std::uint32_t fallback = 0) {
  const char* v = std::getenv("IAC_DOMAIN");
  if (v == nullptr || *v == '\0') return fallback;
  char* end = nullptr;
  const unsigned long d = std::strtoul(v, &end, 10);
  if (*end != '\0' || d > 232) {
    throw CLI::ValidationError("IAC_DOMAIN",
                               std::string("'") + v + "' is not a domain in [0, 232]");
  }
  return static_cast<std::uint32_t>(d);
}

}  // namespace iac::cli
