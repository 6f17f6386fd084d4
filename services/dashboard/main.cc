// iac-dashboard: a web page of the run, live from its DDS topics or from a
// recording (docs/dashboard.md). Exit codes as every program's (docs/cli.md):
// 0 once stopped by SIGINT or SIGTERM, 1 on a runtime failure (the address
// cannot be bound, the web files are missing), 2 on a usage error (a bad
// option or config, a recording that is not MCAP).
#include <httplib.h>
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include "common/cli/cli.h"
#include "common/mcap/reader.h"
#include "services/dashboard/sources.h"

namespace {

namespace fs = std::filesystem;
using namespace iac::dashboard;

struct Args {
  LiveOptions live;
  std::string run_id, config, recording, web, chartjs = "/usr/share/javascript/chart.js";
  std::string host = "127.0.0.1";
  int port = 8080;
  BoardOptions board;
};

void Declare(CLI::App& app, Args& a) {
  a.live.domain = iac::cli::DefaultDomain();
  app.add_option("--domain", a.live.domain, "DDS domain id (default: $IAC_DOMAIN, else 0)")
      ->capture_default_str();
  app.add_option("--dds-config", a.live.dds_config,
                 "Cyclone XML, or several separated by commas (default: the loopback XML)");
  app.add_option("--run-id", a.run_id, "show only this run's samples (default: every run's)");
  app.add_option("--config", a.config,
                 "the run's experiment config (JSON), whose world labels the transitions")
      ->check(CLI::ExistingFile);
  app.add_option("--recording", a.recording, "serve this MCAP recording instead of the live run")
      ->check(CLI::ExistingFile);
  app.add_option("--host", a.host, "address to listen on")->capture_default_str();
  app.add_option("--port", a.port, "TCP port to listen on")
      ->check(CLI::Range(1, 65535))
      ->capture_default_str();
  app.add_option("--web", a.web, "folder of the page (default: beside the executable)");
  app.add_option("--chartjs", a.chartjs, "folder of Chart.js (Debian's libjs-chart.js)")
      ->capture_default_str();
  app.add_option("--region-points", a.board.region_points, "points kept per region's curves")
      ->check(CLI::Range(16, 100000))
      ->capture_default_str();
  app.add_option("--max-regions", a.board.max_regions, "regions whose curves are kept")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--points", a.board.points, "points kept of the shares curve")
      ->check(CLI::Range(16, 100000))
      ->capture_default_str();
  app.add_option("--share-window", a.board.share_window, "steps per point of the shares curve")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
}

// The page's folder: --web, else dashboard-web beside the executable (the
// build tree), else ../share/iac/dashboard (an installed tree).
std::optional<fs::path> WebDir(const Args& a) {
  if (!a.web.empty()) return fs::path(a.web);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  for (const fs::path& d :
       {exe.parent_path() / "dashboard-web", exe.parent_path() / "../share/iac/dashboard"}) {
    if (fs::exists(d / "index.html", ec)) return d;
  }
  return std::nullopt;
}

// With a charset, these types are not compressed by cpp-httplib 0.11, whose
// brotli takes seconds for a few MB (the first state of a long recording).
constexpr const char* kJson = "application/json; charset=utf-8";
constexpr const char* kJs = "application/javascript; charset=utf-8";

// The routes: the page, Chart.js, /api/state.
bool Route(httplib::Server& srv, const Args& a, const fs::path& web, SharedBoard& shared,
           const std::string& mode, const double& end_s) {
  srv.set_file_extension_and_mimetype_mapping("js", kJs);
  if (!srv.set_mount_point("/", web.string())) {
    std::fprintf(stderr, "iac-dashboard: error: cannot serve the page from %s\n", web.c_str());
    return false;
  }
  if (!srv.set_mount_point("/vendor/chart.js", a.chartjs)) {
    std::fprintf(stderr,
                 "iac-dashboard: error: no Chart.js in %s (apt-get install libjs-chart.js)\n",
                 a.chartjs.c_str());
    return false;
  }
  srv.Get("/api/state", [&shared, mode, &end_s, &a](const httplib::Request& req,
                                                    httplib::Response& res) {
    std::uint64_t since = 0;
    if (req.has_param("since"))
      since = std::strtoull(req.get_param_value("since").c_str(), nullptr, 10);
    nlohmann::json j;
    {
      const std::lock_guard<std::mutex> lock(shared.mu);
      j = shared.board.State(since, mode == "live" ? NowSeconds() : end_s);
    }
    j["mode"] = mode;
    j["run_id"] = a.run_id;
    j["recording"] = a.recording;
    res.set_header("Cache-Control", "no-store");
    res.set_content(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), kJson);
  });
  return true;
}

