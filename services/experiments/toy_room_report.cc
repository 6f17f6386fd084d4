#include "services/experiments/toy_room_report.h"

#include <cstdio>
#include <map>
#include <sstream>
#include <vector>

#include "services/experiments/format.h"

namespace iac::experiments {

std::vector<std::uint64_t> MseTableTimes(std::uint64_t steps) {
  return TimesUpTo({1000, 3000, 5000, 10000}, steps);
}

namespace {

using Json = nlohmann::ordered_json;
using Sums = std::map<std::string, ToySummary>;  // the tables' rows, by policy name

// generalisation.csv rows of one policy: policy,seed,step,mse.
void GeneralisationRows(std::ostream& o, const PolicyBatch& b, std::uint64_t period) {
  for (const RunRecord& r : b.runs) {
    for (std::size_t i = 0; i < r.mse.size(); ++i) {
      char line[96];
      std::snprintf(line, sizeof line, "%s,%llu,%llu,%.9g\n", b.policy.c_str(),
                    static_cast<unsigned long long>(r.seed),
                    static_cast<unsigned long long>(i * period), r.mse[i]);
      o << line;
    }
  }
}

// zone_shares.csv rows of one policy: policy,seed,window_begin,f1,f2,f3 in
// 250-step windows.
void ZoneShareRows(std::ostream& o, const PolicyBatch& b) {
  for (const RunRecord& r : b.runs) {
    const auto w = analysis::WindowShares(r.zone, 3, 250);
    for (std::size_t i = 0; i < w.size(); ++i) {
      char line[128];
      std::snprintf(line, sizeof line, "%s,%llu,%zu,%.4f,%.4f,%.4f\n", b.policy.c_str(),
                    static_cast<unsigned long long>(r.seed), i * 250, w[i][0], w[i][1], w[i][2]);
      o << line;
    }
  }
}

// runs.csv rows of one policy: the plateaus, final MSE and shift of each run.
void RunRows(std::ostream& o, const PolicyBatch& b, const ToyRoomPlan& plan) {
  const std::uint64_t period = plan.eval_period;
  for (const RunRecord& r : b.runs) {
    const ToyRunMeasures m = MeasureToyRun(r, plan.rules, plan.base.toy_room.unlearnable_share);
    const auto& p = m.plateau;
    const auto& q = m.paper;
    o << b.policy << ',' << r.seed << ',' << (p.found ? std::to_string(p.index * period) : "")
      << ',' << (p.found ? F(p.mse, 6) : "") << ','
      << (q.found ? std::to_string(q.index * period) : "") << ',' << (q.found ? F(q.mse, 6) : "")
      << ',' << F(r.mse.back(), 6) << ',' << m.shift.shift << ',' << m.shift.sustained << ','
      << m.shift.first_focus << ',' << F(m.shift.f1_share, 4) << '\n';
  }
}

// The three per-run CSV files.
void WriteCsvFiles(const ToyRoomData& d, const std::filesystem::path& out) {
  std::ostringstream gen, zones, runs;
  gen << "policy,seed,step,mse\n";
  zones << "policy,seed,window_begin,f1,f2,f3\n";
  runs << "policy,seed,plateau_step,plateau_mse,paper_rule_step,paper_rule_mse,final_mse,shift,"
          "sustained_shift,first_focus,f1_share\n";
  for (const PolicyBatch& b : d.batches) {
    GeneralisationRows(gen, b, d.plan.eval_period);
    ZoneShareRows(zones, b);
    RunRows(runs, b, d.plan);
  }
  WriteText(out / "generalisation.csv", gen.str());
  WriteText(out / "zone_shares.csv", zones.str());
  WriteText(out / "runs.csv", runs.str());
}

Json ResultsJson(const ToyRoomData& d, const std::vector<ToySummary>& sums) {
  Json results;
  results["command"] = "iac-experiment toy-room";
  results["config"] = Json::parse(ToJson(d.plan.base));
  results["runs"] = d.plan.runs;
  results["steps"] = d.plan.steps;
  results["first_seed"] = d.plan.first_seed;
  for (std::size_t i = 0; i < d.batches.size(); ++i) {
    Json j = ToyJson(sums[i], d.plan.rules);
    j["wall_seconds"] = d.batches[i].wall_seconds;
    results["policies"][d.batches[i].policy] = j;
  }
  return results;
}

// The plateau table, beside the paper's numbers.
void PlateauTable(std::ostream& md, const Sums& sums) {
  md << "| policy | plateau t (ours) | MSE at plateau (ours) | plateau found | paper's rule: t | "
        "paper's rule: MSE | final MSE |\n";
  md << "|---|---|---|---|---|---|---|\n";
  for (const auto& [name, s] : sums) {
    md << "| " << name << " | " << MeanStd(s.plateau_t, 4) << " | " << MeanStd(s.plateau_mse, 3)
       << " | " << s.plateau_t.size() << "/" << s.runs << " | " << MeanStd(s.paper_t, 4) << " | "
       << MeanStd(s.paper_mse, 3) << " | " << MeanStd(s.final_mse, 3) << " |\n";
  }
  md << "| paper IAC | 4583 ± 452 | 0.089 ± 0.009 (printed 0.89) | 100 runs | | | |\n";
  md << "| paper RANDOM | 11980 ± 561 | 0.096 ± 0.004 (printed 0.96) | 100 runs | | | |\n\n";
}

void LevelTable(std::ostream& md, const Sums& sums, const ToyRules& rules) {
  md << "Steps to reach an f2 MSE level (mean ± std over the runs that reach it; "
        "reached/runs):\n\n";
  md << "| policy |";
  for (double l : rules.mse_levels) md << " MSE ≤ " << F(l) << " |";
  md << "\n|---|";
  for (std::size_t l = 0; l < rules.mse_levels.size(); ++l) md << "---|";
  md << "\n";
  for (const auto& [name, s] : sums) {
    md << "| " << name << " |";
    for (std::size_t l = 0; l < rules.mse_levels.size(); ++l) {
      md << " " << MeanStd(s.level_t[l], 4) << " (" << s.level_t[l].size() << "/" << s.runs
         << ") |";
    }
    md << "\n";
  }
}

void MseTable(std::ostream& md, const Sums& sums, std::uint64_t steps, std::uint64_t period) {
  const std::vector<std::uint64_t> times = MseTableTimes(steps);
  md << "\nMean f2 MSE at a few times:\n\n| policy |";
  for (std::uint64_t t : times) md << " t=" << t << " |";
  md << "\n|---|";
  for (std::size_t i = 0; i < times.size(); ++i) md << "---|";
  md << "\n";
  for (const auto& [name, s] : sums) {
    md << "| " << name << " |";
    for (std::uint64_t t : times) md << " " << F(MseAt(s, t, period), 3) << " |";
    md << "\n";
  }
}

void ZoneTable(std::ostream& md, const Sums& sums) {
  md << "\nTime share per zone (f1/f2/f3), mean over runs, in 1000-step windows (every other "
        "window shown), and the f3 → f2 shift:\n\n";
  md << "| policy | f1/f2/f3 after step 500 | runs with f3 → f2, f1 avoided | the same, f2 focus ≥ "
        "2 windows | f1/f2/f3 per window 0-1k, 2-3k, 4-5k, ... |\n|---|---|---|---|---|\n";
  for (const auto& [name, s] : sums) {
    md << "| " << name << " | " << Shares3(s.f1, s.f2, s.f3) << " | " << Pct(s.shift) << " | "
       << Pct(s.sustained) << " | " << ZoneSharesText(s) << " |\n";
  }
}

std::string ResultsMd(const ToyRoomData& d, const Sums& sums) {
  const ToyRoomPlan& p = d.plan;
  std::ostringstream md;
  md << "<!-- written by iac-experiment toy-room; do not edit -->\n";
  md << "Runs: " << p.runs << " per policy, seeds " << p.first_seed << "-"
     << p.first_seed + p.runs - 1 << ", " << p.steps << " actions each; f2 test set of "
     << d.test_size << " transitions; generalisation every " << p.eval_period << " actions.\n\n";
  PlateauTable(md, sums);
  LevelTable(md, sums, p.rules);
  MseTable(md, sums, p.steps, p.eval_period);
  ZoneTable(md, sums);
  md << "\nCPU seconds per policy (sum over runs): ";
  for (const auto& [name, s] : sums) md << name << " " << F(s.seconds, 3) << "  ";
  md << "\n";
  return md.str();
}

}  // namespace

Json ToyJson(const ToySummary& s, const ToyRules& rules) {
  Json j;
  j["runs"] = s.runs;
  auto stat = [](const std::vector<double>& v, std::uint32_t n) {
    return Json{{"found", v.size()}, {"of", n}, {"mean", Mean(v)}, {"std", Std(v)}};
  };
  j["plateau"] = {{"time", stat(s.plateau_t, s.runs)}, {"mse", stat(s.plateau_mse, s.runs)}};
  j["plateau_paper_rule"] = {{"time", stat(s.paper_t, s.runs)}, {"mse", stat(s.paper_mse, s.runs)}};
  Json levels = Json::array();
  for (std::size_t l = 0; l < rules.mse_levels.size(); ++l) {
    levels.push_back({{"level", rules.mse_levels[l]}, {"steps", stat(s.level_t[l], s.runs)}});
  }
  j["steps_to_mse"] = levels;
  j["final_mse"] = stat(s.final_mse, s.runs);
  j["shift_share"] = s.shift;
  j["sustained_shift_share"] = s.sustained;
  j["zone_share_after_first_window"] = {s.f1, s.f2, s.f3};
  Json over = Json::array();
  for (const auto& w : s.shares_over_time) over.push_back({w[0], w[1], w[2]});
  j["zone_share_per_1000_steps"] = over;
  j["mean_mse_curve"] = s.mean_curve;
  j["cpu_seconds"] = s.seconds;
  return j;
}

std::string ZoneSharesText(const ToySummary& s, std::size_t every) {
  std::string out;
  for (std::size_t i = 0; i < s.shares_over_time.size(); i += every) {
    const auto& w = s.shares_over_time[i];
    out += (out.empty() ? "" : " ") + Shares3(w[0], w[1], w[2]);
  }
  return out;
}

std::string WriteToyRoomReport(const ToyRoomData& d, const std::vector<ToySummary>& sums,
                               const std::filesystem::path& out) {
  WriteCsvFiles(d, out);
  Sums by_name;
  for (const ToySummary& s : sums) by_name[s.name] = s;
  const std::string md = ResultsMd(d, by_name);
  WriteText(out / "results.md", md);
  WriteText(out / "results.json", ResultsJson(d, sums).dump(2) + "\n");
  return md;
}

}  // namespace iac::experiments
