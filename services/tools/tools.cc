#include "services/tools/tools.h"

#include <fnmatch.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <thread>

#include "common/cli/cli.h"
#include "common/config/config.h"
#include "common/dds/convert.h"
#include "common/dds/raw.h"
#include "common/dds/service.h"
#include "common/mcap/reader.h"
#include "common/runner/runner.h"
#include "services/tools/runner_layout.h"

namespace iac::tools {

using nlohmann::json;

void AddLiveOptions(CLI::App* c, LiveOptions& live) {
  std::string bad_env;
  try {
    live.domain = cli::DefaultDomain();
  } catch (const CLI::ValidationError& e) {
    bad_env = e.what();
  }
  auto* domain =
      c->add_option("--domain", live.domain, "DDS domain id (default: $IAC_DOMAIN, else 0)")
          ->capture_default_str();
  c->add_option("--dds-config", live.dds_config,
                "Cyclone XML, or several separated by commas, merged in order (default: "
                "$CYCLONEDDS_URI, else the loopback XML)");
  if (bad_env.empty()) return;
  c->callback([domain, bad_env] {
    if (domain->count() == 0) throw CLI::ValidationError(bad_env);
  });
}

bool Filter::Keeps(const std::string& topic) const {
  auto any = [&](const std::vector<std::string>& ps) {
    for (const std::string& p : ps) {
      if (fnmatch(p.c_str(), topic.c_str(), 0) == 0) return true;
    }
    return false;
  };
  if (!include.empty() && !any(include)) return false;
  return !any(exclude);
}

std::optional<std::string> Filter::Unmatched(const std::vector<std::string>& topics) const {
  for (const std::string& p : include) {
    bool hit = false;
    for (const std::string& t : topics) hit = hit || fnmatch(p.c_str(), t.c_str(), 0) == 0;
    if (!hit) return p;
  }
  return std::nullopt;
}

namespace {

void Err(const std::string& s) { std::fprintf(stderr, "iac-tool: %s\n", s.c_str()); }

std::string Dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

// The JSON of a recorded message: the sample decoded with Cyclone's CDR code
// and the IDL's field names, or {"error"} / {"bytes"} when it cannot be.
json MessageJson(const mcap::MessageView& v) {
  json sample;
  const dds::RawTopic* t = dds::FindStackTopic(v.channel->topic);
  if (!t || v.channel->message_encoding != "cdr") {
    sample = {{"bytes", v.message.data.size()}};
  } else {
    try {
      dds::DecodedSample s(t->desc, v.message.data);
      sample = dds::SampleJson(*t->id, s.get());
    } catch (const dds::CdrError& e) {
      sample = {{"error", e.what()}};
    }
  }
  return {{"topic", v.channel->topic},
          {"seq", v.message.sequence},
          {"recv_ns", v.message.log_time},
          {"source_ns", v.message.publish_time},
          {"sample", std::move(sample)}};
}

// Reports how a scan ended; returns the exit code.
// 2 with a message naming the pattern when `f` includes a topic that `r`
// does not have; 0 otherwise.
int CheckTopics(mcap::McapReader& r, const Filter& f, const std::string& file) {
  if (f.include.empty()) return 0;  // every topic: nothing to look up
  std::vector<std::string> topics;
  for (const auto& [id, c] : r.channels()) topics.push_back(c.topic);
  const std::optional<std::string> p = f.Unmatched(topics);
  if (!p) return 0;
  std::string list;
  for (const std::string& t : topics) list += (list.empty() ? "" : ", ") + t;
  Err("error: " + file + " has no topic matching '" + *p +
      "' (its topics: " + (list.empty() ? "none" : list) + ")");
  return 2;
}

// 0 for an intact file; 1 with a message for a damaged one: corrupt, or cut
// short (saying what is readable up to its last complete chunk).
int InfoEnd(const mcap::FileInfo& fi, const std::string& file) {
  if (fi.from_summary || fi.scan.complete()) return 0;
  if (fi.scan.end == mcap::ScanStatus::End::kCorrupt) {
    Err("error: " + file + " is corrupt: " + fi.scan.reason + " (the messages before it are " +
        "readable)");
    return 1;
  }
  if (fi.statistics.message_count == 0) {
    Err("error: " + file + " holds no message: " +
        (fi.file_size == 0 ? std::string("the file is empty") : fi.scan.reason));
    return 1;
  }
  Err("error: " + file +
      " is cut short (a recorder killed, still running or out of disk): " + fi.scan.reason +
      "; readable up to its last complete chunk: " + std::to_string(fi.statistics.message_count) +
      " messages in " + std::to_string(fi.statistics.chunk_count) + " chunks (`iac-tool doctor " +
      file + "` says more; cat and export read them)");
  return 1;
}

int ScanEnd(const mcap::ScanStatus& st, const std::string& file) {
  if (st.complete()) return 0;
  if (st.end == mcap::ScanStatus::End::kTruncated) {
    Err("warning: " + file + " is cut short (a recorder still running or killed): " + st.reason);
    return 0;
  }
  Err("error: " + file + " is corrupt: " + st.reason + " (messages before it were printed)");
  return 1;
}

template <class F>
int WithReader(const std::string& file, F&& f) {
  try {
    mcap::McapReader r = mcap::McapReader::Open(file);
    return f(r);
  } catch (const mcap::McapError& e) {
    Err("error: " + file + ": " + e.what());
    return 2;
  }
}

void UseDds(const LiveOptions& o) {
  dds::ConfigureCyclone(o.dds_config.empty() ? dds::DefaultDdsConfig() : o.dds_config,
                        !o.dds_config.empty());
}

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

// ---- info

namespace {

// The recorder's iac.recorder metadata record, if the file has one.
std::optional<mcap::KeyValueMap> RecorderRecord(const mcap::FileInfo& fi) {
  std::optional<mcap::KeyValueMap> rec;
  for (const mcap::Metadata& m : fi.metadata) {
    if (m.name == "iac.recorder") rec = m.metadata;
  }
  return rec;
}

json InfoJson(const std::string& file, const mcap::FileInfo& fi,
              const std::optional<mcap::KeyValueMap>& rec) {
  json j;
  j["file"] = file;
  j["bytes"] = fi.file_size;
  j["from_summary"] = fi.from_summary;
  j["complete"] = fi.from_summary || fi.scan.complete();
  if (!fi.from_summary) j["scan"] = fi.scan.ToString();
  const mcap::Statistics& st = fi.statistics;
  j["messages"] = st.message_count;
  j["start_ns"] = st.message_start_time;
  j["end_ns"] = st.message_end_time;
  j["duration_s"] = st.message_count
                        ? static_cast<double>(st.message_end_time - st.message_start_time) / 1e9
                        : 0.0;
  j["topics"] = json::array();
  for (const mcap::TopicInfo& t : fi.topics) {
    j["topics"].push_back({{"topic", t.topic},
                           {"type", t.schema_name},
                           {"count", t.message_count},
                           {"metadata", t.metadata}});
  }
  if (rec) {
    j["missed_samples"] =
        std::stoull(rec->count("missed_samples") ? rec->at("missed_samples") : "0");
    j["recorder"] = *rec;
  } else {
    j["missed_samples"] = nullptr;
  }
  return j;
}

// The line on missed samples that ends the text of `info`.
std::string MissedLine(const std::optional<mcap::KeyValueMap>& rec) {
  if (!rec) {
    return "missed samples: unknown (no iac.recorder metadata: the recorder did not close this "
           "file)\n";
  }
  auto get = [&](const char* k) { return rec->count(k) ? rec->at(k) : std::string("?"); };
  return "missed samples: " + get("missed_samples") + " (sequence gaps " + get("sequence_gaps") +
         ", queue full " + get("queue_dropped") + ", lost in DDS " + get("dds_lost") + ")\n" +
         (rec->count("foreign_samples") && rec->at("foreign_samples") != "0"
              ? "foreign samples refused (writers not of the run; not recorded): " +
                    rec->at("foreign_samples") + "\n"
              : "");
}

}  // namespace

int Info(const std::string& file, bool as_json, std::ostream& out) {
  return WithReader(file, [&](mcap::McapReader& r) {
    const mcap::FileInfo fi = r.Info();
    const std::optional<mcap::KeyValueMap> rec = RecorderRecord(fi);
    if (as_json) {
      out << InfoJson(file, fi, rec).dump(2) << "\n";
    } else {
      out << mcap::FormatInfo(fi) << MissedLine(rec);
    }
    return InfoEnd(fi, file);
  });
}

// ---- cat

int Cat(const std::string& file, const Filter& f, std::uint64_t limit, std::ostream& out) {
  return WithReader(file, [&](mcap::McapReader& r) {
    if (const int code = CheckTopics(r, f, file)) return code;
    std::uint64_t n = 0;
    const mcap::ScanStatus st = r.ForEachMessage([&](const mcap::MessageView& v) {
      if (!f.Keeps(v.channel->topic)) return true;
      out << Dump(MessageJson(v)) << "\n";
      return limit == 0 || ++n < limit;
    });
    if (limit && n >= limit) return 0;
    return ScanEnd(st, file);
  });
}

// ---- export

namespace {

void Flatten(const json& j, const std::string& prefix,
             std::vector<std::pair<std::string, json>>& out) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) Flatten(v, prefix.empty() ? k : prefix + "." + k, out);
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) Flatten(j[i], prefix + "." + std::to_string(i), out);
  } else {
    out.emplace_back(prefix, j);
  }
}

