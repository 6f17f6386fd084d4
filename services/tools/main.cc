// iac-tool: recordings and the live stack (docs/tools.md).
#include <CLI/CLI.hpp>
#include <iostream>

#include "common/dds/service.h"
#include "services/tools/status.h"
#include "services/tools/tools.h"

int main(int argc, char** argv) {
  using namespace iac::tools;
  CLI::App app{"iac-tool: look into MCAP recordings and the running stack (docs/tools.md)"};
  app.require_subcommand(1);

  std::string file, topic, format = "csv", out_dir, runner_dir;
  Filter filter;
  bool json = false;
  std::uint64_t limit = 0, count = 0;
  double timeout = 0;
  LiveOptions live;
  auto add_live = [&](CLI::App* c) {
    c->add_option("--domain", live.domain, "DDS domain id")->capture_default_str();
    c->add_option("--dds-config", live.dds_config,
                  "Cyclone XML (default: $CYCLONEDDS_URI, else the loopback XML)");
  };
  auto add_filter = [&](CLI::App* c) {
    c->add_option("--topic,--include", filter.include,
                  "only topics matching these globs (repeatable)");
    c->add_option("--exclude", filter.exclude, "not the topics matching these globs (repeatable)");
  };

  auto* info =
      app.add_subcommand("info", "topics, types, counts, time span, missed samples of a recording");
  info->add_option("FILE", file, "MCAP file")->required();
  info->add_flag("--json", json, "as JSON");

  auto* cat = app.add_subcommand("cat", "every message of a recording as JSON lines");
  cat->add_option("FILE", file, "MCAP file")->required();
  add_filter(cat);
  cat->add_option("-n,--limit", limit, "stop after this many messages (0: all)");

  auto* echo = app.add_subcommand("echo", "samples of a live topic as JSON lines");
  echo->add_option("TOPIC", topic, "e.g. iac/transition")->required();
  add_live(echo);
  echo->add_option("-n,--count", count, "exit after this many samples (0: never)");
  echo->add_option("--timeout", timeout, "exit after this many seconds (0: never)");

  TopOptions top;
  auto* topc = app.add_subcommand("top", "a live view of the running stack");
  add_live(topc);
  topc->add_flag("--once", top.once, "print one view (after --window seconds) and exit");
  topc->add_flag("--json", top.json, "views as JSON lines");
  topc->add_option("--window", top.window, "seconds of samples a view covers")
      ->capture_default_str();
  topc->add_option("--period", top.period, "seconds between views")->capture_default_str();
  topc->add_option("--top", top.top, "regions shown")->capture_default_str();

  ReplayOptions rp;
  auto* replay = app.add_subcommand("replay", "publish a recording again");
  replay->add_option("FILE", file, "MCAP file")->required();
  add_live(replay);
  add_filter(replay);
  replay->add_option("--rate", rp.rate, "a multiple of the recorded pace")->capture_default_str();
  replay->add_flag("--as-fast-as-possible", rp.fast, "no pacing");
  replay->add_option("--run-id", rp.run_id, "run id of the readers --wait-for names");
  replay
      ->add_option("--wait-for", rp.wait_for,
                   "roles whose readers must match first (e.g. predictor)")
      ->delimiter(',');
  replay->add_option("--wait-timeout", rp.wait_timeout, "seconds to wait for them")
      ->capture_default_str();
  replay->add_option("--linger", rp.linger, "seconds to stay after the last sample")
      ->capture_default_str();

  auto* exp =
      app.add_subcommand("export", "chosen topics as CSV or JSON lines, or a runner folder");
  exp->add_option("FILE", file, "MCAP file")->required();
  add_filter(exp);
  exp->add_option("--format", format, "csv or jsonl")->capture_default_str();
  exp->add_option("-o,--out", out_dir, "output folder (one file per topic)");
  exp->add_option("--runner-layout", runner_dir,
                  "write DIR/trace.csv and DIR/splits.csv as iac-run does (docs/runner.md)");

  const StatusCommand status(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (status.parsed()) return status.Run(std::cout);
    if (*info) return Info(file, json, std::cout);
    if (*cat) return Cat(file, filter, limit, std::cout);
    if (*echo) return Echo(live, topic, count, timeout, std::cout);
    if (*topc) {
      top.live = live;
      return Top(top, std::cout);
    }
    if (*replay) {
      rp.live = live;
      rp.filter = filter;
      return Replay(file, rp, std::cout);
    }
    if (*exp) {
      if (!runner_dir.empty()) return ExportRunnerLayout(file, runner_dir, std::cout);
      if (out_dir.empty()) {
        std::cerr << "iac-tool: error: export needs --out DIR or --runner-layout DIR\n";
        return 2;
      }
      return Export(file, filter, format, out_dir, std::cout);
    }
  } catch (const std::exception& e) {
    std::cerr << "iac-tool: error: " << e.what() << "\n";
    return 1;
  }
  return 2;
}
