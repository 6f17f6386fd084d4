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
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/config/config.h"
#include "common/dds/convert.h"
#include "common/dds/dds.h"
#include "common/dds/pins.h"
#include "common/dds/shard_wire.h"
#include "common/dds/status.h"
#include "common/dds/topics.h"
#include "common/dds/watch.h"

namespace iac::dds {

// The path of the repository's loopback Cyclone XML (deploy/), compiled in.
std::string DefaultDdsConfig();

// The Cyclone settings the listener dispatch needs whatever XML is used (an
// XML fragment): a fixed, high writer watermark, so that a write on the
// receive thread never blocks on acknowledgements only that thread can take
// in (docs/architecture.md, "Dispatch").
const std::string& DispatchDdsConfig();

// Points CYCLONEDDS_URI at `xml_path`: always when `force`, otherwise only if
// it is unset (so an operator's own setting wins). `xml_path` may list several
// files separated by commas (the loopback XML, then a security fragment,
// docs/security.md); Cyclone merges them in order, later entries winning.
// Either way it then appends DispatchDdsConfig(), once. Throws
// std::runtime_error naming a missing file. Call before the first DDS entity
// is created.
void ConfigureCyclone(const std::string& xml_path, bool force);

// The command-line options every service takes.
struct ServiceOptions {
  std::string name;               // instance name in ServiceStatus (default: the role)
  std::string config_file;        // experiment JSON (docs/configuration.md)
  std::vector<std::string> sets;  // --set a.b=value overrides, in order
  std::uint32_t domain = 0;       // DDS domain id
  std::string run_id;             // overrides the config's run_id
  std::string dds_config;         // Cyclone XML; default DefaultDdsConfig()
  std::vector<std::string> stack = DefaultStack();  // roles the run consists of
  double linger = 1.0;                              // seconds a service stays up once done
  double heartbeat = 0.5;                           // seconds between ServiceStatus samples
  double batch_ms = 0.0;  // >0: deferred writers send every batch_ms (free-running)
  double patience = 3.0;  // seconds of waiting for a peer before saying so (0: never)
  // Predictor instances of the run (docs/distribution.md): with more than
  // one, instance K is named predictor-K, tags its readers so, and writers
  // wait for the readers of every instance.
  std::uint32_t predictors = 1;
  // Take samples only from the run's own writers (pins.h); --no-pinning: any.
  bool pinning = true;
  // A restarted service: the recording to rebuild its state from
  // (docs/distribution.md, "Restart from the recording").
  std::string recover_from;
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

// The base of every service: one participant, its readers, the ServiceStatus
// heartbeat, and the dispatch of what comes in.
//
// Dispatch: every reader has a data-available listener, so a sample is
// handled on the Cyclone thread that delivered it (the receive thread: one
// thread wake-up per hop, as ddsperf's listener mode) rather than handed to
// a waitset thread (two). Poll() and everything else that touches the
// service's state run under one mutex, taken by whichever thread comes
// first; a listener that finds it taken only leaves a note (`pending_`) that
// the holder reads before it lets go, so no thread ever blocks on it in a
// listener. The one topic a service both writes and reads, ServiceStatus, is
// read by Run()'s thread instead (AddReader). Run()'s thread also does the
// heartbeat, the readiness check, the linger and the stop, and polls after
// each wake-up. Subclasses never see more than one
// thread at a time in Poll(), Prepared() and OnReady().
class Service {
 public:
  // Throws ConfigError for an unknown role in opts.stack.
  Service(Role role, const ServiceOptions& opts, const Experiment& config);
  virtual ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  // Runs until the service is done and its linger time is over, or until
  // RequestStop(). Returns the process exit code: 0, or 1 after a failure.
  int Run();
  // Asks Run() to return soon. Thread-safe (not async-signal-safe).
  void RequestStop();
  // SIGUSR1: OnUserSignal(), then a wake-up. Thread-safe (not async-signal-safe).
  void UserSignal();

  Role role() const { return role_; }
  const std::string& run_id() const { return run_id_; }
  std::uint64_t refused() const { return refused_; }

 protected:
  // Takes what the readers hold and acts on it; called after every wake-up.
  virtual void Poll() = 0;
  // SIGUSR1, from the signal thread (so: set a flag; Poll() follows). By
  // default logged and ignored; the predictor leaves the set of instances.
  virtual void OnUserSignal();
  // Whether the service can take part in a run apart from DDS matching (the
  // predictor and the selector need the world spec first).
  virtual bool Prepared() const { return true; }
  // Called once, when the service becomes ready.
  virtual void OnReady() {}
  // What the service waits for now, while running (nullopt: nothing, or
  // nothing a peer owes it). Run()'s turns announce a wait longer than
  // --patience (docs/architecture.md, "No silent hang").
  virtual std::optional<Awaited> Awaiting() const { return std::nullopt; }