std::string CsvCell(const json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean()) return v.get<bool>() ? "1" : "0";
  if (!v.is_string()) return v.dump();
  const std::string s = v.get<std::string>();
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

std::string FileStem(const std::string& topic) {
  std::string s = topic;
  std::replace(s.begin(), s.end(), '/', '_');
  return s;
}

}  // namespace

namespace {

using Columns = std::map<std::string, std::vector<std::string>>;  // by topic

// The CSV columns of each kept topic: every flattened field any of its
// samples has, in the order they are first seen.
Columns CsvColumns(mcap::McapReader& r, const Filter& f) {
  Columns columns;
  std::map<std::string, std::set<std::string>> seen;
  r.ForEachMessage([&](const mcap::MessageView& v) {
    if (!f.Keeps(v.channel->topic)) return true;
    std::vector<std::pair<std::string, json>> cells;
    Flatten(MessageJson(v)["sample"], "", cells);
    auto& cols = columns[v.channel->topic];
    auto& s = seen[v.channel->topic];
    for (const auto& [k, _] : cells) {
      if (s.insert(k).second) cols.push_back(k);
    }
    return true;
  });
  return columns;
}

// One output file per topic, DIR/<topic with / as _>.<format>, opened (with
// its CSV header) at the topic's first message; counts the rows of each.
class TopicFiles {
 public:
  TopicFiles(std::string dir, std::string format, Columns columns)
      : dir_(std::move(dir)), format_(std::move(format)), columns_(std::move(columns)) {}

