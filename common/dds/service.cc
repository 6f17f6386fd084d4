#include "common/dds/service.h"

#include <malloc.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <optional>

#include "common/cli/cli.h"
#include "common/dds/convert.h"

#ifndef IAC_DEFAULT_DDS_CONFIG
#error "IAC_DEFAULT_DDS_CONFIG must name the loopback Cyclone XML"
#endif

namespace iac::dds {
namespace {

// Holds mu_ as the dispatching thread for one scope.
class Own {
 public:
  Own(std::unique_lock<std::mutex>& lock, std::atomic<std::thread::id>& owner)
      : lock_(lock), owner_(owner) {
    lock_.lock();
    owner_.store(std::this_thread::get_id());
  }
  ~Own() {
    owner_.store(std::thread::id{});
    lock_.unlock();
  }
  Own(const Own&) = delete;
  Own& operator=(const Own&) = delete;

 private:
  std::unique_lock<std::mutex>& lock_;
  std::atomic<std::thread::id>& owner_;
};

template <class Duration>
std::chrono::steady_clock::duration Ticks(Duration d) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(d);
}

std::chrono::steady_clock::duration Seconds(double s) {
  return Ticks(std::chrono::duration<double>(s));
}

// The roles of --stack; throws ConfigError for an unknown one.
std::vector<Role> ParseStack(const std::vector<std::string>& stack) {
  std::vector<Role> roles;
  for (const std::string& r : stack) {
    const std::optional<Role> role = RoleFromString(r);
    if (!role || *role == Role::kTool) throw ConfigError("--stack", "unknown role '" + r + "'");
    roles.push_back(*role);
  }
  return roles;
}

// "file://ABS" for each of the comma-separated paths, joined by commas;
// throws std::runtime_error naming a path that does not exist.
std::string FileUris(const std::string& paths) {
  std::string uris;
  std::size_t from = 0;
  while (from <= paths.size()) {
    const std::size_t comma = std::min(paths.find(',', from), paths.size());
    const std::string path = paths.substr(from, comma - from);
    if (path.empty() || !std::filesystem::exists(path)) {
      throw std::runtime_error("Cyclone DDS config '" + path + "' (of '" + paths +
                               "') does not exist");
    }
    if (!uris.empty()) uris += ",";
    uris += "file://" + std::filesystem::absolute(path).string();
    from = comma + 1;
  }
  return uris;
}

}  // namespace

std::string DefaultDdsConfig() { return IAC_DEFAULT_DDS_CONFIG; }

const std::string& DispatchDdsConfig() {
  static const std::string xml =
      "<Internal><Watermarks><WhcAdaptive>false</WhcAdaptive><WhcHigh>8 MB</WhcHigh>"
      "<WhcHighInit>8 MB</WhcHighInit></Watermarks></Internal>";
  return xml;
}

void ConfigureCyclone(const std::string& xml_path, bool force) {
  const char* set = std::getenv("CYCLONEDDS_URI");
  std::string uri;
  if (!force && set != nullptr) {
    uri = set;
  } else {
    uri = FileUris(xml_path);
  }
  if (uri.find(DispatchDdsConfig()) == std::string::npos) uri += "," + DispatchDdsConfig();
  if (setenv("CYCLONEDDS_URI", uri.c_str(), 1) != 0) {
    throw std::runtime_error("cannot set CYCLONEDDS_URI");
  }
}

