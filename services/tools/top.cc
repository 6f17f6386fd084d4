// iac-tool top: a live view of the running stack from its topics.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <deque>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "common/config/config.h"
#include "common/dds/convert.h"
#include "common/dds/raw.h"
#include "common/dds/service.h"
#include "services/tools/runner_layout.h"
#include "services/tools/tools.h"

namespace iac::tools {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

// The name of value `v` of the first label (LabelValueNames), else the number.
std::string ValueName(const std::string& world, int v) {
  const std::vector<std::string> names = LabelValueNames(world);
  if (v >= 0 && static_cast<std::size_t>(v) < names.size())
    return names[static_cast<std::size_t>(v)];
  return std::to_string(v);
}

struct View {
  std::string world;
  std::unique_ptr<World> sim;  // for the labels
  std::string label;
  std::deque<std::pair<Clock::time_point, int>> recent;  // transitions in the window: label value
  std::uint64_t last_step = 0;
  bool any_step = false;
  std::set<std::uint32_t> split_parents;
  std::map<std::uint32_t, iac_msgs_LearningProgress>
      progress;  // latest per region (strings not kept)
  struct Service {
    std::string role, state, message;
    std::uint64_t step = 0, received = 0, published = 0, refused = 0, foreign = 0;
    Clock::time_point seen;
  };
  std::map<std::string, Service> services;

  // The world, and the simulator that labels its transitions (none for a
  // world the tools do not simulate).
  void OnWorldSpec(const iac_msgs_WorldSpec& m) {
    world = std::string(dds::View(m.world));
    try {
      Experiment e;
      e.world = ParseWorldKind(world);
      sim = MakeWorld(e);
      const auto names = sim->LabelNames();
      label = names.empty() ? "" : names[0];
    } catch (const std::exception&) {
      sim.reset();
    }
  }

  // A transition seen at `t`, with its first label (-1 without one).
  void OnTransition(const iac_msgs_Transition& m, Clock::time_point t) {
    int l = -1;
    if (sim) {
      const auto sm = dds::Values(m.sm);
      const std::size_t md = sim->spec().motor_dim();
      std::vector<int> lab(sim->LabelNames().size());
      try {
        if (sm.size() >= md && !lab.empty()) {
          sim->Label(sm.subspan(0, md), dds::Values(m.s_next), lab);
          l = lab[0];
        }
      } catch (const std::exception&) {
      }
    }
    recent.emplace_back(t, l);
    last_step = std::max(last_step, m.step);
    any_step = true;
  }

  void OnProgress(const iac_msgs_LearningProgress& m) {
    iac_msgs_LearningProgress copy = m;
    copy.run_id = nullptr;
    progress[m.region] = copy;
  }

  // A heartbeat seen at `t`.
  void OnStatus(const iac_msgs_ServiceStatus& m, Clock::time_point t) {
    auto& s = services[std::string(dds::View(m.service))];
    s.role = dds::ToString(dds::RoleOf(m));
    s.state = dds::ToString(dds::StateOf(m));
    s.message = dds::View(m.message);
    s.step = m.step;
    s.received = m.received;
    s.published = m.published;
    s.refused = m.refused;
    s.foreign = m.foreign;
    s.seen = t;
  }
};

// Readers (that no writer waits for) of the topics a view is made of.
class TopReaders {
 public:
  explicit TopReaders(const dds::Participant& p)
      : spec_t_(dds::MakeTopic<iac_msgs_WorldSpec>(p)),
        trans_t_(dds::MakeTopic<iac_msgs_Transition>(p)),
        split_t_(dds::MakeTopic<iac_msgs_RegionSplit>(p)),
        lp_t_(dds::MakeTopic<iac_msgs_LearningProgress>(p)),
        status_t_(dds::MakeTopic<iac_msgs_ServiceStatus>(p)),
        spec_r_(dds::MakeReader(p, spec_t_, "")),
        trans_r_(dds::MakeReader(p, trans_t_, "")),
        split_r_(dds::MakeReader(p, split_t_, "")),
        lp_r_(dds::MakeReader(p, lp_t_, "")),
        status_r_(dds::MakeReader(p, status_t_, "")),
        ws_(p) {
    for (dds_entity_t c : {spec_r_.condition(), trans_r_.condition(), split_r_.condition(),
                           lp_r_.condition(), status_r_.condition()}) {
      ws_.Attach(c, 1);
    }
  }