  // A reader of T tagged with this service's role and run, attached to the
  // waitset.
  // A reader of T tagged with this service's role and run, dispatched by its
  // listener; except ServiceStatus, which this process writes too: its
  // reader is polled by Run()'s thread, woken by the reader's condition.
  // (Cyclone never runs a reader's listener twice at once: it waits until the
  // running call returns. A status written inside that listener's Poll()
  // would wait for itself.)
  //
  // The recorder keeps the waitset for every reader: its work per sample is
  // slow (it writes a file) and on no one's critical path, and done on the
  // receive thread it would leave the socket undrained during a burst (a
  // free-running batch), which then drops datagrams: best-effort statuses
  // are lost for good. Queued into the readers' histories, nothing is.
  // A topic and this service's reader of it.
  template <class T>
  struct Input {
    Topic<T> topic;
    Reader<T> reader;
  };
  template <class T>
  Input<T> Subscribe() {
    Topic<T> topic = MakeTopic<T>(participant_);
    Reader<T> reader = AddReader(topic);
    return Input<T>{std::move(topic), std::move(reader)};
  }
  // Takes every sample of `in`: counts it, checks its run id, and hands it to
  // `fn`; refuses a sample (Refuse) that either throws std::invalid_argument
  // for.
  template <class T, class Fn>
  void TakeChecked(Input<T>& in, TopicId topic, Fn fn) {
    in.reader.TakeAll([&](const T& m, const dds_sample_info_t& info) {
      if (!FromRun(in.reader, info, topic)) return;
      CountReceived();
      try {
        CheckRunId(m.run_id);
        fn(m);
      } catch (const std::invalid_argument& e) {
        Refuse(topic, m.step, e.what());
      }
    });
  }
  // A writer of T that declares this instance's writer tag (pins.h): the
  // only kind of writer whose samples the other services take.
  template <class T>
  Writer<T> AddWriter(const Topic<T>& topic) {
    return MakeWriter(participant_, topic, writer_tag_);
  }
  // Whether the sample `info` describes, taken by `reader` of `topic`, comes
  // from a writer of this run (pins.h). A foreign one is counted, and its
  // writer logged the first time, with the reason.
  bool FromRun(const ReaderBase& reader, const dds_sample_info_t& info, TopicId topic);
  // The same for a ServiceStatus sample `m`: its writer must also declare
  // the instance the sample names.
  bool StatusFromRun(const ReaderBase& reader, const dds_sample_info_t& info,
                     const iac_msgs_ServiceStatus& m);
  // A reader of `topic` that wakes the service. With `ignore_own` it never
  // receives this service's own samples: needed for a topic the service
  // also writes, since a write delivered to a reader of the same participant
  // runs that reader's listener inside the write, and the write may itself
  // run in a listener (a deadlock in Cyclone DDS 0.10).
  template <class T>
  Reader<T> AddReader(const Topic<T>& topic, bool ignore_own = false) {
    if (TopicTraits<T>::kId == TopicId::kServiceStatus || role_ == Role::kRecorder) {
      Reader<T> r = MakeReader<T>(participant_, topic, reader_tag_);
      waitset_.Attach(r.condition(), 1);
      return r;
    }
    return MakeReader<T>(participant_, topic, reader_tag_, &listener_, ignore_own);
  }
  // Declares that `w`, a writer of `topic`, must have matched the reader of
  // every role of the stack that subscribes to `topic` before this service is
  // ready.
  void RequireReaders(const WriterBase& w, TopicId topic);
  // With --batch-ms > 0: `w` sends what it wrote every batch_ms (and before
  // each change of state, and at the end) rather than at once, many samples
  // a packet. For streams off the selector's critical path in free-running
  // runs; without --batch-ms nothing changes.
  void Defer(WriterBase& w);

  // Takes the WorldSpec samples `reader` holds (the predictor's and the
  // selector's): the first valid spec of the run goes to `first(spec,
  // steps)`; the same spec and step count as `have`/`have_steps` again is
  // ignored; a sample of another run, a malformed spec or a different one is
  // refused.
  void TakeWorldSpec(Reader<iac_msgs_WorldSpec>& reader, const std::optional<WorldSpec>& have,
                     std::uint64_t have_steps,
                     const std::function<void(WorldSpec spec, std::uint64_t steps)>& first);
  // Refuses a malformed or foreign sample: counts it, logs it, keeps the
  // reason for the status message.
  void Refuse(TopicId topic, std::uint64_t step, const std::string& reason);
  // Throws SampleError unless `run_id` is this service's run.
  void CheckRunId(const char* run_id) const { CheckRun(run_id, run_id_); }
  void CountReceived(std::uint64_t n = 1) { received_ += n; }
  // True if `m` repeats a sample already taken (a predictor replica's copy
  // or an instance's own echo, docs/distribution.md): the caller drops it.
  // Throws SampleError if it contradicts the one taken.
  template <class T>
  bool RepeatsTaken(CopyFilter& taken, const T& m) {
    switch (taken.Check(KeyOf(m), Digest(m))) {
      case CopyFilter::Seen::kNew:
        return false;
      case CopyFilter::Seen::kCopy:
        return true;
      case CopyFilter::Seen::kDiffers:
        break;
    }
    throw SampleError("contradicts the sample of step " + std::to_string(m.step) +
                      " already taken from another predictor instance");
  }
  void CountPublished(std::uint64_t n = 1) { published_ += n; }
  void set_step(std::uint64_t step) { step_ = step; }
  void set_progress_age(std::uint64_t age) { progress_age_ = age; }
  // kRunning once the run has begun here, kDone once this service's part
  // of it is complete (then it lingers and Run() returns). Logs the change
  // and publishes the status at once.
  void SetState(State state);
  State state() const { return state_; }
  // The roles of the run (--stack), in their order.
  const std::vector<Role>& stack() const { return stack_; }
  bool InStack(Role role) const;
  // Sends the status now (also done every heartbeat period).
  void PublishStatus();