  // Appends the message as a row; throws McapError if the file cannot be written.
  void Write(const mcap::MessageView& v) {
    const std::string& topic = v.channel->topic;
    std::ofstream& f = Open(topic);
    const json j = MessageJson(v);
    if (format_ == "jsonl") {
      f << Dump(j) << "\n";
    } else {
      std::vector<std::pair<std::string, json>> cells;
      Flatten(j["sample"], "", cells);
      const std::map<std::string, json> by(cells.begin(), cells.end());
      f << v.message.log_time << "," << v.message.publish_time << "," << v.message.sequence;
      for (const std::string& c : columns_[topic]) {
        auto it = by.find(c);
        f << "," << (it == by.end() ? std::string() : CsvCell(it->second));
      }
      f << "\n";
    }
    ++rows_[topic];
  }

  // Each file written and its row count, one a line.
  void Report(std::ostream& out) const {
    for (const auto& [topic, n] : rows_) out << Path(topic).string() << "  " << n << " rows\n";
  }

 private:
  std::filesystem::path Path(const std::string& topic) const {
    return std::filesystem::path(dir_) / (FileStem(topic) + "." + format_);
  }

  std::ofstream& Open(const std::string& topic) {
    auto& fp = files_[topic];
    if (fp) return *fp;
    fp = std::make_unique<std::ofstream>(Path(topic));
    if (!*fp) throw mcap::McapError("cannot write " + Path(topic).string());
    if (format_ == "csv") {
      *fp << "log_time,publish_time,sequence";
      for (const std::string& c : columns_[topic]) *fp << "," << c;
      *fp << "\n";
    }
    return *fp;
  }

  std::string dir_, format_;
  Columns columns_;
  std::map<std::string, std::unique_ptr<std::ofstream>> files_;
  std::map<std::string, std::uint64_t> rows_;
};

}  // namespace