// Blocks SIGINT and SIGTERM in every thread; WaitForStop takes them.
sigset_t BlockStopSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  return set;
}

// Reads `file` into the board; returns its last message's time (seconds).
double LoadRecording(const std::string& file, SharedBoard& shared) {
  const RecordingSummary s = ReadRecording(file, shared);
  if (!s.complete)
    std::fprintf(stderr, "iac-dashboard: warning: %s: %s\n", file.c_str(), s.problem.c_str());
  std::fprintf(stderr, "iac-dashboard: %s: %llu messages, %zu splits\n", file.c_str(),
               static_cast<unsigned long long>(s.messages), shared.board.split_count());
  return s.end_s;
}

// RunLive on its thread; a failure is reported, sets `failed` and stops the
// server as a signal would.
void Live(const LiveOptions& o, SharedBoard& shared, const std::atomic<bool>& stop,
          std::atomic<bool>& failed) {
  try {
    RunLive(o, shared, stop);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iac-dashboard: error: reading the run's topics: %s\n", e.what());
    failed = true;
    kill(getpid(), SIGTERM);
  }
}

int Serve(const Args& a, const sigset_t& stop_signals) {
  const std::optional<fs::path> web = WebDir(a);
  if (!web) {
    std::fprintf(stderr, "iac-dashboard: error: no index.html beside the executable; give --web\n");
    return iac::cli::kFailure;
  }
  std::optional<iac::Experiment> config;
  if (!a.config.empty()) config = iac::LoadExperiment(a.config, {});
  else if (!a.recording.empty()) config = RecordingConfig(a.recording);
  BoardOptions bo = a.board;
  bo.run_id = a.run_id;
  SharedBoard shared(bo, config);
  const double end_s = a.recording.empty() ? 0.0 : LoadRecording(a.recording, shared);
  httplib::Server srv;
  // SO_REUSEADDR only: cpp-httplib's default adds SO_REUSEPORT, with which a
  // second dashboard would share a port that is in use instead of failing.
  srv.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  if (!Route(srv, a, *web, shared, a.recording.empty() ? "live" : "recording", end_s))
    return iac::cli::kFailure;
  if (!srv.bind_to_port(a.host, a.port)) {
    std::fprintf(stderr,
                 "iac-dashboard: error: cannot listen on %s:%d (in use, or not an address here)\n",
                 a.host.c_str(), a.port);
    return iac::cli::kFailure;
  }
  if (a.recording.empty()) {
    try {
      UseDdsConfig(a.live);
    } catch (const std::runtime_error& e) {
      std::fprintf(stderr, "iac-dashboard: error: %s\n", e.what());
      return iac::cli::kUsage;  // a missing --dds-config file
    }
  }
  std::atomic<bool> stop{false}, failed{false};
  std::thread live;
  if (a.recording.empty()) live = std::thread([&] { Live(a.live, shared, stop, failed); });
  std::thread http([&] { srv.listen_after_bind(); });
  std::fprintf(stderr, "iac-dashboard: serving %s on http://%s:%d/\n",
               a.recording.empty() ? "the live run" : a.recording.c_str(), a.host.c_str(), a.port);
  int sig = 0;
  sigwait(&stop_signals, &sig);
  std::fprintf(stderr, "iac-dashboard: stopping (%s)\n", sig == SIGINT ? "SIGINT" : "SIGTERM");
  stop = true;
  srv.stop();
  http.join();
  if (live.joinable()) live.join();
  return failed ? iac::cli::kFailure : iac::cli::kOk;
}

}  // namespace

int main(int argc, char** argv) {
  const sigset_t stop_signals = BlockStopSignals();
  CLI::App app{
      "iac-dashboard: a web page of the run, live or from a recording (docs/dashboard.md)"};
  Args a;
  try {
    Declare(app, a);
  } catch (const CLI::ValidationError& e) {
    std::fprintf(stderr, "iac-dashboard: error: %s\n", e.what());
    return iac::cli::kUsage;
  }
  if (const auto code = iac::cli::Parse(app, argc, argv)) return *code;
  try {
    return Serve(a, stop_signals);
  } catch (const iac::ConfigError& e) {
    std::fprintf(stderr, "iac-dashboard: error: %s: %s\n", a.config.c_str(), e.what());
    return iac::cli::kUsage;
  } catch (const iac::mcap::McapError& e) {
    std::fprintf(stderr, "iac-dashboard: error: %s: %s\n", a.recording.c_str(), e.what());
    return iac::cli::kUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iac-dashboard: error: %s\n", e.what());
    return iac::cli::kFailure;
  }
}