void AddServiceOptions(CLI::App& app, ServiceOptions& o) {
  app.add_option("-c,--config", o.config_file, "experiment config (JSON, docs/configuration.md)")
      ->check(CLI::ExistingFile);
  app.add_option("--set", o.sets,
                 "any config field, e.g. --set progress.smoothing=25 (repeatable)");
  app.add_option("--domain", o.domain, "DDS domain id")->capture_default_str();
  app.add_option("--run-id", o.run_id,
                 "run id carried by every sample (default: the config's, or 'run')");
  app.add_option("--dds-config", o.dds_config,
                 "Cyclone DDS XML, or several separated by commas, merged in order (default: "
                 "$CYCLONEDDS_URI if set, else " +
                     DefaultDdsConfig() + ")");
  app.add_option("--name", o.name, "instance name in ServiceStatus (default: the role)");
  app.add_option("--recover-from", o.recover_from,
                 "a restarted predictor, assessor or world bridge: rebuild the run so far from "
                 "this recording (docs/distribution.md)")
      ->check(CLI::ExistingFile);
  app.add_flag("!--no-pinning", o.pinning,
               "take samples from any writer of the run id, not only from the run's own "
               "services (docs/topics.md; for a robot written without the client library)");
  app.add_option("--stack", o.stack,
                 "roles taking part in the run; writers wait for their readers "
                 "(world_bridge predictor assessor selector [recorder])")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--linger", o.linger, "seconds to stay up once this service's part is done")
      ->capture_default_str();
  app.add_option("--heartbeat", o.heartbeat, "seconds between ServiceStatus samples")
      ->capture_default_str();
  app.add_option("--batch-ms", o.batch_ms,
                 "milliseconds between the packets of the streams off the selector's critical "
                 "path (transitions, errors, statistics, progress), many samples each; 0 sends "
                 "each sample at once (lockstep); free-running runs go faster with 1-5 "
                 "(deploy/bench-stack: 5)")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  app.add_option("--patience", o.patience,
                 "seconds of waiting for a peer before the service says so in its log and "
                 "status (state waiting); a peer silent for 1.5 s is named sooner; 0: never")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--predictors", o.predictors,
                 "predictor instances of the run (docs/distribution.md); with more than one, "
                 "writers wait for the readers of predictor-1 ... predictor-N")
      ->check(CLI::Range(1u, 64u))
      ->capture_default_str();
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error")
      ->capture_default_str();
}

Experiment PrepareService(ServiceOptions& o, const std::string& role) {
  std::string tag = role;
  std::replace(tag.begin(), tag.end(), '_', '-');
  spdlog::set_pattern("[%H:%M:%S.%e] [iac-" + tag + "] [%l] %v");
  const auto level = spdlog::level::from_str(o.log_level);
  if (level == spdlog::level::off && o.log_level != "off") {
    throw ConfigError("--log-level", "unknown level '" + o.log_level + "'");
  }
  spdlog::set_level(level);
  if (o.name.empty()) o.name = role;
  if (!(o.linger >= 0)) throw ConfigError("--linger", "must be at least 0");
  if (!(o.heartbeat > 0)) throw ConfigError("--heartbeat", "must be positive");
  ParseStack(o.stack);
  Experiment e = LoadExperiment(
      o.config_file.empty() ? std::nullopt : std::optional<std::filesystem::path>(o.config_file),
      o.sets);
  if (!o.run_id.empty()) e.run_id = o.run_id;
  if (e.run_id.empty()) e.run_id = "run";
  ConfigureCyclone(o.dds_config.empty() ? DefaultDdsConfig() : o.dds_config, !o.dds_config.empty());
  return e;
}

SignalWatcher::SignalWatcher() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  thread_ = std::thread([this, set] {
    const timespec tick{0, 100 * 1000 * 1000};
    while (!quit_.load()) {
      const int sig = sigtimedwait(&set, nullptr, &tick);
      if (sig <= 0) continue;
      std::lock_guard<std::mutex> lock(mu_);
      if (f_) f_(sig);
    }
  });
}

SignalWatcher::~SignalWatcher() {
  quit_.store(true);
  thread_.join();
}

void SignalWatcher::OnSignal(std::function<void(int)> f) {
  std::lock_guard<std::mutex> lock(mu_);
  f_ = std::move(f);
}

Service::Service(Role role, const ServiceOptions& opts, const Experiment& config)
    : opts_(opts),
      config_(config),
      role_(role),
      stack_(ParseStack(opts.stack)),
      name_(opts.name.empty() ? std::string(ToString(role)) : opts.name),
      run_id_(config.run_id),
      writer_tag_(WriterTag(ToString(role), name_, run_id_)),
      participant_(static_cast<dds_domainid_t>(opts.domain)),
      waitset_(participant_),
      wake_guard_(participant_),
      listener_(&Service::OnDataAvailable, this),
      pins_(participant_, run_id_, opts.predictors, !opts.pinning),
      status_topic_(MakeTopic<iac_msgs_ServiceStatus>(participant_)),
      status_writer_(AddWriter(status_topic_)),
      peer_reader_(AddReader(status_topic_)),
      watch_(Seconds(opts.patience), Seconds(1.5)) {
  const bool shard = role_ == Role::kPredictor && opts_.predictors > 1;
  reader_tag_ = ReaderTag(shard ? name_ : std::string(ToString(role_)), run_id_);
  heartbeat_period_ = Seconds(opts_.heartbeat);
  linger_ = Seconds(opts_.linger);
  waitset_.Attach(wake_guard_.get(), 0);
  if (opts_.batch_ms > 0) EnableWriteBatching();
  spdlog::info("{} '{}' of run '{}' on domain {}", ToString(role_), name_, run_id_, opts.domain);
}