int Export(const std::string& file, const Filter& f, const std::string& format,
           const std::string& dir, std::ostream& out) {
  if (format != "csv" && format != "jsonl") {
    Err("error: --format must be csv or jsonl, got '" + format + "'");
    return 2;
  }
  return WithReader(file, [&](mcap::McapReader& r) {
    if (const int code = CheckTopics(r, f, file)) return code;
    std::filesystem::create_directories(dir);
    TopicFiles files(dir, format, format == "csv" ? CsvColumns(r, f) : Columns{});
    const mcap::ScanStatus st = r.ForEachMessage([&](const mcap::MessageView& v) {
      if (f.Keeps(v.channel->topic)) files.Write(v);
      return true;
    });
    files.Report(out);
    return ScanEnd(st, file);
  });
}

// ---- export --runner-layout

std::optional<Experiment> RecordedConfig(mcap::McapReader& r) {
  std::optional<Experiment> config;
  for (const mcap::Attachment& a : r.ReadAttachments()) {
    if (a.name != "experiment.json") continue;
    try {
      config = ParseExperimentJson(std::string(a.data.begin(), a.data.end()));
    } catch (const std::exception& e) {
      Err("warning: the recording's experiment.json is refused (" + std::string(e.what()) +
          "); labels from the world's defaults");
    }
  }
  return config;
}

namespace {

// Hands one recorded message to `run` if its topic is one the runner layout
// needs. Returns false for a sample that does not decode or is refused.
bool Collect(const mcap::MessageView& v, RecordedRun& run) {
  const dds::RawTopic* t = dds::FindStackTopic(v.channel->topic);
  if (!t) return true;
  try {
    dds::DecodedSample s(t->desc, v.message.data);
    switch (*t->id) {
      case dds::TopicId::kWorldSpec:
        run.OnWorldSpec(s.as<iac_msgs_WorldSpec>());
        break;
      case dds::TopicId::kTransition:
        run.OnTransition(s.as<iac_msgs_Transition>());
        break;
      case dds::TopicId::kMotorCommand:
        run.OnMotorCommand(s.as<iac_msgs_MotorCommand>());
        break;
      case dds::TopicId::kPredictionError:
        run.OnPredictionError(s.as<iac_msgs_PredictionError>());
        break;
      case dds::TopicId::kRegionSplit:
        run.OnRegionSplit(s.as<iac_msgs_RegionSplit>());
        break;
      default:
        break;
    }
  } catch (const std::exception&) {
    return false;
  }
  return true;
}

}  // namespace

int ExportRunnerLayout(const std::string& file, const std::string& dir, std::ostream& out) {
  return WithReader(file, [&](mcap::McapReader& r) -> int {
    const std::optional<Experiment> config = RecordedConfig(r);
    RecordedRun run;
    std::uint64_t undecodable = 0;
    const mcap::ScanStatus st = r.ForEachMessage([&](const mcap::MessageView& v) {
      if (!Collect(v, run)) ++undecodable;
      return true;
    });
    const int scan_code = ScanEnd(st, file);
    if (!run.spec()) {
      Err("error: " + file + " has no iac/world_spec sample: the trace needs the world's channels");
      return 1;
    }
    const std::unique_ptr<World> world = LabelWorld(config, run.world_name());
    if (!world) {
      Err("warning: world '" + run.world_name() + "' is not simulated here: no label columns");
    }
    RecordedRun::Written n;
    {
      CsvTraceWriter w(dir, *run.spec(), world ? world->LabelNames() : std::vector<std::string>{});
      n = run.WriteTo(w, world.get());
    }
    out << dir << "/trace.csv  " << n.steps << " steps";
    if (n.incomplete)
      out << " (" << n.incomplete << " steps left out: their transition or error is missing)";
    out << "\n" << dir << "/splits.csv  " << run.splits() << " splits\n";
    if (undecodable)
      Err("warning: " + std::to_string(undecodable) + " samples could not be decoded");
    return scan_code;
  });
}

// ---- echo