  // Waits until a sample arrives or `until`, then takes every sample held
  // into `v`, stamped with the time they were taken.
  void WaitAndTake(Clock::time_point until, View& v) {
    const auto left = std::max(Clock::duration::zero(), until - Clock::now());
    ws_.Wait(std::chrono::duration_cast<std::chrono::nanoseconds>(left).count());
    const auto t = Clock::now();
    spec_r_.TakeAll(
        [&](const iac_msgs_WorldSpec& m, const dds_sample_info_t&) { v.OnWorldSpec(m); });
    trans_r_.TakeAll(
        [&](const iac_msgs_Transition& m, const dds_sample_info_t&) { v.OnTransition(m, t); });
    split_r_.TakeAll([&](const iac_msgs_RegionSplit& m, const dds_sample_info_t&) {
      v.split_parents.insert(m.region);
    });
    lp_r_.TakeAll(
        [&](const iac_msgs_LearningProgress& m, const dds_sample_info_t&) { v.OnProgress(m); });
    status_r_.TakeAll(
        [&](const iac_msgs_ServiceStatus& m, const dds_sample_info_t&) { v.OnStatus(m, t); });
  }

 private:
  dds::Topic<iac_msgs_WorldSpec> spec_t_;
  dds::Topic<iac_msgs_Transition> trans_t_;
  dds::Topic<iac_msgs_RegionSplit> split_t_;
  dds::Topic<iac_msgs_LearningProgress> lp_t_;
  dds::Topic<iac_msgs_ServiceStatus> status_t_;
  dds::Reader<iac_msgs_WorldSpec> spec_r_;
  dds::Reader<iac_msgs_Transition> trans_r_;
  dds::Reader<iac_msgs_RegionSplit> split_r_;
  dds::Reader<iac_msgs_LearningProgress> lp_r_;
  dds::Reader<iac_msgs_ServiceStatus> status_r_;
  dds::WaitSet ws_;
};

// The leaves with the highest latest learning progress, `top` of them.
json TopRegions(const View& v, std::size_t top) {
  std::vector<std::pair<double, std::uint32_t>> leaves;
  for (const auto& [region, lp] : v.progress) {
    if (!v.split_parents.count(region)) leaves.emplace_back(lp.progress, region);
  }
  std::sort(leaves.rbegin(), leaves.rend());
  json out = json::array();
  for (std::size_t i = 0; i < leaves.size() && i < top; ++i) {
    const auto& lp = v.progress.at(leaves[i].second);
    out.push_back({{"region", lp.region},
                   {"progress", lp.progress},
                   {"mean_error", lp.mean_error},
                   {"errors", lp.errors},
                   {"step", lp.step}});
  }
  return out;
}

// The share of each value of the first label among the window's labelled
// transitions (those taken before the world spec came have none).
json Shares(const View& v) {
  json shares = json::object();
  std::map<int, std::size_t> c;
  std::size_t labelled = 0;
  for (const auto& [_, l] : v.recent) {
    if (l < 0) continue;
    ++c[l];
    ++labelled;
  }
  for (const auto& [l, n] : c) {
    shares[ValueName(v.world, l)] = static_cast<double>(n) / static_cast<double>(labelled);
  }
  return shares;
}

// Each service's latest heartbeat; healthy unless failed or over 3 s old.
json Services(const View& v, Clock::time_point now) {
  json out = json::array();
  for (const auto& [name, s] : v.services) {
    const double age = std::chrono::duration<double>(now - s.seen).count();
    out.push_back({{"service", name},
                   {"role", s.role},
                   {"state", s.state},
                   {"step", s.step},
                   {"received", s.received},
                   {"published", s.published},
                   {"refused", s.refused},
                   {"foreign", s.foreign},
                   {"heartbeat_age_s", age},
                   {"healthy", s.state != "failed" && age < 3.0},
                   {"message", s.message}});
  }
  return out;
}

// The view at `now`, `covered` seconds after the first: transitions older
// than the window are dropped from `v` first.
json Render(View& v, const TopOptions& o, Clock::time_point now, double covered) {
  while (!v.recent.empty() &&
         now - v.recent.front().first > std::chrono::duration<double>(o.window)) {
    v.recent.pop_front();
  }
  json j;
  j["world"] = v.world;
  j["last_step"] = v.any_step ? json(v.last_step) : json(nullptr);
  const double span = std::min(o.window, std::max(covered, 1e-3));
  j["steps_per_second"] = static_cast<double>(v.recent.size()) / span;
  j["regions"] = v.split_parents.size() + 1;
  j["top_regions"] = TopRegions(v, o.top);
  j["label"] = v.label;
  j["shares"] = Shares(v);
  j["services"] = Services(v, now);
  return j;
}

std::string Text(const json& j) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(1);
  o << "iac-tool top   world " << j["world"].get<std::string>() << "   step "
    << (j["last_step"].is_null() ? std::string("-")
                                 : std::to_string(j["last_step"].get<std::uint64_t>()))
    << "   " << j["steps_per_second"].get<double>() << " steps/s   "
    << j["regions"].get<std::size_t>() << " regions\n\n";
  o << "time share per "
    << (j["label"].get<std::string>().empty() ? "label" : j["label"].get<std::string>()) << ":";
  for (const auto& [k, v] : j["shares"].items())
    o << "  " << k << " " << 100.0 * v.get<double>() << "%";
  o << "\n\nregions with the highest learning progress\n  region   progress     mean error  "
       "errors\n";
  for (const auto& r : j["top_regions"]) {
    char line[128];
    std::snprintf(line, sizeof line, "  %6u  %10.6f  %12.6f  %6llu\n", r["region"].get<unsigned>(),
                  r["progress"].get<double>(), r["mean_error"].get<double>(),
                  static_cast<unsigned long long>(r["errors"].get<std::uint64_t>()));
    o << line;
  }
  o << "\nservices\n  name            role          state     step      recv      sent  refused  "
       "foreign  health\n";
  for (const auto& s : j["services"]) {
    char line[256];
    std::snprintf(line, sizeof line, "  %-15s %-13s %-8s %6llu %9llu %9llu %8llu %8llu  %s\n",
                  s["service"].get<std::string>().c_str(), s["role"].get<std::string>().c_str(),
                  s["state"].get<std::string>().c_str(),
                  static_cast<unsigned long long>(s["step"].get<std::uint64_t>()),
                  static_cast<unsigned long long>(s["received"].get<std::uint64_t>()),
                  static_cast<unsigned long long>(s["published"].get<std::uint64_t>()),
                  static_cast<unsigned long long>(s["refused"].get<std::uint64_t>()),
                  static_cast<unsigned long long>(s["foreign"].get<std::uint64_t>()),
                  s["healthy"].get<bool>() ? "ok" : "STALE/FAILED");
    o << line;
  }
  return o.str();
}

}  // namespace

