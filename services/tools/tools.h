// iac-tool's subcommands (docs/tools.md), as functions tests can call. Each
// returns the process exit code (0 fine, 1 failure, 2 bad input) and writes
// its results to `out`, its messages to stderr.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
}  // namespace CLI

namespace iac::tools {

struct Filter {
  std::vector<std::string> include;  // glob patterns of topic names (none: all)
  std::vector<std::string> exclude;
  bool Keeps(const std::string& topic) const;
  // The first include pattern that matches none of `topics`, if any.
  std::optional<std::string> Unmatched(const std::vector<std::string>& topics) const;
};

struct LiveOptions {
  std::uint32_t domain = 0;
  std::string dds_config;  // default: the repository's loopback XML
};
// Declares --domain (default: IAC_DOMAIN, else 0) and --dds-config on `c`.
// A bad IAC_DOMAIN is a usage error when the subcommand runs without
// --domain.
void AddLiveOptions(CLI::App* c, LiveOptions& live);

int Info(const std::string& file, bool json, std::ostream& out);
int Cat(const std::string& file, const Filter& f, std::uint64_t limit, std::ostream& out);
int Export(const std::string& file, const Filter& f, const std::string& format,
           const std::string& out_dir, std::ostream& out);
int ExportRunnerLayout(const std::string& file, const std::string& dir, std::ostream& out);
int Echo(const LiveOptions& o, const std::string& topic, std::uint64_t count, double timeout,
         std::ostream& out);

struct ReplayOptions {
  LiveOptions live;
  Filter filter;
  double rate = 1.0;                  // multiple of the recorded pace
  bool fast = false;                  // as fast as possible
  std::string run_id;                 // tag readers wait for (ReaderTag) with this run id ...
  std::vector<std::string> wait_for;  // ... for these roles, before publishing
  double wait_timeout = 30;
  double linger = 1;  // seconds to keep the writers (and their history) after the end
};
int Replay(const std::string& file, const ReplayOptions& o, std::ostream& out);

struct TopOptions {
  LiveOptions live;
  bool once = false;
  bool json = false;
  double window = 2.0;  // seconds of samples per view
  double period = 1.0;  // seconds between refreshes
  std::size_t top = 5;  // regions shown
};
int Top(const TopOptions& o, std::ostream& out);

}  // namespace iac::tools