int Echo(const LiveOptions& o, const std::string& topic, std::uint64_t count, double timeout,
         std::ostream& out) {
  const dds::RawTopic* t = dds::FindStackTopic(topic);
  if (!t) {
    std::string names;
    for (const auto& x : dds::StackRawTopics()) names += " " + x.name;
    Err("error: unknown topic '" + topic + "' (topics:" + names + ")");
    return 2;
  }
  UseDds(o);
  dds::Participant p(static_cast<dds_domainid_t>(o.domain));
  const dds::Qos q = dds::TopicQos(*t->id);
  dds::RawTopicEntity te(p, *t, q);
  dds::RawReader reader(p, te, q);
  dds::WaitSet ws(p);
  ws.Attach(reader.condition(), 1);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  std::uint64_t n = 0;
  while (count == 0 || n < count) {
    const auto now = std::chrono::steady_clock::now();
    if (timeout > 0 && now >= deadline) break;
    ws.Wait(timeout > 0
                ? std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - now).count()
                : DDS_MSECS(500));
    reader.TakeAll([&](std::span<const std::uint8_t> bytes, const dds_sample_info_t& info) {
      if (count && n >= count) return;
      json sample;
      try {
        dds::DecodedSample s(t->desc, bytes);
        sample = dds::SampleJson(*t->id, s.get());
      } catch (const dds::CdrError& e) {
        sample = {{"error", e.what()}};
      }
      out << Dump({{"topic", topic},
                   {"seq", n++},
                   {"recv_ns", NowNs()},
                   {"source_ns", info.source_timestamp},
                   {"sample", sample}})
          << "\n";
    });
    out.flush();
  }
  return 0;
}

// ---- replay