namespace {

Clock::duration Seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

// Prints one view: a JSON line, or the text (on a cleared terminal unless `once`).
void Show(const json& j, const TopOptions& o, std::ostream& out) {
  if (o.json) {
    out << j.dump() << "\n";
  } else {
    if (!o.once) out << "\033[H\033[2J";
    out << Text(j);
  }
  out.flush();
}

}  // namespace

int Top(const TopOptions& o, std::ostream& out) {
  if (!(o.window > 0) || !(o.period > 0)) {
    std::fprintf(stderr, "iac-tool: error: --window and --period must be positive\n");
    return 2;
  }
  dds::ConfigureCyclone(o.live.dds_config.empty() ? dds::DefaultDdsConfig() : o.live.dds_config,
                        !o.live.dds_config.empty());
  dds::Participant p(static_cast<dds_domainid_t>(o.live.domain));
  TopReaders readers(p);
  View v;
  const auto start = Clock::now();
  auto next_view = start + Seconds(o.once ? o.window : std::min(o.period, o.window));
  for (;;) {
    const auto now = Clock::now();
    if (now >= next_view) {
      Show(Render(v, o, now, std::chrono::duration<double>(now - start).count()), o, out);
      if (o.once) return 0;
      next_view = now + Seconds(o.period);
    }
    readers.WaitAndTake(next_view, v);
  }
}

}  // namespace iac::tools
