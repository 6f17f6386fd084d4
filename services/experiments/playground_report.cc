#include "services/experiments/playground_report.h"

#include <cstdio>
#include <sstream>

#include "services/experiments/format.h"

namespace iac::experiments {
namespace {

using Json = nlohmann::ordered_json;

const char* kPaperTable1[] = {"9.67",  "34 %", "53 %", "93 %", "57 %",
                              "100 %", "78 %", "92 %", "77 %"};

// The typical run's peaks.csv and table1.json.
void WriteTypical(const RunRecord& tr, const std::filesystem::path& dir) {
  const auto tp = analysis::DetectPeaks(analysis::MakeCurves(tr.kind, tr.gaze, tr.bite, tr.bash));
  WritePeaks(dir / "peaks.csv", tp);
  WriteText(dir / "table1.json", Table1Json(analysis::MeasureTable1(tp)).dump(2) + "\n");
}

// runs.csv rows of one batch: Table 1's measures, structure and regions.
void RunRows(std::ostream& o, const PlaySummary& s, const std::vector<RunRecord>& rs) {
  for (std::size_t i = 0; i < rs.size(); ++i) {
    o << s.name << ',' << rs[i].seed << ',' << s.per_run[i].peaks;
    for (int f : analysis::Table1Flags(s.per_run[i])) o << ',' << f;
    o << ',' << s.per_run[i].Structure() << ',' << rs[i].regions << '\n';
  }
}

void WriteRunsCsv(const PlaygroundData& d, const std::filesystem::path& file) {
  std::ostringstream o;
  o << "policy,seed,peaks,complete,near_complete,nonaff_bite_first,nonaff_bash_first,"
       "success_bite,success_bash,bite_before_bash,success_bite_first,structure,regions\n";
  RunRows(o, d.iac_summary, d.iac);
  RunRows(o, d.random_summary, d.random);
  WriteText(file, o.str());
}

// Table 1, ours (IAC and RANDOM) beside the paper's.
void Table1Md(std::ostream& md, const PlaySummary& s, const PlaySummary& r) {
  md << "| measure | paper (200 runs) | IAC (ours) | RANDOM (ours) |\n|---|---|---|---|\n";
  const auto names = analysis::Table1Names();
  md << "| " << names[0] << " | " << kPaperTable1[0] << " | " << MeanStd(s.peaks, 3) << " | "
     << MeanStd(r.peaks, 3) << " |\n";
  for (std::size_t i = 0; i < 8; ++i) {
    md << "| " << names[i + 1] << " | " << kPaperTable1[i + 1] << " | " << Pct(s.flags[i]) << " | "
       << Pct(r.flags[i]) << " |\n";
  }
  md << "| structure: (3) and (6) and (7) | | " << Pct(s.structure) << " | " << Pct(r.structure)
     << " |\n\n";
}

// The action kinds over time, the runs' curve maxima and the regions.
void CurvesMd(std::ostream& md, const PlaySummary& s, const std::vector<double>& regions) {
  md << "Action kinds (look/bite/bash), mean share per 1500-step window, IAC: ";
  for (const auto& w : s.kind_over_time) md << Shares3(w[0], w[1], w[2]) << ' ';
  char mx[256];
  std::snprintf(mx, sizeof mx,
                "\n\nHighest value of each run's curve, mean over runs (IAC): bite %.2f, gaze at "
                "the bitable object %.2f, successful bite %.3f, successful bash %.3f (peak "
                "heights: 0.6, 0.3, 0.15, 0.15)",
                s.max_bite, s.max_gaze_bitable, s.max_bite_success, s.max_bash_success);
  md << mx;
  md << "\n\nRegions at the end (IAC): " << MeanStd(regions, 4) << "\n\n";
}

std::string ResultsMd(const PlaygroundData& d, const std::string& timing) {
  const PlaygroundPlan& p = d.plan;
  std::ostringstream md;
  md << "<!-- written by iac-experiment playground; do not edit -->\n";
  md << "Runs: " << p.runs << ", seeds " << p.first_seed << "-" << p.first_seed + p.runs - 1 << ", "
     << p.steps << " actions each. Typical run (Fig. 8): seed " << d.typical_seed << ".\n\n";
  Table1Md(md, d.iac_summary, d.random_summary);
  CurvesMd(md, d.iac_summary, Regions(d.iac));
  std::size_t splits = 0, single = 0;
  for (const RunRecord& r : d.iac) {
    splits += r.splits;
    single += r.single_cuts;
  }
  md << "Splits (IAC): " << splits << " over the runs, " << single
     << " of them leaving one exemplar on a side (C2 on binary outputs, docs/algorithm.md).\n\n";
  md << timing;
  return md.str();
}

Json ResultsJson(const PlaygroundData& d) {
  Json results;
  results["command"] = "iac-experiment playground";
  results["config"] = Json::parse(ToJson(d.plan.iac));
  results["IAC"] = PlayJson(d.iac_summary);
  results["RANDOM"] = PlayJson(d.random_summary);
  results["typical_seed"] = d.typical_seed;
  results["wall_seconds"] = {{"IAC", d.wall_iac}, {"RANDOM", d.wall_random}};
  return results;
}

}  // namespace

std::string TimingLine(const PlaygroundData& d) {
  const PlaygroundPlan& p = d.plan;
  const double total_steps = static_cast<double>(p.runs) * static_cast<double>(p.steps);
  char timing[512];
  std::snprintf(timing, sizeof timing,
                "Timing: %u IAC runs x %llu steps in %.1f s wall on %u threads (%.0f steps/s; "
                "target 60 s: %.2f of it); RANDOM baseline, same batch: %.1f s (IAC/RANDOM %.2f)\n",
                p.runs, static_cast<unsigned long long>(p.steps), d.wall_iac, p.threads,
                total_steps / d.wall_iac, d.wall_iac / 60.0, d.wall_random,
                d.wall_iac / d.wall_random);
  return timing;
}

Json PlayJson(const PlaySummary& s) {
  Json j;
  j["runs"] = s.runs;
  j["peaks"] = {{"mean", Mean(s.peaks)}, {"std", Std(s.peaks)}};
  const auto names = analysis::Table1Names();
  for (std::size_t i = 0; i < s.flags.size(); ++i) j["yes_share"][names[i + 1]] = s.flags[i];
  j["structure_share"] = s.structure;
  j["mean_of_run_maxima"] = {{"bite", s.max_bite},
                             {"gaze_bitable", s.max_gaze_bitable},
                             {"bite_success", s.max_bite_success},
                             {"bash_success", s.max_bash_success}};
  Json over = Json::array();
  for (const auto& w : s.kind_over_time) over.push_back({w[0], w[1], w[2]});
  j["kind_share_per_1500_steps"] = over;
  j["cpu_seconds"] = s.seconds;
  return j;
}

Json Table1Json(const analysis::Table1& t) {
  Json j;
  const auto names = analysis::Table1Names();
  j[names[0]] = t.peaks;
  const auto f = analysis::Table1Flags(t);
  for (std::size_t i = 0; i < f.size(); ++i) j[names[i + 1]] = static_cast<bool>(f[i]);
  j["structure"] = t.Structure();
  return j;
}

void WritePeaks(const std::filesystem::path& file, const analysis::RunPeaks& p) {
  std::ostringstream o;
  o << "curve,begin,end,top,affordant\n";
  auto put = [&](const char* name, const std::vector<analysis::Peak>& v,
                 const std::vector<bool>* aff) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      o << name << ',' << v[i].begin << ',' << v[i].end << ',' << F(v[i].top, 4) << ','
        << (aff ? std::to_string((*aff)[i] ? 1 : 0) : "") << '\n';
    }
  };
  put("look", p.look, nullptr);
  put("bite", p.bite, &p.bite_affordant);
  put("bash", p.bash, &p.bash_affordant);
  put("gaze_bitable", p.gaze_bitable, nullptr);
  put("gaze_bashable", p.gaze_bashable, nullptr);
  put("bite_success", p.bite_success, nullptr);
  put("bash_success", p.bash_success, nullptr);
  WriteText(file, o.str());
}

std::string WritePlaygroundReport(const PlaygroundData& d, const std::filesystem::path& out) {
  WriteTypical(d.typical, out / "typical");
  WriteRunsCsv(d, out / "runs.csv");
  const std::string timing = TimingLine(d);
  const std::string md = ResultsMd(d, timing);
  WriteText(out / "results.md", md);
  WriteText(out / "results.json", ResultsJson(d).dump(2) + "\n");
  return md;
}

}  // namespace iac::experiments