namespace {

// A writer of one recorded channel, with its topic's own QoS.
struct ReplayWriter {
  const dds::RawTopic* t;
  std::unique_ptr<dds::RawTopicEntity> topic;
  std::unique_ptr<dds::RawWriter> writer;
};
using ReplayWriters = std::map<std::uint16_t, ReplayWriter>;  // by channel id

// A writer for each channel of a stack topic that the filter keeps. Each
// declares the writer tag of the topic's writing role in run `run` (pins.h),
// so that the services of that run take what it replays.
ReplayWriters OpenWriters(dds::Participant& p, mcap::McapReader& r, const Filter& f,
                          const std::string& run) {
  ReplayWriters outs;
  for (const auto& [id, ch] : r.channels()) {
    const dds::RawTopic* t = dds::FindStackTopic(ch.topic);
    if (!t || !f.Keeps(ch.topic)) continue;
    ReplayWriter x{t, std::make_unique<dds::RawTopicEntity>(p, *t, dds::TopicQos(*t->id)), nullptr};
    dds::Qos qos = dds::TopicQos(*t->id);
    const std::string_view role = dds::Info(*t->id).writers.front();
    qos.UserData(dds::WriterTag(role, role, run));
    x.writer = std::make_unique<dds::RawWriter>(p, *x.topic, qos);
    outs.emplace(id, std::move(x));
  }
  return outs;
}

// The reader tags of run `run_id` that the roles in `wait_for` declare on
// the topic `x` writes.
std::vector<std::string> AwaitedTags(const ReplayWriter& x, const ReplayOptions& o) {
  std::vector<std::string> tags;
  for (std::string_view role : dds::Info(*x.t->id).readers) {
    if (std::find(o.wait_for.begin(), o.wait_for.end(), role) != o.wait_for.end()) {
      tags.push_back(dds::ReaderTag(role, o.run_id));
    }
  }
  return tags;
}

// Waits until every writer has matched the readers --wait-for names, up to
// --wait-timeout. Returns false (after saying which) if one has not.
bool WaitForReaders(const ReplayWriters& outs, const ReplayOptions& o) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait_timeout);
  for (const auto& [id, x] : outs) {
    const std::vector<std::string> tags = AwaitedTags(x, o);
    for (;;) {
      const auto have = x.writer->MatchedReaderUserData();
      bool all = true;
      for (const std::string& tag : tags)
        all = all && std::find(have.begin(), have.end(), tag) != have.end();
      if (all) break;
      if (std::chrono::steady_clock::now() > deadline) {
        Err("error: the readers of " + x.t->name + " (roles of --wait-for) did not match within " +
            std::to_string(o.wait_timeout) + " s");
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  return true;
}

// Whether every role of --wait-for reports, on the status topic, that it
// can take part in the run (ready or later) within the timeout: its readers
// matching ours is not enough, its own writers must have matched their
// readers too, or what it writes first is lost to them.
bool WaitForReady(const dds::Participant& p, const ReplayOptions& o) {
  if (o.wait_for.empty()) return true;
  auto topic = dds::MakeTopic<iac_msgs_ServiceStatus>(p);
  auto reader = dds::MakeReader(p, topic, "");
  std::set<std::string> ready;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait_timeout);
  while (ready.size() < o.wait_for.size()) {
    reader.TakeAll([&](const iac_msgs_ServiceStatus& m, const dds_sample_info_t&) {
      const std::string role(dds::ToString(dds::RoleOf(m)));
      const dds::State st = dds::StateOf(m);
      if (dds::View(m.run_id) != o.run_id || st == dds::State::kStarting) return;
      if (std::find(o.wait_for.begin(), o.wait_for.end(), role) != o.wait_for.end()) {
        ready.insert(role);
      }
    });
    if (std::chrono::steady_clock::now() > deadline) {
      Err("error: the roles of --wait-for did not all report ready within " +
          std::to_string(o.wait_timeout) + " s");
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

// Sleeps until a message is due: its log_time's distance from the first
// message's, divided by `rate`, after construction.
class Pacer {
 public:
  explicit Pacer(double rate) : rate_(rate), start_(std::chrono::steady_clock::now()) {}

  void WaitFor(mcap::Timestamp log_time) {
    if (!t0_) t0_ = log_time;
    const double dt = static_cast<double>(log_time - std::min(*t0_, log_time)) / 1e9 / rate_;
    std::this_thread::sleep_until(start_ +
                                  std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(dt)));
  }

 private:
  double rate_;
  std::chrono::steady_clock::time_point start_;
  std::optional<mcap::Timestamp> t0_;
};

// Publishes one recorded sample. Returns false if it does not decode.
bool Publish(const ReplayWriter& x, const mcap::MessageView& v) {
  try {
    dds::DecodedSample s(x.t->desc, v.message.data);
    x.writer->Write(s.get());
  } catch (const dds::CdrError&) {
    return false;
  }
  // Every service needs the world spec before anything else: it is in
  // their readers (acknowledged) before the next sample goes out.
  if (*x.t->id == dds::TopicId::kWorldSpec && !x.writer->WaitForAcks(DDS_SECS(10))) {
    Err("warning: the world spec was not acknowledged by every reader within 10 s");
  }
  return true;
}

}  // namespace

int Replay(const std::string& file, const ReplayOptions& o, std::ostream& out) {
  if (!o.fast && !(o.rate > 0)) {
    Err("error: --rate must be positive");
    return 2;
  }
  return WithReader(file, [&](mcap::McapReader& r) -> int {
    UseDds(o.live);
    dds::Participant p(static_cast<dds_domainid_t>(o.live.domain));
    std::string run = o.run_id;
    if (run.empty()) {
      const auto rec = RecorderRecord(r.Info());
      if (rec && rec->count("run_id")) run = rec->at("run_id");
    }
    const ReplayWriters outs = OpenWriters(p, r, o.filter, run);
    if (outs.empty()) {
      Err("error: no topic of " + file + " to replay (after the filters)");
      return 1;
    }
    if (!WaitForReaders(outs, o)) return 1;
    const auto w0 = std::chrono::steady_clock::now();
    Pacer pacer(o.rate);
    std::uint64_t n = 0, bad = 0;
    // The world spec goes first (the services need it to become ready);
    // the rest once every role of --wait-for is ready.
    bool ready = false, unready = false;
    const mcap::ScanStatus st = r.ForEachMessage([&](const mcap::MessageView& v) {
      auto it = outs.find(v.message.channel_id);
      if (it == outs.end()) return true;
      if (!ready && *it->second.t->id != dds::TopicId::kWorldSpec) {
        ready = WaitForReady(p, o);
        if (!ready) {
          unready = true;
          return false;  // stops the scan
        }
      }
      if (!o.fast) pacer.WaitFor(v.message.log_time);
      ++(Publish(it->second, v) ? n : bad);
      return true;
    });
    if (unready) return 1;
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    out << "replayed " << n << " samples in " << secs << " s";
    if (bad) out << " (" << bad << " undecodable, skipped)";
    out << "\n";
    out.flush();
    std::this_thread::sleep_for(std::chrono::duration<double>(o.linger));
    return ScanEnd(st, file);
  });
}

}  // namespace iac::tools
