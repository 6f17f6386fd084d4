// iac-tool: recordings and the live stack (docs/tools.md). Exit codes and
// IAC_DOMAIN as every program's (docs/cli.md).
#include <CLI/CLI.hpp>
#include <functional>
#include <iostream>
#include <memory>
#include <vector>

#include "common/cli/cli.h"
#include "services/tools/doctor.h"
#include "services/tools/edit.h"
#include "services/tools/live.h"
#include "services/tools/status.h"
#include "services/tools/tools.h"

namespace {

using namespace iac::tools;

// A subcommand: its CLI11 app and what runs it once the command line is
// parsed (returns the exit code).
struct Command {
  CLI::App* app;
  std::function<int()> run;
};

void AddFilter(CLI::App* c, Filter& filter) {
  c->add_option("--topic,--include", filter.include,
                "only topics matching these globs (repeatable)");
  c->add_option("--exclude", filter.exclude, "not the topics matching these globs (repeatable)");
}

Command AddInfo(CLI::App& app) {
  struct Args {
    std::string file;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  auto* c =
      app.add_subcommand("info", "topics, types, counts, time span, missed samples of a recording");
  c->add_option("FILE", a->file, "MCAP file")->required();
  c->add_flag("--json", a->json, "as JSON");
  return {c, [a] { return Info(a->file, a->json, std::cout); }};
}

Command AddDoctor(CLI::App& app) {
  struct Args {
    std::string file;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand(
      "doctor",
      "check a recording record by record; for a damaged one, what is recovered and where it "
      "was cut (exit 0 healthy, 1 damaged, 2 not MCAP)");
  c->add_option("FILE", a->file, "MCAP file")->required();
  c->add_flag("--json", a->json, "as JSON");
  return {c, [a] { return Doctor(a->file, a->json, std::cout); }};
}

Command AddCat(CLI::App& app) {
  struct Args {
    std::string file;
    Filter filter;
    std::uint64_t limit = 0;
  };
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand("cat", "every message of a recording as JSON lines");
  c->add_option("FILE", a->file, "MCAP file")->required();
  AddFilter(c, a->filter);
  c->add_option("-n,--limit", a->limit, "stop after this many messages (0: all)");
  return {c, [a] { return Cat(a->file, a->filter, a->limit, std::cout); }};
}

Command AddEcho(CLI::App& app) {
  struct Args {
    std::string topic;
    LiveOptions live;
    std::uint64_t count = 0;
    double timeout = 0;
  };
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand("echo", "samples of a live topic as JSON lines");
  c->add_option("TOPIC", a->topic, "e.g. iac/transition")->required();
  AddLiveOptions(c, a->live);
  c->add_option("-n,--count", a->count, "exit after this many samples (0: never)");
  c->add_option("--timeout", a->timeout, "exit after this many seconds (0: never)");
  return {c, [a] { return Echo(a->live, a->topic, a->count, a->timeout, std::cout); }};
}

Command AddTop(CLI::App& app) {
  auto o = std::make_shared<TopOptions>();
  auto* c = app.add_subcommand("top", "a live view of the running stack");
  AddLiveOptions(c, o->live);
  c->add_flag("--once", o->once, "print one view (after --window seconds) and exit");
  c->add_flag("--json", o->json, "views as JSON lines");
  c->add_option("--window", o->window, "seconds of samples a view covers")->capture_default_str();
  c->add_option("--period", o->period, "seconds between views")->capture_default_str();
  c->add_option("--top", o->top, "regions shown")->capture_default_str();
  return {c, [o] { return Top(*o, std::cout); }};
}

Command AddReplay(CLI::App& app) {
  struct Args {
    std::string file;
    ReplayOptions o;
  };
  auto a = std::make_shared<Args>();
  ReplayOptions& o = a->o;
  auto* c = app.add_subcommand("replay", "publish a recording again");
  c->add_option("FILE", a->file, "MCAP file")->required();
  AddLiveOptions(c, o.live);
  AddFilter(c, o.filter);
  c->add_option("--rate", o.rate, "a multiple of the recorded pace")->capture_default_str();
  c->add_flag("--as-fast-as-possible", o.fast, "no pacing");
  c->add_option("--run-id", o.run_id, "run id of the readers --wait-for names");
  c->add_option("--wait-for", o.wait_for,
                "roles whose readers must match first and that must report ready (on the status "
                "topic) before anything but the world spec goes out (e.g. predictor)")
      ->delimiter(',');
  c->add_option("--wait-timeout", o.wait_timeout, "seconds to wait for them")
      ->capture_default_str();
  c->add_option("--linger", o.linger, "seconds to stay after the last sample")
      ->capture_default_str();
  return {c, [a] { return Replay(a->file, a->o, std::cout); }};
}

Command AddExport(CLI::App& app) {
  struct Args {
    std::string file, format = "csv", out_dir, runner_dir;
    Filter filter;
  };
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand("export", "chosen topics as CSV or JSON lines, or a runner folder");
  c->add_option("FILE", a->file, "MCAP file")->required();
  AddFilter(c, a->filter);
  c->add_option("--format", a->format, "csv or jsonl")->capture_default_str();
  c->add_option("-o,--out", a->out_dir, "output folder (one file per topic)");
  c->add_option("--runner-layout", a->runner_dir,
                "write DIR/trace.csv and DIR/splits.csv as iac-run does (docs/runner.md)");
  return {c, [a] {
            if (!a->runner_dir.empty())
              return ExportRunnerLayout(a->file, a->runner_dir, std::cout);
            if (a->out_dir.empty()) {
              std::cerr << "iac-tool: error: export needs --out DIR or --runner-layout DIR\n";
              return iac::cli::kUsage;
            }
            return Export(a->file, a->filter, a->format, a->out_dir, std::cout);
          }};
}

Command AddList(CLI::App& app) {
  auto o = std::make_shared<ListOptions>();
  auto* c = app.add_subcommand(
      "list", "the live topics of the domain, their types, writers and readers (exit 1: none)");
  AddLiveOptions(c, o->live);
  c->add_option("--window", o->window, "seconds of discovery first")->capture_default_str();
  c->add_flag("--json", o->json, "as JSON");
  return {c, [o] { return List(*o, std::cout); }};
}

Command AddHz(CLI::App& app) {
  auto o = std::make_shared<HzOptions>();
  auto* c = app.add_subcommand(
      "hz", "the rate of a live topic, one report per window (exit 1: no writer, no sample)");
  c->add_option("TOPIC", o->topic, "e.g. iac/transition")->required();
  AddLiveOptions(c, o->live);
  c->add_option("--window", o->window, "seconds of samples per report")->capture_default_str();
  c->add_option("--count", o->count, "reports, then exit (at least 1)")->capture_default_str();
  c->add_option("--wait", o->wait, "seconds to wait for a writer")->capture_default_str();
  c->add_flag("--json", o->json, "reports as JSON lines");
  return {c, [o] { return Hz(*o, std::cout); }};
}

Command AddFilterCommand(CLI::App& app) {
  struct Args {
    std::string in, out;
    FilterOptions o;
  };
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand(
      "filter", "chosen topics and a step or time range of a recording into a new one");
  c->add_option("IN", a->in, "MCAP file")->required();
  c->add_option("-o,--out", a->out, "the new MCAP file")->required();
  AddFilter(c, a->o.topics);
  c->add_option("--start-step", a->o.start_step, "first step kept");
  c->add_option("--end-step", a->o.end_step, "last step kept");
  c->add_option("--start-time", a->o.start_time, "first log time kept (ns since the epoch)");
  c->add_option("--end-time", a->o.end_time, "log times kept are before this (ns)");
  c->add_flag("--with-world-spec", a->o.with_world_spec,
              "keep the iac/world_spec samples whatever the step range");
  return {c, [a] { return FilterRecording(a->in, a->out, a->o, std::cout); }};
}

Command AddMerge(CLI::App& app) {
  struct Args {
    std::vector<std::string> in;
    std::string out;
  };
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand("merge", "several recordings into one, by log time");
  c->add_option("INPUTS", a->in, "MCAP files")->required();
  c->add_option("-o,--out", a->out, "the new MCAP file")->required();
  return {c, [a] { return MergeRecordings(a->in, a->out, std::cout); }};
}

// Runs the chosen subcommand; a failure it throws exits 1.
int Run(const std::vector<Command>& commands) {
  try {
    for (const Command& c : commands) {
      if (*c.app) return c.run();
    }
  } catch (const std::exception& e) {
    std::cerr << "iac-tool: error: " << e.what() << "\n";
    return iac::cli::kFailure;
  }
  return iac::cli::kUsage;
}

}  // namespace

Command AddStatus(CLI::App& app) {
  auto s = std::make_shared<StatusCommand>(app);
  return {s->app(), [s] { return s->Run(std::cout); }};
}

int main(int argc, char** argv) {
  CLI::App app{"iac-tool: look into MCAP recordings and the running stack (docs/tools.md)"};
  app.require_subcommand(1);
  const std::vector<Command> commands = {AddInfo(app),   AddDoctor(app),        AddCat(app),
                                         AddEcho(app),   AddTop(app),           AddReplay(app),
                                         AddExport(app), AddStatus(app),        AddList(app),
                                         AddHz(app),     AddFilterCommand(app), AddMerge(app)};
  if (const auto code = iac::cli::Parse(app, argc, argv)) return *code;
  return Run(commands);
}
