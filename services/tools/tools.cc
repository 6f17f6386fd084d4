#include "services/tools/tools.h"

#include <fnmatch.h>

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

#include "common/config/config.h"
#include "common/dds/convert.h"
#include "common/dds/raw.h"
#include "common/dds/service.h"
#include "common/mcap/reader.h"
#include "common/runner/runner.h"

namespace iac::tools {

using nlohmann::json;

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

int Info(const std::string& file, bool as_json, std::ostream& out) {
  return WithReader(file, [&](mcap::McapReader& r) {
    const mcap::FileInfo fi = r.Info();
    std::optional<mcap::KeyValueMap> rec;
    for (const mcap::Metadata& m : fi.metadata) {
      if (m.name == "iac.recorder") rec = m.metadata;
    }
    if (as_json) {
      json j;
      j["file"] = file;
      j["bytes"] = fi.file_size;
      j["from_summary"] = fi.from_summary;
      j["complete"] = fi.from_summary || fi.scan.complete();
      if (!fi.from_summary) j["scan"] = fi.scan.ToString();
      j["messages"] = fi.statistics.message_count;
      j["start_ns"] = fi.statistics.message_start_time;
      j["end_ns"] = fi.statistics.message_end_time;
      j["duration_s"] = fi.statistics.message_count
                            ? static_cast<double>(fi.statistics.message_end_time -
                                                  fi.statistics.message_start_time) /
                                  1e9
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
      out << j.dump(2) << "\n";
      return 0;
    }
    out << mcap::FormatInfo(fi);
    if (rec) {
      out << "missed samples: " << (rec->count("missed_samples") ? rec->at("missed_samples") : "?")
          << " (sequence gaps " << (rec->count("sequence_gaps") ? rec->at("sequence_gaps") : "?")
          << ", queue full " << (rec->count("queue_dropped") ? rec->at("queue_dropped") : "?")
          << ", lost in DDS " << (rec->count("dds_lost") ? rec->at("dds_lost") : "?") << ")\n";
    } else {
      out << "missed samples: unknown (no iac.recorder metadata: the recorder did not close this "
             "file)\n";
    }
    return 0;
  });
}

// ---- cat

int Cat(const std::string& file, const Filter& f, std::uint64_t limit, std::ostream& out) {
  return WithReader(file, [&](mcap::McapReader& r) {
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

int Export(const std::string& file, const Filter& f, const std::string& format,
           const std::string& dir, std::ostream& out) {
  if (format != "csv" && format != "jsonl") {
    Err("error: --format must be csv or jsonl, got '" + format + "'");
    return 2;
  }
  return WithReader(file, [&](mcap::McapReader& r) {
    std::filesystem::create_directories(dir);
    // CSV: the columns of every sample of a topic (a first pass), then rows.
    std::map<std::string, std::vector<std::string>> columns;
    std::map<std::string, std::set<std::string>> seen;
    if (format == "csv") {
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
    }
    std::map<std::string, std::unique_ptr<std::ofstream>> files;
    std::map<std::string, std::uint64_t> rows;
    const mcap::ScanStatus st = r.ForEachMessage([&](const mcap::MessageView& v) {
      const std::string& topic = v.channel->topic;
      if (!f.Keeps(topic)) return true;
      auto& fp = files[topic];
      if (!fp) {
        const auto path = std::filesystem::path(dir) / (FileStem(topic) + "." + format);
        fp = std::make_unique<std::ofstream>(path);
        if (!*fp) throw mcap::McapError("cannot write " + path.string());
        if (format == "csv") {
          *fp << "log_time,publish_time,sequence";
          for (const std::string& c : columns[topic]) *fp << "," << c;
          *fp << "\n";
        }
      }
      const json j = MessageJson(v);
      if (format == "jsonl") {
        *fp << Dump(j) << "\n";
      } else {
        std::vector<std::pair<std::string, json>> cells;
        Flatten(j["sample"], "", cells);
        std::map<std::string, json> by(cells.begin(), cells.end());
        *fp << v.message.log_time << "," << v.message.publish_time << "," << v.message.sequence;
        for (const std::string& c : columns[topic]) {
          auto it = by.find(c);
          *fp << "," << (it == by.end() ? std::string() : CsvCell(it->second));
        }
        *fp << "\n";
      }
      ++rows[topic];
      return true;
    });
    for (const auto& [topic, n] : rows) {
      out << (std::filesystem::path(dir) / (FileStem(topic) + "." + format)).string() << "  " << n
          << " rows\n";
    }
    return ScanEnd(st, file);
  });
}

// ---- export --runner-layout

int ExportRunnerLayout(const std::string& file, const std::string& dir, std::ostream& out) {
  return WithReader(file, [&](mcap::McapReader& r) -> int {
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
    std::optional<WorldSpec> spec;
    std::string world_name;
    struct Step {
      std::vector<float> sm, s_next;
      bool have_transition = false, have_error = false;
      std::optional<bool> greedy;
      RegionId region = 0;
      double error = 0, progress = 0;
    };
    std::map<std::uint64_t, Step> steps;
    std::vector<SplitEvent> splits;
    std::uint64_t undecodable = 0;
    const mcap::ScanStatus st = r.ForEachMessage([&](const mcap::MessageView& v) {
      const dds::RawTopic* t = dds::FindStackTopic(v.channel->topic);
      if (!t) return true;
      try {
        dds::DecodedSample s(t->desc, v.message.data);
        switch (*t->id) {
          case dds::TopicId::kWorldSpec:
            if (!spec) {
              spec = dds::ToWorldSpec(s.as<iac_msgs_WorldSpec>());
              world_name = std::string(dds::View(s.as<iac_msgs_WorldSpec>().world));
            }
            break;
          case dds::TopicId::kTransition: {
            const auto& m = s.as<iac_msgs_Transition>();
            Step& x = steps[m.step];
            if (!x.have_transition) {
              x.have_transition = true;
              x.sm.assign(dds::Values(m.sm).begin(), dds::Values(m.sm).end());
              x.s_next.assign(dds::Values(m.s_next).begin(), dds::Values(m.s_next).end());
            }
            break;
          }
          case dds::TopicId::kMotorCommand: {
            const auto& m = s.as<iac_msgs_MotorCommand>();
            Step& x = steps[m.step];
            if (!x.greedy) x.greedy = m.greedy;
            break;
          }
          case dds::TopicId::kPredictionError: {
            const auto& m = s.as<iac_msgs_PredictionError>();
            Step& x = steps[m.step];
            if (!x.have_error) {
              x.have_error = true;
              x.region = m.region;
              x.error = m.error;
              x.progress = m.progress;
            }
            break;
          }
          case dds::TopicId::kRegionSplit:
            splits.push_back(dds::ToSplitEvent(s.as<iac_msgs_RegionSplit>()));
            break;
          default:
            break;
        }
      } catch (const std::exception&) {
        ++undecodable;
      }
      return true;
    });
    const int scan_code = ScanEnd(st, file);
    if (!spec) {
      Err("error: " + file + " has no iac/world_spec sample: the trace needs the world's channels");
      return 1;
    }
    std::unique_ptr<World> world;
    try {
      Experiment e = config.value_or(Experiment{});
      if (!config) e.world = ParseWorldKind(world_name);
      if (e.world == ParseWorldKind(world_name)) world = MakeWorld(e);
    } catch (const std::exception&) {
    }
    const std::vector<std::string> labels =
        world ? world->LabelNames() : std::vector<std::string>{};
    if (!world) Err("warning: world '" + world_name + "' is not simulated here: no label columns");
    std::stable_sort(splits.begin(), splits.end(),
                     [](const SplitEvent& a, const SplitEvent& b) { return a.step < b.step; });
    std::uint64_t written = 0, incomplete = 0;
    {
      CsvTraceWriter w(dir, *spec, labels);
      std::vector<int> lab(labels.size());
      std::size_t next_split = 0;
      const std::size_t md = spec->motor_dim();
      for (const auto& [step, x] : steps) {
        if (!x.have_transition || !x.have_error || x.sm.size() != spec->sm_dim()) {
          ++incomplete;
          continue;
        }
        const std::span<const float> sm(x.sm);
        const std::span<const float> m = sm.subspan(0, md), s = sm.subspan(md);
        if (world) {
          try {
            world->Label(m, x.s_next, lab);
          } catch (const std::exception&) {
            std::fill(lab.begin(), lab.end(), -1);
          }
        }
        w.OnStep(StepRow{.step = step,
                         .m = m,
                         .s = s,
                         .s_next = x.s_next,
                         .region = x.region,
                         .error = x.error,
                         .progress = x.progress,
                         .greedy = x.greedy.value_or(true),
                         .labels = lab});
        ++written;
        while (next_split < splits.size() && splits[next_split].step <= step)
          w.OnSplit(splits[next_split++]);
      }
      while (next_split < splits.size()) w.OnSplit(splits[next_split++]);
    }
    out << dir << "/trace.csv  " << written << " steps";
    if (incomplete)
      out << " (" << incomplete << " steps left out: their transition or error is missing)";
    out << "\n" << dir << "/splits.csv  " << splits.size() << " splits\n";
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

int Replay(const std::string& file, const ReplayOptions& o, std::ostream& out) {
  if (!o.fast && !(o.rate > 0)) {
    Err("error: --rate must be positive");
    return 2;
  }
  return WithReader(file, [&](mcap::McapReader& r) -> int {
    UseDds(o.live);
    dds::Participant p(static_cast<dds_domainid_t>(o.live.domain));
    struct Out {
      const dds::RawTopic* t;
      std::unique_ptr<dds::RawTopicEntity> topic;
      std::unique_ptr<dds::RawWriter> writer;
    };
    std::map<std::uint16_t, Out> outs;  // by channel id
    for (const auto& [id, ch] : r.channels()) {
      const dds::RawTopic* t = dds::FindStackTopic(ch.topic);
      if (!t || !o.filter.Keeps(ch.topic)) continue;
      Out x{t, std::make_unique<dds::RawTopicEntity>(p, *t, dds::TopicQos(*t->id)), nullptr};
      x.writer = std::make_unique<dds::RawWriter>(p, *x.topic, dds::TopicQos(*t->id));
      outs.emplace(id, std::move(x));
    }
    if (outs.empty()) {
      Err("error: no topic of " + file + " to replay (after the filters)");
      return 1;
    }
    // Wait until the readers of the named roles have matched every writer.
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait_timeout);
    for (auto& [id, x] : outs) {
      std::vector<std::string> tags;
      for (std::string_view role : dds::Info(*x.t->id).readers) {
        if (std::find(o.wait_for.begin(), o.wait_for.end(), role) != o.wait_for.end()) {
          tags.push_back(dds::ReaderTag(role, o.run_id));
        }
      }
      for (;;) {
        const auto have = x.writer->MatchedReaderUserData();
        bool all = true;
        for (const std::string& tag : tags)
          all = all && std::find(have.begin(), have.end(), tag) != have.end();
        if (all) break;
        if (std::chrono::steady_clock::now() > deadline) {
          Err("error: the readers of " + x.t->name +
              " (roles of --wait-for) did not match within " + std::to_string(o.wait_timeout) +
              " s");
          return 1;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    const auto w0 = std::chrono::steady_clock::now();
    std::optional<mcap::Timestamp> t0;
    std::uint64_t n = 0, bad = 0;
    const mcap::ScanStatus st = r.ForEachMessage([&](const mcap::MessageView& v) {
      auto it = outs.find(v.message.channel_id);
      if (it == outs.end()) return true;
      if (!o.fast) {
        if (!t0) t0 = v.message.log_time;
        const double dt =
            static_cast<double>(v.message.log_time - std::min(*t0, v.message.log_time)) / 1e9 /
            o.rate;
        std::this_thread::sleep_until(
            w0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                     std::chrono::duration<double>(dt)));
      }
      try {
        dds::DecodedSample s(it->second.t->desc, v.message.data);
        it->second.writer->Write(s.get());
        ++n;
        // Every service needs the world spec before anything else: it is in
        // their readers (acknowledged) before the next sample goes out.
        if (*it->second.t->id == dds::TopicId::kWorldSpec &&
            !it->second.writer->WaitForAcks(DDS_SECS(10))) {
          Err("warning: the world spec was not acknowledged by every reader within 10 s");
        }
      } catch (const dds::CdrError&) {
        ++bad;
      }
      return true;
    });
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
