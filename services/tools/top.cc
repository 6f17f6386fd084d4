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
#include "services/tools/tools.h"

namespace iac::tools {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

// The names of the first label's values (the paper's figures 4 and 8).
std::string ValueName(const std::string& world, int v) {
  static const std::map<std::string, std::vector<std::string>> names = {
      {"toy_room", {"f1", "f2", "f3"}}, {"playground", {"look", "bite", "bash"}}};
  auto it = names.find(world);
  if (it != names.end() && v >= 0 && static_cast<std::size_t>(v) < it->second.size())
    return it->second[static_cast<std::size_t>(v)];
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
    std::uint64_t step = 0, received = 0, published = 0, refused = 0;
    Clock::time_point seen;
  };
  std::map<std::string, Service> services;
};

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
  std::vector<std::pair<double, std::uint32_t>> leaves;
  for (const auto& [region, lp] : v.progress) {
    if (!v.split_parents.count(region)) leaves.emplace_back(lp.progress, region);
  }
  std::sort(leaves.rbegin(), leaves.rend());
  j["top_regions"] = json::array();
  for (std::size_t i = 0; i < leaves.size() && i < o.top; ++i) {
    const auto& lp = v.progress[leaves[i].second];
    j["top_regions"].push_back({{"region", lp.region},
                                {"progress", lp.progress},
                                {"mean_error", lp.mean_error},
                                {"errors", lp.errors},
                                {"step", lp.step}});
  }
  j["label"] = v.label;
  json shares = json::object();
  if (!v.recent.empty()) {
    // Transitions without a label (taken before the world spec came) are
    // left out of the shares.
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
  }
  j["shares"] = shares;
  j["services"] = json::array();
  for (const auto& [name, s] : v.services) {
    const double age = std::chrono::duration<double>(now - s.seen).count();
    j["services"].push_back({{"service", name},
                             {"role", s.role},
                             {"state", s.state},
                             {"step", s.step},
                             {"received", s.received},
                             {"published", s.published},
                             {"refused", s.refused},
                             {"heartbeat_age_s", age},
                             {"healthy", s.state != "failed" && age < 3.0},
                             {"message", s.message}});
  }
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
       "health\n";
  for (const auto& s : j["services"]) {
    char line[256];
    std::snprintf(line, sizeof line, "  %-15s %-13s %-8s %6llu %9llu %9llu %8llu  %s\n",
                  s["service"].get<std::string>().c_str(), s["role"].get<std::string>().c_str(),
                  s["state"].get<std::string>().c_str(),
                  static_cast<unsigned long long>(s["step"].get<std::uint64_t>()),
                  static_cast<unsigned long long>(s["received"].get<std::uint64_t>()),
                  static_cast<unsigned long long>(s["published"].get<std::uint64_t>()),
                  static_cast<unsigned long long>(s["refused"].get<std::uint64_t>()),
                  s["healthy"].get<bool>() ? "ok" : "STALE/FAILED");
    o << line;
  }
  return o.str();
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
  auto spec_t = dds::MakeTopic<iac_msgs_WorldSpec>(p);
  auto trans_t = dds::MakeTopic<iac_msgs_Transition>(p);
  auto split_t = dds::MakeTopic<iac_msgs_RegionSplit>(p);
  auto lp_t = dds::MakeTopic<iac_msgs_LearningProgress>(p);
  auto status_t = dds::MakeTopic<iac_msgs_ServiceStatus>(p);
  auto spec_r = dds::MakeReader(p, spec_t, "");
  auto trans_r = dds::MakeReader(p, trans_t, "");
  auto split_r = dds::MakeReader(p, split_t, "");
  auto lp_r = dds::MakeReader(p, lp_t, "");
  auto status_r = dds::MakeReader(p, status_t, "");
  dds::WaitSet ws(p);
  for (dds_entity_t c : {spec_r.condition(), trans_r.condition(), split_r.condition(),
                         lp_r.condition(), status_r.condition()}) {
    ws.Attach(c, 1);
  }
  View v;
  const auto start = Clock::now();
  auto next_view =
      start + std::chrono::duration_cast<Clock::duration>(
                  std::chrono::duration<double>(o.once ? o.window : std::min(o.period, o.window)));
  for (;;) {
    const auto now = Clock::now();
    if (now >= next_view) {
      const json j = Render(v, o, now, std::chrono::duration<double>(now - start).count());
      if (o.json) {
        out << j.dump() << "\n";
      } else {
        if (!o.once) out << "\033[H\033[2J";
        out << Text(j);
      }
      out.flush();
      if (o.once) return 0;
      next_view = now + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(o.period));
    }
    ws.Wait(std::chrono::duration_cast<std::chrono::nanoseconds>(next_view - now).count());
    const auto t = Clock::now();
    spec_r.TakeAll([&](const iac_msgs_WorldSpec& m, const dds_sample_info_t&) {
      v.world = std::string(dds::View(m.world));
      try {
        Experiment e;
        e.world = v.world;
        v.sim = MakeWorld(e);
        const auto names = v.sim->LabelNames();
        v.label = names.empty() ? "" : names[0];
      } catch (const std::exception&) {
        v.sim.reset();
      }
    });
    trans_r.TakeAll([&](const iac_msgs_Transition& m, const dds_sample_info_t&) {
      int label = -1;
      if (v.sim) {
        const auto sm = dds::Values(m.sm);
        const std::size_t md = v.sim->spec().motor_dim();
        std::vector<int> lab(v.sim->LabelNames().size());
        try {
          if (sm.size() >= md && !lab.empty()) {
            v.sim->Label(sm.subspan(0, md), dds::Values(m.s_next), lab);
            label = lab[0];
          }
        } catch (const std::exception&) {
        }
      }
      v.recent.emplace_back(t, label);
      v.last_step = std::max(v.last_step, m.step);
      v.any_step = true;
    });
    split_r.TakeAll([&](const iac_msgs_RegionSplit& m, const dds_sample_info_t&) {
      v.split_parents.insert(m.region);
    });
    lp_r.TakeAll([&](const iac_msgs_LearningProgress& m, const dds_sample_info_t&) {
      iac_msgs_LearningProgress copy = m;
      copy.run_id = nullptr;
      v.progress[m.region] = copy;
    });
    status_r.TakeAll([&](const iac_msgs_ServiceStatus& m, const dds_sample_info_t&) {
      auto& s = v.services[std::string(dds::View(m.service))];
      s.role = dds::ToString(dds::RoleOf(m));
      s.state = dds::ToString(dds::StateOf(m));
      s.message = dds::View(m.message);
      s.step = m.step;
      s.received = m.received;
      s.published = m.published;
      s.refused = m.refused;
      s.seen = t;
    });
  }
}

}  // namespace iac::tools
