// What the five service executables share: the command line (config, --set
// overrides, domain, run id, Cyclone config), a clean stop on SIGINT and
// SIGTERM, and a Service base class with the event loop, the ServiceStatus
// heartbeat, the refusal of malformed samples and the readiness handshake
// that lets a lockstep run start only once every reader it needs is matched.
#pragma once

#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/config/config.h"
#include "common/dds/dds.h"
#include "common/dds/topics.h"

namespace iac::dds {

// The path of the repository's loopback Cyclone XML (deploy/), compiled in.
std::string DefaultDdsConfig();

// Points CYCLONEDDS_URI at `xml_path`: always when `force`, otherwise only if
// it is unset (so an operator's own setting wins). Throws std::runtime_error if
// the file is missing. Call before the first DDS entity is created.
void ConfigureCyclone(const std::string& xml_path, bool force);

// The command-line options every service takes.
struct ServiceOptions {
  std::string name;                  // instance name in ServiceStatus (default: the role)
  std::string config_file;           // experiment JSON (docs/configuration.md)
  std::vector<std::string> sets;     // --set a.b=value overrides, in order
  std::uint32_t domain = 0;          // DDS domain id
  std::string run_id;                // overrides the config's run_id
  std::string dds_config;            // Cyclone XML; default DefaultDdsConfig()
  std::vector<std::string> stack = DefaultStack();  // roles the run consists of
  double linger = 1.0;               // seconds a service stays up once done
  double heartbeat = 0.5;            // seconds between ServiceStatus samples
  std::string log_level = "info";
};

// Declares the shared options on `app`.
void AddServiceOptions(CLI::App& app, ServiceOptions& o);

// After parsing: sets the log level and pattern, CYCLONEDDS_URI, and loads the
// experiment (the run id "run" when neither the config nor --run-id gives
// one). Throws ConfigError naming the field for a bad config.
Experiment PrepareService(ServiceOptions& o, const std::string& role);

// Watches SIGINT and SIGTERM on a thread of its own. Construct it first in
// main(), before any DDS entity: it blocks both signals in the calling thread,
// and the threads Cyclone creates later inherit that mask.
class SignalWatcher {
 public:
  SignalWatcher();
  ~SignalWatcher();
  // `f(signal)` runs on the watcher's thread for each signal received.
  void OnSignal(std::function<void(int)> f);

 private:
  std::mutex mu_;
  std::function<void(int)> f_;
  std::atomic<bool> quit_{false};
  std::thread thread_;
};

// The base of every service: one participant, a waitset woken by its
// readers and by a stop guard, and the ServiceStatus heartbeat. Single
// threaded: Run() drives everything; only RequestStop() may come from another
// thread.
class Service {
 public:
  Service(std::string role, const ServiceOptions& opts, const Experiment& config);
  virtual ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  // Runs until the service is done and its linger time is over, or until
  // RequestStop(). Returns the process exit code: 0, or 1 after a failure.
  int Run();
  // Asks Run() to return soon. Thread-safe (not async-signal-safe).
  void RequestStop();

  const std::string& role() const { return role_; }
  const std::string& run_id() const { return run_id_; }
  std::uint64_t refused() const { return refused_; }

 protected:
  // Takes what the readers hold and acts on it; called after every wake-up.
  virtual void Poll() = 0;
  // Whether the service can take part in a run apart from DDS matching (the
  // predictor and the selector need the world spec first).
  virtual bool Prepared() const { return true; }
  // Called once, when the service becomes ready.
  virtual void OnReady() {}

  // A reader of T tagged with this service's role and run, attached to the
  // waitset.
  template <class T>
  Reader<T> AddReader(const Topic<T>& topic) {
    Reader<T> r = MakeReader<T>(participant_, topic, ReaderTag(role_, run_id_));
    waitset_.Attach(r.condition(), 1);
    return r;
  }
  // Declares that `w`, a writer of `topic`, must have matched the reader of
  // every role of the stack that subscribes to `topic` before this service is
  // ready.
  void RequireReaders(const WriterBase& w, TopicId topic);

  // Refuses a malformed or foreign sample: counts it, logs it, keeps the
  // reason for the status message.
  void Refuse(TopicId topic, std::uint64_t step, const std::string& reason);
  void CountReceived(std::uint64_t n = 1) { received_ += n; }
  void CountPublished(std::uint64_t n = 1) { published_ += n; }
  void set_step(std::uint64_t step) { step_ = step; }
  void set_progress_age(std::uint64_t age) { progress_age_ = age; }
  // "running" once the run has begun here, "done" once this service's part
  // of it is complete (then it lingers and Run() returns).
  void SetState(const std::string& state);
  const std::string& state() const { return state_; }
  bool InStack(std::string_view role) const;
  // Sends the status now (also done every heartbeat period).
  void PublishStatus();

  ServiceOptions opts_;
  Experiment config_;
  std::string role_;
  std::string name_;
  std::string run_id_;
  Participant participant_;  // first member: deleted last
  WaitSet waitset_;
  GuardCondition stop_guard_;
  Topic<iac_msgs_ServiceStatus> status_topic_;
  Writer<iac_msgs_ServiceStatus> status_writer_;

 private:
  bool WritersMatched();

  struct Requirement {
    const WriterBase* writer;
    TopicId topic;
    std::vector<std::string> tags;  // ReaderTag of each required role
  };
  std::vector<Requirement> requirements_;
  std::atomic<bool> stop_{false};
  std::string state_ = "starting";
  std::uint64_t step_ = 0, heartbeat_ = 0, received_ = 0, published_ = 0, refused_ = 0;
  std::uint64_t progress_age_ = 0;
  std::string message_;
  std::chrono::steady_clock::time_point done_at_{};
  std::chrono::steady_clock::time_point last_wait_log_{};
};

// The whole of a service's main(): parses the options (plus those
// `add_options` declares), prepares the service, runs what `make` builds, and
// turns every failure into a message and an exit code (2 for a bad command
// line or config, 1 for a failure while running).
int ServiceMain(int argc, char** argv, const std::string& role, const std::string& description,
                const std::function<void(CLI::App&)>& add_options,
                const std::function<std::unique_ptr<Service>(const ServiceOptions&,
                                                             const Experiment&)>& make);

}  // namespace iac::dds