  // Whether the calling thread is the one running Poll() now.
  bool InDispatch() const { return owner_.load() == std::this_thread::get_id(); }

  ServiceOptions opts_;
  Experiment config_;
  Role role_;
  std::vector<Role> stack_;
  std::string name_;
  std::string reader_tag_;  // ReaderTag of this instance's readers
  std::string run_id_;
  std::string writer_tag_;     // WriterTag of this instance's writers
  Participant participant_;    // first member: deleted last
  WaitSet waitset_;            // Run()'s timed wait, woken by wake_guard_
  GuardCondition wake_guard_;  // stop requests, failures in a listener, "done"
  Listener listener_;          // every reader's: calls Dispatch()
  WriterPins pins_;            // whose samples are the run's
  Topic<iac_msgs_ServiceStatus> status_topic_;
  Writer<iac_msgs_ServiceStatus> status_writer_;

 private:
  bool WritersMatched();
  // The pins' verdict on a sample, the first refusal of a writer logged.
  WriterPins::Verdict Judge(const ReaderBase& reader, const dds_sample_info_t& info, TopicId topic);
  static void OnDataAvailable(dds_entity_t reader, void* self);
  // Polls under mu_ unless another thread holds it (that one polls again).
  void Dispatch() noexcept;
  // Polls while a listener left a note; mu_ held.
  void Drain();
  void Wake() noexcept;

  using Clock = std::chrono::steady_clock;
  // How often Run()'s thread gives freed heap pages back (malloc_trim).
  static constexpr std::chrono::seconds kTrimPeriod{1};
  // Run()'s loop: turns, and waits between them, until a turn says stop.
  // `lock` is mu_'s, unlocked between turns.
  void Loop(std::unique_lock<std::mutex>& lock);
  // One turn, mu_ held: the heartbeat, the readiness check, a Poll(), the
  // deferred writers' flush. Returns when to wake for the next turn, or
  // nullopt once Run() must return (a stop request, the linger over).
  // Throws what a listener's Poll() threw.
  std::optional<Clock::time_point> Turn(Clock::time_point& next_beat);
  // The earliest of the next heartbeat, the next deferred flush, the next
  // readiness check (while starting) and the end of the linger.
  Clock::time_point NextWake(Clock::time_point now, Clock::time_point next_beat) const;
  // Reports a failure: logs it, keeps it as the message, publishes kFailed.
  void Fail(const std::string& what) noexcept;
  // Sends what the deferred writers hold and logs the counts.
  void Finish() noexcept;
  // Notes the peers' heartbeats and announces the start and the end of a
  // wait (kWaiting, the message, waiting_for); mu_ held.
  void WatchPeers(Clock::time_point now);

  std::mutex mu_;                         // the service's state; see the class comment
  std::atomic<std::thread::id> owner_{};  // the thread holding mu_ for Poll()
  std::atomic<bool> pending_{false};      // data came in since the last Poll()
  bool dispatching_ = false;              // listeners may Poll() (within Run()); mu_
  std::string failure_;                   // what a Poll() in a listener threw; mu_

  struct Requirement {
    const WriterBase* writer;
    TopicId topic;
    std::vector<std::string> tags;  // ReaderTag of each required role
  };
  std::vector<Requirement> requirements_;
  std::vector<WriterBase*> deferred_;
  void FlushDeferred();
  std::atomic<bool> stop_{false};
  State state_ = State::kStarting;
  std::uint64_t step_ = 0, heartbeat_ = 0, received_ = 0, published_ = 0, refused_ = 0;
  std::uint64_t progress_age_ = 0;
  std::string message_;
  std::string saved_message_;  // the message before a wait replaced it
  std::string waiting_for_;    // kWaiting: the role waited for
  Reader<iac_msgs_ServiceStatus> peer_reader_;
  PeerBoard peers_;
  WaitWatch watch_;
  Clock::duration heartbeat_period_{}, linger_{};
  Clock::time_point done_at_{};
  Clock::time_point last_wait_log_{};
};

// The whole of a service's main(): parses the options (plus those
// `add_options` declares), prepares the service, runs what `make` builds, and
// turns every failure into a message and an exit code (2 for a bad command
// line or config, 1 for a failure while running).
int ServiceMain(
    int argc, char** argv, const std::string& role, const std::string& description,
    const std::function<void(CLI::App&)>& add_options,
    const std::function<std::unique_ptr<Service>(const ServiceOptions&, const Experiment&)>& make);

}  // namespace iac::dds
