// iac-run: one IAC experiment in process, from flags or a config file.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <thread>

#include "common/config/config.h"
#include "common/runner/runner.h"

int main(int argc, char** argv) {
  CLI::App app{
      "iac-run: runs Intelligent Adaptive Curiosity (Oudeyer, Kaplan, Hafner 2007) in one\n"
      "process on a simulated world, and writes trace.csv, splits.csv and summary.json."};
  std::string config_file, world, policy, expert, out;
  std::vector<std::string> sets;
  std::uint64_t steps = 0, seed = 0;
  std::uint32_t runs = 0;
  double epsilon = -1;
  unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  bool no_trace = false, quiet = false, print_config = false;
  app.add_option("-c,--config", config_file, "experiment config (JSON, see docs/configuration.md)")
      ->check(CLI::ExistingFile);
  app.add_option("--world", world, "toy_room or playground");
  app.add_option("--policy", policy, "IAC, MAX, RANDOM or GLOBAL_PROGRESS");
  app.add_option("--expert", expert, "NEAREST_NEIGHBOUR, KNN or LWR");
  app.add_option("--steps", steps, "actions per run");
  app.add_option("--seed", seed, "seed of the first run");
  app.add_option("--runs", runs, "runs, with seeds seed, seed+1, ..., in parallel");
  app.add_option("--epsilon", epsilon, "probability of a random action");
  app.add_option("--set", sets, "any config field, e.g. --set progress.smoothing=25 (repeatable)");
  app.add_option("-o,--out", out, "output folder (default: the config's `output`, \"out\")");
  app.add_option("-j,--threads", threads, "threads for --runs");
  app.add_flag("--no-trace", no_trace, "write only summary.json, not trace.csv and splits.csv");
  app.add_flag("-q,--quiet", quiet, "no progress display");
  app.add_flag("--print-config", print_config, "print the resolved config and exit");
  CLI11_PARSE(app, argc, argv);

  std::vector<std::string> overrides;
  if (!world.empty()) overrides.push_back("world=" + world);
  if (!policy.empty()) overrides.push_back("policy.kind=" + policy);
  if (!expert.empty()) overrides.push_back("expert.kind=" + expert);
  if (steps) overrides.push_back("steps=" + std::to_string(steps));
  if (app.count("--seed")) overrides.push_back("seed=" + std::to_string(seed));
  if (runs) overrides.push_back("runs=" + std::to_string(runs));
  if (epsilon >= 0) overrides.push_back("policy.epsilon=" + std::to_string(epsilon));
  overrides.insert(overrides.end(), sets.begin(), sets.end());
  try {
    const iac::Experiment config = iac::LoadExperiment(
        config_file.empty() ? std::nullopt : std::optional<std::filesystem::path>(config_file),
        overrides);
    if (print_config) {
      std::printf("%s\n", iac::ToJson(config).c_str());
      return 0;
    }
    if (out.empty()) out = config.output;
    const auto stats = iac::RunBatch(config, out, threads, !no_trace, !quiet);
    double steps_total = 0, secs = 0;
    for (const auto& s : stats) {
      steps_total += static_cast<double>(s.steps);
      secs += s.seconds;
    }
    std::fprintf(stderr,
                 "[iac-run] %zu run(s), %.0f steps, %.0f steps/s per thread; output in %s\n",
                 stats.size(), steps_total, secs > 0 ? steps_total / secs : 0.0, out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iac-run: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