Service::~Service() = default;

void Service::Wake() noexcept {
  try {
    wake_guard_.Trigger();
  } catch (const std::exception& e) {
    spdlog::warn("cannot wake the waitset: {}", e.what());
  }
}

void Service::OnUserSignal() { spdlog::info("SIGUSR1: nothing to do for this service"); }

void Service::UserSignal() {
  OnUserSignal();
  Wake();
}

void Service::RequestStop() {
  stop_.store(true);
  Wake();
}

void Service::OnDataAvailable(dds_entity_t, void* self) { static_cast<Service*>(self)->Dispatch(); }

void Service::Drain() {
  while (pending_.exchange(false)) Poll();
}

void Service::Dispatch() noexcept {
  pending_.store(true);
  // Called from inside Poll() (a write of ours delivered to a listening
  // reader of ours; AddReader avoids it for ServiceStatus): the thread that
  // holds mu_ polls again before it lets go.
  if (InDispatch()) return;
  for (;;) {
    std::unique_lock<std::mutex> lock(mu_, std::try_to_lock);
    // Taken: the holder reads the note before it lets go.
    if (!lock.owns_lock()) return;
    // Not running (yet, or any more): Run() polls when it starts.
    if (!dispatching_) return;
    owner_.store(std::this_thread::get_id());
    try {
      Drain();
    } catch (const std::exception& e) {
      // Run() reports it and exits with 1, as for a failure on its own thread.
      failure_ = e.what();
      dispatching_ = false;
      Wake();
    }
    owner_.store(std::thread::id{});
    lock.unlock();
    // A note left between the last Drain() and the unlock finds no holder.
    if (!pending_.load()) return;
  }
}

bool Service::InStack(Role role) const {
  return std::find(stack_.begin(), stack_.end(), role) != stack_.end();
}

void Service::RequireReaders(const WriterBase& w, TopicId topic) {
  Requirement req{&w, topic, {}};
  for (std::string_view text : Info(topic).readers) {
    const std::optional<Role> r = RoleFromString(text);
    if (!r || !InStack(*r)) continue;
    if (*r == Role::kPredictor && opts_.predictors > 1) {
      for (std::uint32_t k = 1; k <= opts_.predictors; ++k) {  // every instance but this one
        const std::string name = std::string(kPredictor) + "-" + std::to_string(k);
        if (name != name_) req.tags.push_back(ReaderTag(name, run_id_));
      }
    } else if (*r != role_) {
      req.tags.push_back(ReaderTag(*r, run_id_));
    }
  }
  requirements_.push_back(std::move(req));
}

void Service::Defer(WriterBase& w) {
  if (opts_.batch_ms <= 0) return;
  w.Defer();
  deferred_.push_back(&w);
}

void Service::FlushDeferred() {
  for (WriterBase* w : deferred_) w->Flush();
}

bool Service::WritersMatched() {
  std::vector<std::string> missing;
  for (const Requirement& req : requirements_) {
    const auto have = req.writer->MatchedReaderUserData();
    for (const std::string& tag : req.tags) {
      if (std::find(have.begin(), have.end(), tag) == have.end()) {
        missing.push_back(std::string(Info(req.topic).name) + " <- " + tag);
      }
    }
  }
  if (missing.empty()) return true;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_wait_log_ > std::chrono::seconds(2)) {
    last_wait_log_ = now;
    spdlog::info("waiting for {} reader(s), e.g. {}", missing.size(), missing.front());
  }
  return false;
}

void Service::TakeWorldSpec(Reader<iac_msgs_WorldSpec>& reader,
                            const std::optional<WorldSpec>& have, std::uint64_t have_steps,
                            const std::function<void(WorldSpec, std::uint64_t)>& first) {
  reader.TakeAll([&](const iac_msgs_WorldSpec& m, const dds_sample_info_t& info) {
    if (!FromRun(reader, info, TopicId::kWorldSpec)) return;
    CountReceived();
    try {
      CheckRun(m.run_id, run_id_);
      WorldSpec spec = ToWorldSpec(m);
      if (have) {
        if (spec != *have || m.steps != have_steps) {
          throw SampleError("a second, different world spec for this run");
        }
        return;  // the same spec again
      }
      first(std::move(spec), m.steps);
    } catch (const SampleError& e) {
      Refuse(TopicId::kWorldSpec, m.step, e.what());
    }
  });
}

