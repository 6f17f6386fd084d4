// iac-run: one IAC experiment in process, from flags or a config file.
// Exits 0 on success or --help, 1 on a runtime failure, 2 on a usage or
// configuration error (docs/runner.md).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <thread>

#include "common/cli/cli.h"
#include "common/config/config.h"
#include "common/runner/runner.h"

namespace {

// The command line, as given.
struct Flags {
  std::string config_file, world, policy, expert, out;
  std::vector<std::string> sets;
  std::uint64_t steps = 0, seed = 0;
  bool seed_given = false;
  std::uint32_t runs = 0;
  double epsilon = -1;
  unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  bool no_trace = false, quiet = false, print_config = false;
};

void AddFlags(CLI::App& app, Flags& f) {
  app.add_option("-c,--config", f.config_file,
                 "experiment config (JSON, see docs/configuration.md)")
      ->check(CLI::ExistingFile);
  app.add_option("--world", f.world, "toy_room, playground or door_room");
  app.add_option("--policy", f.policy, "IAC, MAX, RANDOM, GLOBAL_PROGRESS or Q_LEARNING");
  app.add_option("--expert", f.expert, "NEAREST_NEIGHBOUR, KNN or LWR");
  app.add_option("--steps", f.steps, "actions per run");
  app.add_option("--seed", f.seed, "seed of the first run");
  app.add_option("--runs", f.runs, "runs, with seeds seed, seed+1, ..., in parallel");
  app.add_option("--epsilon", f.epsilon, "probability of a random action");
  app.add_option("--set", f.sets,
                 "any config field, e.g. --set progress.smoothing=25 (repeatable)");
  app.add_option("-o,--out", f.out, "output folder (default: the config's `output`, \"out\")");
  app.add_option("-j,--threads", f.threads, "threads for --runs");
  app.add_flag("--no-trace", f.no_trace, "write only summary.json, not trace.csv and splits.csv");
  app.add_flag("-q,--quiet", f.quiet, "no progress display");
  app.add_flag("--print-config", f.print_config, "print the resolved config and exit");
}

// The config overrides the flags stand for, shorthands first, then --set in
// order.
std::vector<std::string> Overrides(const Flags& f) {
  std::vector<std::string> o;
  if (!f.world.empty()) o.push_back("world=" + f.world);
  if (!f.policy.empty()) o.push_back("policy.kind=" + f.policy);
  if (!f.expert.empty()) o.push_back("expert.kind=" + f.expert);
  if (f.steps) o.push_back("steps=" + std::to_string(f.steps));
  if (f.seed_given) o.push_back("seed=" + std::to_string(f.seed));
  if (f.runs) o.push_back("runs=" + std::to_string(f.runs));
  if (f.epsilon >= 0) o.push_back("policy.epsilon=" + std::to_string(f.epsilon));
  o.insert(o.end(), f.sets.begin(), f.sets.end());
  return o;
}

// Runs the batch and prints its size and rate on stderr.
void RunAndReport(const iac::Experiment& config, const Flags& f) {
  const std::string out = f.out.empty() ? config.output : f.out;
  const auto stats = iac::RunBatch(config, out, f.threads, !f.no_trace, !f.quiet);
  double steps_total = 0, secs = 0;
  for (const auto& s : stats) {
    steps_total += static_cast<double>(s.steps);
    secs += s.seconds;
  }
  std::fprintf(stderr, "[iac-run] %zu run(s), %.0f steps, %.0f steps/s per thread; output in %s\n",
               stats.size(), steps_total, secs > 0 ? steps_total / secs : 0.0, out.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "iac-run: runs Intelligent Adaptive Curiosity (Oudeyer, Kaplan, Hafner 2007) in one\n"
      "process on a simulated world, and writes trace.csv, splits.csv and summary.json."};
  Flags f;
  AddFlags(app, f);
  if (const auto code = iac::cli::Parse(app, argc, argv)) return *code;
  f.seed_given = app.count("--seed") > 0;
  try {
    const iac::Experiment config = iac::LoadExperiment(
        f.config_file.empty() ? std::nullopt : std::optional<std::filesystem::path>(f.config_file),
        Overrides(f));
    if (f.print_config) {
      std::printf("%s\n", iac::ToJson(config).c_str());
      return iac::cli::kOk;
    }
    RunAndReport(config, f);
  } catch (const iac::ConfigError& e) {
    std::fprintf(stderr, "iac-run: error: %s\n", e.what());
    return iac::cli::kUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iac-run: error: %s\n", e.what());
    return iac::cli::kFailure;
  }
  return iac::cli::kOk;
}
