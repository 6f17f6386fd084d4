#include "services/tools/live.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <ostream>
#include <set>
#include <sstream>
#include <thread>

#include "common/cli/cli.h"
#include "common/dds/pins.h"
#include "common/dds/raw.h"
#include "common/dds/service.h"

namespace iac::tools {

using nlohmann::json;

namespace {

void Err(const std::string& s) { std::fprintf(stderr, "iac-tool: %s\n", s.c_str()); }

void UseDds(const LiveOptions& o) {
  dds::ConfigureCyclone(o.dds_config.empty() ? dds::DefaultDdsConfig() : o.dds_config,
                        !o.dds_config.empty());
}

// The words `key=value` after the first word of a stack tag ("iac-reader
// role=predictor run=stack-1"), when `user_data` starts with `kind`.
std::map<std::string, std::string> TagFields(const std::string& user_data,
                                             const std::string& kind) {
  std::map<std::string, std::string> f;
  if (user_data.rfind(kind + " ", 0) != 0) return f;
  std::istringstream words(user_data.substr(kind.size() + 1));
  for (std::string w; words >> w;) {
    const auto eq = w.find('=');
    if (eq != std::string::npos && eq > 0) f[w.substr(0, eq)] = w.substr(eq + 1);
  }
  return f;
}

json EndpointJson(const dds::Endpoint& e, bool writer) {
  json j = {
      {"guid", e.guid}, {"participant", e.participant.substr(0, 24)}, {"user_data", e.user_data}};
  if (writer) {
    if (const auto tag = dds::ParseWriterTag(e.user_data)) {
      j["role"] = tag->role;
      j["name"] = tag->name;
      j["run"] = tag->run;
    }
  } else {
    for (const auto& [k, v] : TagFields(e.user_data, "iac-reader")) {
      if (k == "role" || k == "run") j[k] = v;
    }
  }
  return j;
}

std::string Plural(std::size_t n, const char* word) {
  return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

// "predictor (predictor) run stack-1", "predictor run stack-1", or "untagged".
std::string Who(const json& e) {
  if (!e.contains("role"))
    return e["user_data"].get<std::string>().empty()
               ? "untagged"
               : "tag '" + e["user_data"].get<std::string>() + "'";
  std::string s = e.contains("name")
                      ? e["name"].get<std::string>() + " (" + e["role"].get<std::string>() + ")"
                      : e["role"].get<std::string>();
  return s + " run " + e.value("run", std::string("?"));
}

}  // namespace

json Listing(const std::vector<dds::Endpoint>& writers, const std::vector<dds::Endpoint>& readers) {
  std::map<std::string, json> by;
  std::map<std::string, std::set<std::string>> types;
  auto add = [&](const dds::Endpoint& e, bool writer) {
    json& t = by[e.topic];
    if (t.is_null())
      t = {{"topic", e.topic}, {"writers", json::array()}, {"readers", json::array()}};
    t[writer ? "writers" : "readers"].push_back(EndpointJson(e, writer));
    types[e.topic].insert(e.type);
  };
  for (const dds::Endpoint& e : writers) add(e, true);
  for (const dds::Endpoint& e : readers) add(e, false);
  json topics = json::array();
  for (auto& [name, t] : by) {
    t["types"] = types[name];
    for (const char* k : {"writers", "readers"}) {
      std::sort(t[k].begin(), t[k].end(),
                [](const json& a, const json& b) { return a["guid"] < b["guid"]; });
    }
    topics.push_back(std::move(t));
  }
  return {{"topics", std::move(topics)}};
}

std::string FormatListing(const json& listing) {
  std::ostringstream o;
  for (const json& t : listing["topics"]) {
    std::string types;
    for (const json& ty : t["types"]) types += (types.empty() ? "" : ", ") + ty.get<std::string>();
    o << t["topic"].get<std::string>() << "  [" << types << "]  "
      << Plural(t["writers"].size(), "writer") << ", " << Plural(t["readers"].size(), "reader")
      << "\n";
    for (const char* k : {"writers", "readers"}) {
      for (const json& e : t[k]) {
        o << "  " << (k[0] == 'w' ? "writer" : "reader") << "  " << Who(e) << "  participant "
          << e["participant"].get<std::string>() << "  guid " << e["guid"].get<std::string>()
          << "\n";
      }
    }
  }
  return o.str();
}

int List(const ListOptions& o, std::ostream& out) {
  UseDds(o.live);
  dds::Participant p(static_cast<dds_domainid_t>(o.live.domain));
  dds::Discovery d(p);
  std::this_thread::sleep_for(std::chrono::duration<double>(o.window));
  const json listing = Listing(d.Writers(), d.Readers());
  if (listing["topics"].empty()) {
    Err("error: no writer or reader seen on domain " + std::to_string(o.live.domain) + " in " +
        std::to_string(o.window) +
        " s (is the stack up on this domain, with the same --dds-config?)");
    return cli::kFailure;
  }
  out << (o.json ? listing.dump() + "\n" : FormatListing(listing));
  return cli::kOk;
}

RateStats Rate(std::vector<std::int64_t> t) {
  RateStats r;
  r.samples = t.size();
  if (t.empty()) return r;
  std::sort(t.begin(), t.end());
  r.first_ns = t.front();
  r.last_ns = t.back();
  if (t.size() < 2) return r;
  const double n = static_cast<double>(t.size() - 1);
  r.mean_s = static_cast<double>(t.back() - t.front()) / 1e9 / n;
  r.min_s = INFINITY;
  double ss = 0;
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double d = static_cast<double>(t[i] - t[i - 1]) / 1e9;
    r.min_s = std::min(r.min_s, d);
    r.max_s = std::max(r.max_s, d);
    ss += (d - r.mean_s) * (d - r.mean_s);
  }
  r.std_s = std::sqrt(ss / n);
  r.rate_hz = r.mean_s > 0 ? 1 / r.mean_s : 0;
  return r;
}

namespace {

json RateJson(const std::string& topic, const RateStats& r, std::uint32_t writers) {
  return {{"topic", topic},     {"samples", r.samples},   {"rate_hz", r.rate_hz},
          {"mean_s", r.mean_s}, {"min_s", r.min_s},       {"max_s", r.max_s},
          {"std_s", r.std_s},   {"first_ns", r.first_ns}, {"last_ns", r.last_ns},
          {"writers", writers}};
}

std::string RateText(const std::string& topic, const RateStats& r, std::uint32_t writers) {
  char line[320];
  std::snprintf(line, sizeof line,
                "%s: average rate %.3f Hz over %llu samples (%s)\n"
                "  period: mean %.6f s  min %.6f s  max %.6f s  std dev %.6f s\n",
                topic.c_str(), r.rate_hz, static_cast<unsigned long long>(r.samples),
                Plural(writers, "writer").c_str(), r.mean_s, r.min_s, r.max_s, r.std_s);
  return line;
}

// Waits up to `wait` seconds for a writer to match `r`.
bool AWriterMatches(const dds::ReaderBase& r, double wait) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait);
  while (r.matched() == 0) {
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

// The source timestamps of the samples `r` takes in `window` seconds.
std::vector<std::int64_t> Listen(dds::RawReader& r, dds::WaitSet& ws, double window) {
  std::vector<std::int64_t> t;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(window);
  for (auto now = std::chrono::steady_clock::now(); now < end;
       now = std::chrono::steady_clock::now()) {
    ws.Wait(std::chrono::duration_cast<std::chrono::nanoseconds>(end - now).count());
    r.TakeAll([&](std::span<const std::uint8_t>, const dds_sample_info_t& info) {
      t.push_back(info.source_timestamp);
    });
  }
  return t;
}

}  // namespace

int Hz(const HzOptions& o, std::ostream& out) {
  const dds::RawTopic* t = dds::FindStackTopic(o.topic);
  if (!t) {
    std::string names;
    for (const auto& x : dds::StackRawTopics()) names += " " + x.name;
    Err("error: unknown topic '" + o.topic + "' (topics:" + names + ")");
    return cli::kUsage;
  }
  if (o.count == 0 || !(o.window > 0)) {
    Err("error: --count must be at least 1 and --window positive");
    return cli::kUsage;
  }
  UseDds(o.live);
  dds::Participant p(static_cast<dds_domainid_t>(o.live.domain));
  dds::RawTopicEntity te(p, *t, dds::TopicQos(*t->id));
  // Best effort and volatile: it never holds a writer back, and gets no history.
  dds::Qos q = dds::TopicQos(*t->id);
  q.BestEffort().Volatile().KeepAll();
  dds::RawReader reader(p, te, q);
  if (!AWriterMatches(reader, o.wait)) {
    Err("error: no writer of " + o.topic + " seen on domain " + std::to_string(o.live.domain) +
        " within " + std::to_string(o.wait) + " s (is the stack up on this domain?)");
    return cli::kFailure;
  }
  dds::WaitSet ws(p);
  ws.Attach(reader.condition(), 1);
  std::uint64_t total = 0;
  for (std::uint64_t k = 0; k < o.count; ++k) {
    const RateStats r = Rate(Listen(reader, ws, o.window));
    total += r.samples;
    out << (o.json ? RateJson(o.topic, r, reader.matched()).dump() + "\n"
                   : RateText(o.topic, r, reader.matched()));
    out.flush();
  }
  if (total == 0) {
    Err("error: a writer of " + o.topic + " is matched but published nothing in " +
        std::to_string(o.window * static_cast<double>(o.count)) + " s");
    return cli::kFailure;
  }
  return cli::kOk;
}

}  // namespace iac::tools