void Service::Refuse(TopicId topic, std::uint64_t step, const std::string& reason) {
  ++refused_;
  message_ =
      std::string("refused ") + Info(topic).name + " step " + std::to_string(step) + ": " + reason;
  if (refused_ <= 20 || refused_ % 100 == 0) {
    spdlog::warn("{} (refused so far: {})", message_, refused_);
  }
}

WriterPins::Verdict Service::Judge(const ReaderBase& reader, const dds_sample_info_t& info,
                                   TopicId topic) {
  WriterPins::Verdict v = pins_.Check(reader, info.publication_handle, topic);
  if (!v.run && v.first) {
    message_ = std::string("refused ") + Info(topic).name + " from a foreign writer: " + v.reason;
    spdlog::warn("{} (its samples are refused and counted)", message_);
  }
  return v;
}

bool Service::FromRun(const ReaderBase& reader, const dds_sample_info_t& info, TopicId topic) {
  return Judge(reader, info, topic).run;
}

bool Service::StatusFromRun(const ReaderBase& reader, const dds_sample_info_t& info,
                            const iac_msgs_ServiceStatus& m) {
  if (View(m.run_id) != run_id_) return false;  // another run's heartbeat: not ours to judge
  const WriterPins::Verdict v = Judge(reader, info, TopicId::kServiceStatus);
  return v.run && (v.name.empty() || v.name == View(m.service));  // empty: --no-pinning
}

void Service::WatchPeers(Clock::time_point now) {
  peer_reader_.TakeAll([&](const iac_msgs_ServiceStatus& m, const dds_sample_info_t& info) {
    if (!StatusFromRun(peer_reader_, info, m)) return;
    if (View(m.service) != name_) peers_.Heard(RoleOf(m), m.pid, now);
  });
  if (opts_.patience <= 0 || (state_ != State::kRunning && state_ != State::kWaiting)) {
    if (watch_.waiting()) {
      message_ = saved_message_;
      waiting_for_.clear();
    }
    watch_.Reset();
    return;
  }
  const WaitChange c = watch_.Update(step_, Awaiting(), peers_, now);
  if (c.kind == WaitChange::kNone) return;
  if (c.kind == WaitChange::kEnd) {
    spdlog::info("{}", c.message);
    message_ = saved_message_;
    waiting_for_.clear();
    SetState(State::kRunning);
    return;
  }
  spdlog::warn("{}", c.message);
  if (c.kind == WaitChange::kStart) saved_message_ = message_;
  message_ = c.message;
  waiting_for_ = std::string(ToString(c.peer));
  if (state_ == State::kWaiting) PublishStatus();
  SetState(State::kWaiting);
}

void Service::SetState(State state) {
  if (state == state_) return;
  FlushDeferred();  // what was written before the change goes first
  spdlog::info("state {} -> {} (step {})", ToString(state_), ToString(state), step_);
  state_ = state;
  if (state_ == State::kDone) {
    done_at_ = std::chrono::steady_clock::now();
    Wake();  // Run() times the linger from now
  }
  PublishStatus();
}

void Service::PublishStatus() {
  iac_msgs_ServiceStatus m{};
  m.service = Str(name_);
  m.role = ToWire(role_);
  m.run_id = Str(run_id_);
  m.step = step_;
  m.state = ToWire(state_);
  m.heartbeat = ++heartbeat_;
  m.received = received_;
  m.published = published_;
  m.refused = refused_;
  m.foreign = pins_.foreign();
  m.progress_age = progress_age_;
  m.pid = static_cast<std::int32_t>(getpid());
  m.message = Str(message_);
  m.waiting_for = Str(waiting_for_);
  status_writer_.Write(m);
}

int Service::Run() {
  std::unique_lock<std::mutex> lock(mu_, std::defer_lock);
  int code = 0;
  try {
    {
      const Own own(lock, owner_);
      dispatching_ = true;
    }
    Loop(lock);
  } catch (const std::exception& e) {
    const Own own(lock, owner_);
    Fail(e.what());
    code = 1;
  }
  const Own own(lock, owner_);
  Finish();
  return code;
}

void Service::Loop(std::unique_lock<std::mutex>& lock) {
  Clock::time_point next_beat = Clock::now();
  Clock::time_point next_trim = next_beat + kTrimPeriod;
  for (;;) {
    std::optional<Clock::time_point> until;
    {
      const Own own(lock, owner_);
      until = Turn(next_beat);
    }
    if (!until) return;
    if (Clock::now() >= next_trim) {
      // Cyclone frees acknowledged samples in bursts on other threads than
      // those that allocated them; without this the freed pages stay
      // resident and RSS creeps up (docs/architecture.md, "Memory").
      malloc_trim(0);
      next_trim = Clock::now() + kTrimPeriod;
    }
    // A listener that found mu_ taken left a note: poll again now.
    if (pending_.load()) continue;
    const auto wait = std::max<Clock::duration>(*until - Clock::now(), Clock::duration::zero());
    waitset_.Wait(std::chrono::duration_cast<std::chrono::nanoseconds>(wait).count());
    wake_guard_.TakeTriggered();
  }
}

std::optional<Service::Clock::time_point> Service::Turn(Clock::time_point& next_beat) {
  if (!failure_.empty()) throw std::runtime_error(failure_);
  if (stop_.load()) {
    dispatching_ = false;
    SetState(State::kStopping);
    return std::nullopt;
  }
  Clock::time_point now = Clock::now();
  if (now >= next_beat) {
    PublishStatus();
    next_beat = now + heartbeat_period_;
  }
  if (state_ == State::kStarting && Prepared() && WritersMatched()) {
    SetState(State::kReady);
    OnReady();
  }
  pending_.store(false);
  Poll();
  Drain();
  now = Clock::now();
  WatchPeers(now);
  if (state_ == State::kDone && now - done_at_ >= linger_) {
    dispatching_ = false;
    return std::nullopt;
  }
  FlushDeferred();
  return NextWake(now, next_beat);
}

Service::Clock::time_point Service::NextWake(Clock::time_point now,
                                             Clock::time_point next_beat) const {
  Clock::time_point until = next_beat;
  if (!deferred_.empty()) {
    until = std::min(until, now + Ticks(std::chrono::duration<double, std::milli>(opts_.batch_ms)));
  }
  if (state_ == State::kStarting) until = std::min(until, now + std::chrono::milliseconds(20));
  if (state_ == State::kDone) until = std::min(until, done_at_ + linger_);
  return until;
}

void Service::Fail(const std::string& what) noexcept {
  dispatching_ = false;
  spdlog::error("failed: {}", what);
  try {
    message_ = "failed: " + what;
    state_ = State::kFailed;
    PublishStatus();
  } catch (const std::exception&) {
  }
}

void Service::Finish() noexcept {
  try {
    FlushDeferred();
  } catch (const std::exception& e) {
    spdlog::warn("cannot send the last samples: {}", e.what());
  }
  spdlog::info("exiting: step {}, received {}, published {}, refused {}", step_, received_,
               published_, refused_);
}

int ServiceMain(
    int argc, char** argv, const std::string& role, const std::string& description,
    const std::function<void(CLI::App&)>& add_options,
    const std::function<std::unique_ptr<Service>(const ServiceOptions&, const Experiment&)>& make) {
  SignalWatcher signals;  // first: the DDS threads inherit its signal mask
  CLI::App app{description};
  ServiceOptions opts;
  std::string bad_domain_env;  // a bad IAC_DOMAIN: a usage error unless --domain is given
  try {
    opts.domain = cli::DefaultDomain();
  } catch (const CLI::ValidationError& e) {
    bad_domain_env = e.what();
  }
  AddServiceOptions(app, opts);
  if (add_options) add_options(app);
  if (const auto code = cli::Parse(app, argc, argv)) return *code;
  // The program's name in its messages (iac-robot-example serves the role world_bridge).
  const std::string exe = std::filesystem::path(argv[0]).filename().string();
  std::unique_ptr<Service> service;
  Experiment config;
  try {
    if (!bad_domain_env.empty() && app.count("--domain") == 0)
      throw ConfigError("", bad_domain_env);
    config = PrepareService(opts, role);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", exe.c_str(), e.what());
    return 2;
  }
  try {
    service = make(opts, config);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "%s: error: %s\n", exe.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: cannot start: %s\n", exe.c_str(), e.what());
    return 1;
  }
  Service* s = service.get();
  signals.OnSignal([s](int sig) {
    if (sig == SIGUSR1) return s->UserSignal();
    spdlog::info("signal {}: stopping", sig);
    s->RequestStop();
  });
  const int code = service->Run();
  signals.OnSignal(nullptr);
  return code;
}

}  // namespace iac::dds
