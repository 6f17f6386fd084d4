#include "services/experiments/experiments.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace iac::experiments {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

// ------------------------------------------------------------------ runs --

// Keeps the labels of each step (and forwards to a file writer, if any).
class LabelSink final : public TraceSink {
 public:
  LabelSink(RunRecord& rec, const std::vector<std::string>& names, TraceSink* next)
      : rec_(rec), next_(next) {
    for (const std::string& n : names) {
      if (n == "zone") slots_.push_back(&rec.zone);
      else if (n == "kind") slots_.push_back(&rec.kind);
      else if (n == "gaze") slots_.push_back(&rec.gaze);
      else if (n == "bite") slots_.push_back(&rec.bite);
      else if (n == "bash") slots_.push_back(&rec.bash);
      else slots_.push_back(nullptr);
    }
  }
  void OnStep(const StepRow& row) override {
    for (std::size_t i = 0; i < slots_.size() && i < row.labels.size(); ++i) {
      if (slots_[i]) slots_[i]->push_back(row.labels[i]);
    }
    if (next_) next_->OnStep(row);
  }
  void OnSplit(const SplitEvent& s) override {
    if (next_) next_->OnSplit(s);
  }

 private:
  RunRecord& rec_;
  TraceSink* next_;
  std::vector<std::vector<int>*> slots_;
};

RunRecord RunOne(const Experiment& config, std::uint64_t seed, const analysis::TestSet* test,
                 std::uint64_t period, TraceSink* file, std::atomic<std::uint64_t>* progress,
                 RunStats* stats_out = nullptr) {
  RunRecord rec;
  rec.seed = seed;
  Runner runner(config, seed);
  const auto names = runner.world().LabelNames();
  for (auto* v : {&rec.zone, &rec.kind, &rec.gaze, &rec.bite, &rec.bash}) v->reserve(config.steps);
  if (test) {
    runner.SetEvaluator(period, [&rec, test](std::uint64_t, const Learner& l) {
      rec.mse.push_back(analysis::TestMse(l, *test));
    });
  }
  LabelSink sink(rec, names, file);
  RunStats stats = runner.Run(&sink, progress);
  rec.seconds = stats.seconds;
  rec.regions = stats.regions;
  if (stats_out) *stats_out = std::move(stats);
  return rec;
}

double Mean(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}
double Std(const std::vector<double>& v) {
  if (v.size() < 2) return v.empty() ? NAN : 0.0;
  const double m = Mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}
std::string F(double v, int digits = 4) {
  if (std::isnan(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}
std::string Pct(double share) {
  if (std::isnan(share)) return "–";
  char b[32];
  std::snprintf(b, sizeof b, "%.0f %%", 100.0 * share);
  return b;
}
std::string MeanStd(const std::vector<double>& v, int digits = 4) {
  if (v.empty()) return "–";
  return F(Mean(v), digits) + " ± " + F(Std(v), digits);
}

void WriteText(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream f(p);
  f << text;
  if (!f) throw std::runtime_error("cannot write " + p.string());
}

void Log(const std::string& tag, const std::string& msg) {
  std::fprintf(stderr, "[%s] %s\n", tag.c_str(), msg.c_str());
}

Experiment Resolve(const CommonOptions& o, std::vector<std::string> more) {
  std::vector<std::string> sets = o.sets;
  sets.insert(sets.end(), more.begin(), more.end());
  return LoadExperiment(
      o.config_file.empty() ? std::nullopt : std::optional<fs::path>(o.config_file), sets);
}

}  // namespace

std::vector<RunRecord> RunBatch(const Experiment& config, const BatchOptions& opt) {
  Validate(config);
  const std::uint32_t runs = opt.runs;
  std::vector<RunRecord> out(runs);
  std::vector<std::string> errors(runs);
  std::atomic<std::uint32_t> next{0}, done{0};
  std::atomic<std::uint64_t> steps{0};
  const unsigned threads = std::max(1u, std::min<unsigned>(opt.threads, runs));
  auto worker = [&] {
    for (;;) {
      const std::uint32_t i = next.fetch_add(1);
      if (i >= runs) return;
      try {
        out[i] = RunOne(config, opt.first_seed + i, opt.test, opt.eval_period, nullptr, &steps);
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
      done.fetch_add(1);
    }
  };
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(worker);
  const std::uint64_t total = static_cast<std::uint64_t>(runs) * config.steps;
  const bool tty = isatty(STDERR_FILENO) != 0;
  if (opt.progress) {
    auto last = t0;
    for (;;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      const bool finished = done.load() >= runs;
      const auto now = std::chrono::steady_clock::now();
      if (!finished && now - last < std::chrono::milliseconds(tty ? 250 : 3000)) continue;
      last = now;
      const double secs = std::chrono::duration<double>(now - t0).count();
      std::fprintf(stderr, "%s[%s] runs %u/%u  steps %llu/%llu  %.0f steps/s%s", tty ? "\r" : "",
                   opt.label.c_str(), done.load(), runs,
                   static_cast<unsigned long long>(steps.load()),
                   static_cast<unsigned long long>(total),
                   secs > 0 ? static_cast<double>(steps.load()) / secs : 0.0, tty ? "" : "\n");
      if (finished) break;
    }
    if (tty) std::fprintf(stderr, "\n");
  }
  for (auto& t : pool) t.join();
  for (std::uint32_t i = 0; i < runs; ++i) {
    if (!errors[i].empty()) {
      throw std::runtime_error("run with seed " + std::to_string(opt.first_seed + i) +
                               " failed: " + errors[i]);
    }
  }
  return out;
}

RunRecord RunToFolder(const Experiment& config, std::uint64_t seed, const fs::path& dir,
                      const analysis::TestSet* test, std::uint64_t eval_period) {
  Runner probe(config, seed);
  CsvTraceWriter writer(dir, probe.world().spec(), probe.world().LabelNames());
  RunStats stats;
  RunRecord rec = RunOne(config, seed, test, eval_period, &writer, nullptr, &stats);
  WriteText(dir / "summary.json", SummaryJson(config, stats) + "\n");
  if (test) {
    std::ostringstream g;
    g << "step,mse\n";
    for (std::size_t i = 0; i < rec.mse.size(); ++i) {
      char b[64];
      std::snprintf(b, sizeof b, "%llu,%.17g\n", static_cast<unsigned long long>(i * eval_period),
                    rec.mse[i]);
      g << b;
    }
    WriteText(dir / "generalisation.csv", g.str());
  }
  return rec;
}

// =============================================================== toy room ==

namespace {

struct ToySummary {
  std::string name;
  std::uint32_t runs = 0;
  std::vector<double> plateau_t, plateau_mse, paper_t, paper_mse;
  std::vector<std::vector<double>> level_t;  // per level: steps of the runs that reached it
  std::vector<double> final_mse;
  std::vector<double> mean_curve;                           // mean MSE per evaluation
  double shift = 0, sustained = 0, f1 = 0, f2 = 0, f3 = 0;  // shares (after the first shift window)
  std::vector<std::array<double, 3>> shares_over_time;      // mean per 1000-step window
  double seconds = 0;
};

ToySummary SummariseToy(const std::string& name, const std::vector<RunRecord>& recs,
                        const ToyRules& rules, double unlearnable, std::uint64_t period) {
  ToySummary s;
  s.name = name;
  s.runs = static_cast<std::uint32_t>(recs.size());
  s.level_t.resize(rules.mse_levels.size());
  std::size_t evals = 0;
  for (const auto& r : recs) evals = std::max(evals, r.mse.size());
  s.mean_curve.assign(evals, 0.0);
  double shifts = 0, sustained = 0;
  std::array<double, 3> share{0, 0, 0};
  std::size_t counted = 0;
  const std::size_t tw = 1000;
  for (const RunRecord& r : recs) {
    s.seconds += r.seconds;
    for (std::size_t i = 0; i < r.mse.size(); ++i)
      s.mean_curve[i] += r.mse[i] / static_cast<double>(recs.size());
    if (!r.mse.empty()) s.final_mse.push_back(r.mse.back());
    const auto p = analysis::FindPlateau(r.mse, rules.plateau_relative);
    if (p.found) {
      s.plateau_t.push_back(static_cast<double>(p.index * period));
      s.plateau_mse.push_back(p.mse);
    }
    const auto q = analysis::FindPlateau(r.mse, rules.plateau_paper);
    if (q.found) {
      s.paper_t.push_back(static_cast<double>(q.index * period));
      s.paper_mse.push_back(q.mse);
    }
    for (std::size_t l = 0; l < rules.mse_levels.size(); ++l) {
      if (auto i = analysis::FirstAtOrBelow(r.mse, rules.mse_levels[l])) {
        s.level_t[l].push_back(static_cast<double>(*i * period));
      }
    }
    const auto sh = analysis::ClassifyShift(r.zone, unlearnable, rules.shift);
    shifts += sh.shift;
    sustained += sh.sustained;
    for (std::size_t t = rules.shift.window; t < r.zone.size(); ++t, ++counted) {
      share[static_cast<std::size_t>(r.zone[t])] += 1;
    }
    const auto w = analysis::WindowShares(r.zone, 3, tw);
    if (s.shares_over_time.size() < w.size()) s.shares_over_time.resize(w.size(), {0, 0, 0});
    for (std::size_t i = 0; i < w.size(); ++i) {
      for (int z = 0; z < 3; ++z)
        s.shares_over_time[i][static_cast<std::size_t>(z)] +=
            w[i][static_cast<std::size_t>(z)] / static_cast<double>(recs.size());
    }
  }
  s.shift = recs.empty() ? 0 : shifts / static_cast<double>(recs.size());
  s.sustained = recs.empty() ? 0 : sustained / static_cast<double>(recs.size());
  if (counted) {
    s.f1 = share[0] / static_cast<double>(counted);
    s.f2 = share[1] / static_cast<double>(counted);
    s.f3 = share[2] / static_cast<double>(counted);
  }
  return s;
}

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

std::string ZoneSharesText(const ToySummary& s, std::size_t every = 2) {
  std::string out;
  for (std::size_t i = 0; i < s.shares_over_time.size(); i += every) {
    const auto& w = s.shares_over_time[i];
    char b[64];
    std::snprintf(b, sizeof b, "%s%.2f/%.2f/%.2f", out.empty() ? "" : " ", w[0], w[1], w[2]);
    out += b;
  }
  return out;
}

double MseAt(const ToySummary& s, std::uint64_t step, std::uint64_t period) {
  const std::size_t i = static_cast<std::size_t>(step / period);
  return i < s.mean_curve.size() ? s.mean_curve[i] : NAN;
}

}  // namespace

int ToyRoomExperiment(const ToyRoomOptions& o) {
  const ToyRules rules;
  const std::uint64_t period = 100;
  const Experiment base = Resolve(o, {"world=toy_room", "steps=" + std::to_string(o.steps)});
  const auto test = analysis::MakeZoneTestSet(base.toy_room, rules.test_seed, rules.test_size, 1);
  fs::create_directories(o.out);
  Log("toy-room", "f2 test set: " + std::to_string(test.size()) +
                      " transitions of a random run (seed " + std::to_string(rules.test_seed) +
                      ")");

  // The typical runs (runner layout), for Fig. 4, 5 and 6.
  std::map<std::string, ToySummary> sums;
  Json results;
  results["command"] = "iac-experiment toy-room";
  results["config"] = Json::parse(ToJson(base));
  results["runs"] = o.runs;
  results["steps"] = o.steps;
  results["first_seed"] = o.seed;
  std::ofstream gen(o.out / "generalisation.csv");
  gen << "policy,seed,step,mse\n";
  std::ofstream zones(o.out / "zone_shares.csv");
  zones << "policy,seed,window_begin,f1,f2,f3\n";
  std::ofstream runs_csv(o.out / "runs.csv");
  runs_csv << "policy,seed,plateau_step,plateau_mse,paper_rule_step,paper_rule_mse,final_mse,shift,"
              "sustained_shift,first_focus,f1_share\n";
  for (const std::string& policy : o.policies) {
    Experiment cfg = base;
    cfg =
        Resolve(o, {"world=toy_room", "steps=" + std::to_string(o.steps), "policy.kind=" + policy});
    Log("toy-room", policy + ": typical run, seed " + std::to_string(o.seed));
    RunToFolder(cfg, o.seed, o.out / ("typical_" + policy), &test, period);
    BatchOptions b;
    b.runs = o.runs;
    b.first_seed = o.seed;
    b.threads = o.threads;
    b.label = "toy-room " + policy;
    b.test = &test;
    b.eval_period = period;
    const auto t0 = std::chrono::steady_clock::now();
    const auto recs = RunBatch(cfg, b);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ToySummary s = SummariseToy(policy, recs, rules, base.toy_room.unlearnable_share, period);
    for (const RunRecord& r : recs) {
      for (std::size_t i = 0; i < r.mse.size(); ++i) {
        char b2[96];
        std::snprintf(b2, sizeof b2, "%s,%llu,%llu,%.9g\n", policy.c_str(),
                      static_cast<unsigned long long>(r.seed),
                      static_cast<unsigned long long>(i * period), r.mse[i]);
        gen << b2;
      }
      const auto w = analysis::WindowShares(r.zone, 3, 250);
      for (std::size_t i = 0; i < w.size(); ++i) {
        char b2[128];
        std::snprintf(b2, sizeof b2, "%s,%llu,%zu,%.4f,%.4f,%.4f\n", policy.c_str(),
                      static_cast<unsigned long long>(r.seed), i * 250, w[i][0], w[i][1], w[i][2]);
        zones << b2;
      }
      const auto p = analysis::FindPlateau(r.mse, rules.plateau_relative);
      const auto q = analysis::FindPlateau(r.mse, rules.plateau_paper);
      const auto sh = analysis::ClassifyShift(r.zone, base.toy_room.unlearnable_share, rules.shift);
      runs_csv << policy << ',' << r.seed << ','
               << (p.found ? std::to_string(p.index * period) : "") << ','
               << (p.found ? F(p.mse, 6) : "") << ','
               << (q.found ? std::to_string(q.index * period) : "") << ','
               << (q.found ? F(q.mse, 6) : "") << ',' << F(r.mse.back(), 6) << ',' << sh.shift
               << ',' << sh.sustained << ',' << sh.first_focus << ',' << F(sh.f1_share, 4) << '\n';
    }
    Json j = ToyJson(s, rules);
    j["wall_seconds"] = wall;
    results["policies"][policy] = j;
    sums[policy] = std::move(s);
  }

  // The report, beside the paper's numbers.
  std::ostringstream md;
  md << "<!-- written by iac-experiment toy-room; do not edit -->\n";
  md << "Runs: " << o.runs << " per policy, seeds " << o.seed << "-" << o.seed + o.runs - 1 << ", "
     << o.steps << " actions each; f2 test set of " << test.size()
     << " transitions; generalisation every " << period << " actions.\n\n";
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
  md << "\nMean f2 MSE at a few times:\n\n| policy | t=1000 | t=3000 | t=5000 | t=10000 | t="
     << o.steps << " |\n|---|---|---|---|---|---|\n";
  for (const auto& [name, s] : sums) {
    md << "| " << name << " | " << F(MseAt(s, 1000, period), 3) << " | "
       << F(MseAt(s, 3000, period), 3) << " | " << F(MseAt(s, 5000, period), 3) << " | "
       << F(MseAt(s, 10000, period), 3) << " | " << F(MseAt(s, o.steps, period), 3) << " |\n";
  }
  md << "\nTime share per zone (f1/f2/f3), mean over runs, in 1000-step windows (every other "
        "window shown), and the f3 → f2 shift:\n\n";
  md << "| policy | f1/f2/f3 after step 500 | runs with f3 → f2, f1 avoided | the same, f2 focus ≥ "
        "2 windows | f1/f2/f3 per window 0-1k, 2-3k, 4-5k, ... |\n|---|---|---|---|---|\n";
  for (const auto& [name, s] : sums) {
    char b[64];
    std::snprintf(b, sizeof b, "%.2f/%.2f/%.2f", s.f1, s.f2, s.f3);
    md << "| " << name << " | " << b << " | " << Pct(s.shift) << " | " << Pct(s.sustained) << " | "
       << ZoneSharesText(s) << " |\n";
  }
  md << "\nCPU seconds per policy (sum over runs): ";
  for (const auto& [name, s] : sums) md << name << " " << F(s.seconds, 3) << "  ";
  md << "\n";
  WriteText(o.out / "results.md", md.str());
  WriteText(o.out / "results.json", results.dump(2) + "\n");
  std::fprintf(stdout, "%s", md.str().c_str());
  Log("toy-room", "tables in " + (o.out / "results.md").string() +
                      ", results.json, runs.csv, "
                      "generalisation.csv, zone_shares.csv; typical runs in typical_<POLICY>/");
  return 0;
}

// ============================================================= playground ==

namespace {

struct PlaySummary {
  std::string name;
  std::uint32_t runs = 0;
  std::vector<double> peaks;
  std::vector<double> flags;  // share of yes per boolean measure (8)
  double structure = 0;
  // Why structure is missing: the highest value each run's curve reaches,
  // averaged over the runs (success peaks need 0.15, gaze peaks 0.3).
  double max_bite_success = 0, max_bash_success = 0, max_gaze_bitable = 0, max_bite = 0;
  std::vector<std::array<double, 3>> kind_over_time;  // per 1500 steps
  double seconds = 0;
  std::vector<analysis::Table1> per_run;
};

PlaySummary SummarisePlay(const std::string& name, const std::vector<RunRecord>& recs) {
  PlaySummary s;
  s.name = name;
  s.runs = static_cast<std::uint32_t>(recs.size());
  s.flags.assign(8, 0.0);
  for (const RunRecord& r : recs) {
    s.seconds += r.seconds;
    const auto c = analysis::MakeCurves(r.kind, r.gaze, r.bite, r.bash);
    const auto t = analysis::MeasureTable1(analysis::DetectPeaks(c));
    const double n = static_cast<double>(recs.size());
    auto top = [](const std::vector<double>& v) {
      return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
    };
    s.max_bite_success += top(c.bite_success) / n;
    s.max_bash_success += top(c.bash_success) / n;
    s.max_gaze_bitable += top(c.gaze_bitable) / n;
    s.max_bite += top(c.bite) / n;
    s.per_run.push_back(t);
    s.peaks.push_back(static_cast<double>(t.peaks));
    const auto f = analysis::Table1Flags(t);
    for (std::size_t i = 0; i < f.size(); ++i)
      s.flags[i] += f[i] / static_cast<double>(recs.size());
    s.structure += t.Structure() / static_cast<double>(recs.size());
    const auto w = analysis::WindowShares(r.kind, 3, 1500);
    if (s.kind_over_time.size() < w.size()) s.kind_over_time.resize(w.size(), {0, 0, 0});
    for (std::size_t i = 0; i < w.size(); ++i) {
      for (std::size_t z = 0; z < 3; ++z)
        s.kind_over_time[i][z] += w[i][z] / static_cast<double>(recs.size());
    }
  }
  return s;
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

void WritePeaks(const fs::path& file, const analysis::RunPeaks& p) {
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

Json Table1Json(const analysis::Table1& t) {
  Json j;
  const auto names = analysis::Table1Names();
  j[names[0]] = t.peaks;
  const auto f = analysis::Table1Flags(t);
  for (std::size_t i = 0; i < f.size(); ++i) j[names[i + 1]] = static_cast<bool>(f[i]);
  j["structure"] = t.Structure();
  return j;
}

const char* kPaperTable1[] = {"9.67",  "34 %", "53 %", "93 %", "57 %",
                              "100 %", "78 %", "92 %", "77 %"};

}  // namespace

int PlaygroundExperiment(const PlaygroundOptions& o) {
  const Experiment cfg = Resolve(o, {"world=playground", "steps=" + std::to_string(o.steps)});
  Experiment random_cfg = cfg;
  random_cfg.policy.kind = PolicyKind::kRandom;
  fs::create_directories(o.out);
  BatchOptions b;
  b.runs = o.runs;
  b.first_seed = o.seed;
  b.threads = o.threads;
  b.label = "playground IAC";
  auto t0 = std::chrono::steady_clock::now();
  const auto recs = RunBatch(cfg, b);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  b.label = "playground RANDOM";
  t0 = std::chrono::steady_clock::now();
  const auto rnd = RunBatch(random_cfg, b);
  const double wall_random =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const PlaySummary s = SummarisePlay("IAC", recs);
  const PlaySummary r = SummarisePlay("RANDOM", rnd);

  // The typical run: the lowest seed with the complete scenario, else with
  // the most peaks... else the first seed.
  std::size_t typical = 0;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    if (s.per_run[i].complete) {
      typical = i;
      break;
    }
  }
  const std::uint64_t tseed = recs.empty() ? o.seed : recs[typical].seed;
  Log("playground", "typical run: seed " + std::to_string(tseed));
  const RunRecord tr = RunToFolder(cfg, tseed, o.out / "typical", nullptr, 0);
  const auto tp = analysis::DetectPeaks(analysis::MakeCurves(tr.kind, tr.gaze, tr.bite, tr.bash));
  WritePeaks(o.out / "typical" / "peaks.csv", tp);
  WriteText(o.out / "typical" / "table1.json",
            Table1Json(analysis::MeasureTable1(tp)).dump(2) + "\n");

  std::ofstream runs_csv(o.out / "runs.csv");
  runs_csv << "policy,seed,peaks,complete,near_complete,nonaff_bite_first,nonaff_bash_first,"
              "success_bite,success_bash,bite_before_bash,success_bite_first,structure,regions\n";
  for (const auto* set : {&s, &r}) {
    const auto& rs = set == &s ? recs : rnd;
    for (std::size_t i = 0; i < rs.size(); ++i) {
      runs_csv << set->name << ',' << rs[i].seed << ',' << set->per_run[i].peaks;
      for (int f : analysis::Table1Flags(set->per_run[i])) runs_csv << ',' << f;
      runs_csv << ',' << set->per_run[i].Structure() << ',' << rs[i].regions << '\n';
    }
  }
  std::vector<double> regions;
  for (const auto& x : recs) regions.push_back(static_cast<double>(x.regions));

  const double total_steps = static_cast<double>(o.runs) * static_cast<double>(o.steps);
  std::ostringstream md;
  md << "<!-- written by iac-experiment playground; do not edit -->\n";
  md << "Runs: " << o.runs << ", seeds " << o.seed << "-" << o.seed + o.runs - 1 << ", " << o.steps
     << " actions each. Typical run (Fig. 8): seed " << tseed << ".\n\n";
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
  md << "Action kinds (look/bite/bash), mean share per 1500-step window, IAC: ";
  for (const auto& w : s.kind_over_time) {
    char b2[48];
    std::snprintf(b2, sizeof b2, "%.2f/%.2f/%.2f ", w[0], w[1], w[2]);
    md << b2;
  }
  char mx[256];
  std::snprintf(mx, sizeof mx,
                "\n\nHighest value of each run's curve, mean over runs (IAC): bite %.2f, gaze at "
                "the bitable object %.2f, successful bite %.3f, successful bash %.3f (peak "
                "heights: 0.6, 0.3, 0.15, 0.15)",
                s.max_bite, s.max_gaze_bitable, s.max_bite_success, s.max_bash_success);
  md << mx;
  md << "\n\nRegions at the end (IAC): " << MeanStd(regions, 4) << "\n\n";
  char timing[512];
  std::snprintf(timing, sizeof timing,
                "Timing: %u IAC runs x %llu steps in %.1f s wall on %u threads (%.0f steps/s; "
                "target 60 s: %.2f of it); RANDOM baseline, same batch: %.1f s (IAC/RANDOM %.2f)\n",
                o.runs, static_cast<unsigned long long>(o.steps), wall, o.threads,
                total_steps / wall, wall / 60.0, wall_random, wall / wall_random);
  md << timing;
  Json results;
  results["command"] = "iac-experiment playground";
  results["config"] = Json::parse(ToJson(cfg));
  results["IAC"] = PlayJson(s);
  results["RANDOM"] = PlayJson(r);
  results["typical_seed"] = tseed;
  results["wall_seconds"] = {{"IAC", wall}, {"RANDOM", wall_random}};
  WriteText(o.out / "results.md", md.str());
  WriteText(o.out / "results.json", results.dump(2) + "\n");
  std::fprintf(stdout, "%s", md.str().c_str());
  std::fprintf(stderr, "[playground] %s", timing);
  return 0;
}

// ================================================================== study ==

namespace {

struct Setting {
  std::string group, name;
  std::vector<std::string> sets;
  bool toy = true, playground = true;
};

// The settings, declared up front (docs/study.md).
std::vector<Setting> Settings() {
  std::vector<Setting> v;
  auto add = [&](std::string g, std::string n, std::vector<std::string> s, bool toy = true,
                 bool play = true) {
    v.push_back({std::move(g), std::move(n), std::move(s), toy, play});
  };
  add("baseline", "paper", {});
  for (auto [th, ta] :
       std::vector<std::pair<int, int>>{{10, 5}, {50, 25}, {100, 50}, {200, 100}, {25, 100}}) {
    add("theta,tau", "theta=" + std::to_string(th) + " tau=" + std::to_string(ta),
        {"progress.smoothing=" + std::to_string(th), "progress.window=" + std::to_string(ta)});
  }
  for (int T : {100, 500})
    add("T", "T=" + std::to_string(T), {"regions.split_threshold=" + std::to_string(T)});
  for (int m : {10, 50})
    add("min child", "min_child=" + std::to_string(m),
        {"regions.min_child_size=" + std::to_string(m)});
  add("expert", "kNN k=5", {"expert.kind=KNN", "expert.k=5"});
  add("expert", "LWR k=10", {"expert.kind=LWR", "expert.k=10"});
  add("|LP|", "|LP|", {"policy.absolute_progress=true"});
  add("selection", "proportional", {"policy.selection=PROPORTIONAL"});
  add("selection", "softmax T=0.001", {"policy.selection=SOFTMAX", "policy.temperature=0.001"});
  add("selection", "softmax T=0.01", {"policy.selection=SOFTMAX", "policy.temperature=0.01"});
  for (const char* e : {"0.05", "0.15", "0.6"})
    add("epsilon", std::string("eps=") + e, {std::string("policy.epsilon=") + e});
  for (int h : {100, 1000})
    add("stale", "stale half-life=" + std::to_string(h),
        {"policy.stale_halflife=" + std::to_string(h)});
  // Combinations (the last is the preset services/experiments/presets/toy-shift.json).
  const std::vector<std::string> th100{"progress.smoothing=100", "progress.window=50"};
  const std::vector<std::string> th200{"progress.smoothing=200", "progress.window=100"};
  auto with = [](std::vector<std::string> a, std::vector<std::string> b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  add("combined", "theta=100 tau=50 eps=0.15", with(th100, {"policy.epsilon=0.15"}));
  add("combined", "theta=100 tau=50 min_child=50", with(th100, {"regions.min_child_size=50"}));
  add("combined", "theta=200 tau=100 eps=0.15 min_child=50",
      with(th200, {"policy.epsilon=0.15", "regions.min_child_size=50"}));
  add("combined", "theta=200 tau=100 eps=0.15 stale=1000",
      with(th200, {"policy.epsilon=0.15", "policy.stale_halflife=1000"}));
  add("combined", "theta=200 tau=100 eps=0.15 softmax T=0.001",
      with(th200, {"policy.epsilon=0.15", "policy.selection=SOFTMAX", "policy.temperature=0.001"}));
  add("combined", "theta=200 tau=100 eps=0.15", with(th200, {"policy.epsilon=0.15"}));
  add("combined", "theta=200 tau=100 eps=0.05 (preset toy-shift)",
      with(th200, {"policy.epsilon=0.05"}));
  add("combined", "theta=200 tau=100 eps=0.05 min_child=50",
      with(th200, {"policy.epsilon=0.05", "regions.min_child_size=50"}));
  // World sweeps, declared up front: the paper's algorithm on other worlds.
  for (const char* u : {"0.5", "0.65", "0.8"}) {
    add("world: toy room", std::string("unlearnable share=") + u,
        {std::string("toy_room.unlearnable_share=") + u}, true, false);
    add("world: toy room", std::string("toy-shift, unlearnable share=") + u,
        with(with(th200, {"policy.epsilon=0.05"}),
             {std::string("toy_room.unlearnable_share=") + u}),
        true, false);
  }
  for (const char* g : {"0.1", "0.2"}) {
    add("world: playground", std::string("gaze radius=") + g,
        {std::string("playground.gaze_radius=") + g}, false, true);
  }
  for (const char* t : {"0.08", "0.25"}) {
    add("world: playground", std::string("tolerances=") + t,
        {std::string("playground.bite_tolerance=") + t,
         std::string("playground.bash_tolerance=") + t},
        false, true);
  }
  add("world: playground", "toy-shift, gaze radius=0.2 tolerances=0.25",
      with(th200, {"policy.epsilon=0.05", "playground.gaze_radius=0.2",
                   "playground.bite_tolerance=0.25", "playground.bash_tolerance=0.25"}),
      false, true);
  return v;
}

}  // namespace

int Study(const StudyOptions& o) {
  const ToyRules rules;
  const std::uint64_t period = 100;
  fs::create_directories(o.out);
  auto settings = Settings();
  std::map<std::string, ToySummary> random_cache;
  std::map<std::string, analysis::TestSet> tests;
  Json results;
  results["command"] = "iac-experiment study";
  results["toy_runs"] = o.toy_runs;
  results["toy_steps"] = o.toy_steps;
  results["playground_runs"] = o.playground_runs;
  results["playground_steps"] = o.playground_steps;
  std::ostringstream toy_md, play_md;
  toy_md << "| group | setting | f3 → f2, f1 avoided | sustained | f1/f2/f3 after 500 | f1/f2/f3 "
            "per 2000 steps | f2 MSE t=2000: setting / RANDOM | t=5000 | t="
         << o.toy_steps
         << " | steps to MSE ≤ 0.005 (runs reaching it): setting / RANDOM "
            "|\n|---|---|---|---|---|---|---|---|---|---|\n";
  play_md << "| group | setting | peaks | (2) | (3) | (4) | (5) | (6) | (7) | (8) | (9) | "
             "structure | regions | max bite / gaze bitable / bite success / bash success |\n"
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  const auto total0 = std::chrono::steady_clock::now();
  std::size_t index = 0;
  for (const Setting& st : settings) {
    ++index;
    if (!o.only.empty() && st.name.find(o.only) == std::string::npos) continue;
    Log("study", "setting " + std::to_string(index) + "/" + std::to_string(settings.size()) + ": " +
                     st.group + ": " + st.name);
    Json js;
    js["group"] = st.group;
    js["overrides"] = st.sets;
    if (st.toy) {
      std::vector<std::string> sets = st.sets;
      sets.push_back("world=toy_room");
      sets.push_back("steps=" + std::to_string(o.toy_steps));
      const Experiment cfg = Resolve(o, sets);
      const std::string tkey = ToJson([&] {
        Experiment e;
        e.toy_room = cfg.toy_room;
        return e;
      }());
      if (!tests.count(tkey))
        tests[tkey] = analysis::MakeZoneTestSet(cfg.toy_room, rules.test_seed, rules.test_size, 1);
      const auto& test = tests[tkey];
      BatchOptions b;
      b.runs = o.toy_runs;
      b.first_seed = o.seed;
      b.threads = o.threads;
      b.label = "study toy " + st.name;
      b.test = &test;
      const ToySummary s =
          SummariseToy(st.name, RunBatch(cfg, b), rules, cfg.toy_room.unlearnable_share, period);
      // RANDOM with the same expert, regions and world.
      Experiment rc = cfg;
      rc.policy = PolicyParams{};
      rc.policy.kind = PolicyKind::kRandom;
      const std::string rkey = ToJson(rc);
      if (!random_cache.count(rkey)) {
        b.label = "study toy RANDOM for " + st.name;
        random_cache[rkey] =
            SummariseToy("RANDOM", RunBatch(rc, b), rules, cfg.toy_room.unlearnable_share, period);
      }
      const ToySummary& r = random_cache[rkey];
      js["toy_room"] = ToyJson(s, rules);
      js["toy_room_random"] = ToyJson(r, rules);
      char b3[64];
      std::snprintf(b3, sizeof b3, "%.2f/%.2f/%.2f", s.f1, s.f2, s.f3);
      const std::size_t l01 = 1;  // the 0.005 level
      toy_md << "| " << st.group << " | " << st.name << " | " << Pct(s.shift) << " | "
             << Pct(s.sustained) << " | " << b3 << " | " << ZoneSharesText(s, 2) << " | "
             << F(MseAt(s, 2000, period), 3) << " / " << F(MseAt(r, 2000, period), 3) << " | "
             << F(MseAt(s, 5000, period), 3) << " / " << F(MseAt(r, 5000, period), 3) << " | "
             << F(MseAt(s, o.toy_steps, period), 3) << " / " << F(MseAt(r, o.toy_steps, period), 3)
             << " | " << F(Mean(s.level_t[l01]), 4) << " (" << s.level_t[l01].size() << ") / "
             << F(Mean(r.level_t[l01]), 4) << " (" << r.level_t[l01].size() << ") |\n";
    }
    if (st.playground) {
      std::vector<std::string> sets = st.sets;
      sets.push_back("world=playground");
      sets.push_back("steps=" + std::to_string(o.playground_steps));
      const Experiment cfg = Resolve(o, sets);
      BatchOptions b;
      b.runs = o.playground_runs;
      b.first_seed = o.seed;
      b.threads = o.threads;
      b.label = "study playground " + st.name;
      const auto recs = RunBatch(cfg, b);
      const PlaySummary s = SummarisePlay(st.name, recs);
      std::vector<double> regions;
      for (const auto& x : recs) regions.push_back(static_cast<double>(x.regions));
      js["playground"] = PlayJson(s);
      js["playground"]["regions"] = Mean(regions);
      play_md << "| " << st.group << " | " << st.name << " | " << F(Mean(s.peaks), 3);
      for (double f : s.flags) play_md << " | " << Pct(f);
      char mx[96];
      std::snprintf(mx, sizeof mx, "%.2f / %.2f / %.3f / %.3f", s.max_bite, s.max_gaze_bitable,
                    s.max_bite_success, s.max_bash_success);
      play_md << " | " << Pct(s.structure) << " | " << F(Mean(regions), 4) << " | " << mx << " |\n";
    }
    results["settings"][st.name] = js;
    // Partial results are kept as the study goes.
    WriteText(o.out / "study.json", results.dump(2) + "\n");
    WriteText(o.out / "study.md",
              "<!-- written by iac-experiment study; do not edit -->\n## Toy room\n\n" +
                  toy_md.str() + "\n## Playground\n\n" + play_md.str());
  }
  const double total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - total0).count();
  results["wall_seconds"] = total;
  WriteText(o.out / "study.json", results.dump(2) + "\n");
  const std::string text =
      "<!-- written by iac-experiment study; do not edit -->\n"
      "Toy room: " +
      std::to_string(o.toy_runs) + " runs x " + std::to_string(o.toy_steps) +
      " steps per setting (RANDOM with the same expert, regions and world beside it); "
      "playground: " +
      std::to_string(o.playground_runs) + " runs x " + std::to_string(o.playground_steps) +
      " steps; seeds from " + std::to_string(o.seed) + ".\n\n## Toy room\n\n" + toy_md.str() +
      "\n## Playground\n\n" + play_md.str() + "\nWall time: " + F(total, 4) + " s\n";
  WriteText(o.out / "study.md", text);
  std::fprintf(stdout, "%s", text.c_str());
  return 0;
}

// ================================================================ analyse ==

int Analyse(const fs::path& dir) {
  std::ifstream in(dir / "trace.csv");
  if (!in) throw std::runtime_error("cannot read " + (dir / "trace.csv").string());
  std::string header;
  std::getline(in, header);
  std::vector<std::string> cols;
  {
    std::stringstream h(header);
    std::string c;
    while (std::getline(h, c, ',')) cols.push_back(c);
  }
  auto col = [&](const std::string& n) -> long {
    const auto it = std::find(cols.begin(), cols.end(), n);
    return it == cols.end() ? -1 : static_cast<long>(it - cols.begin());
  };
  const long zone = col("zone"), kind = col("kind"), gaze = col("gaze"), bite = col("bite"),
             bash = col("bash");
  RunRecord r;
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    std::vector<std::string> f;
    std::stringstream ls(line);
    std::string c;
    while (std::getline(ls, c, ',')) f.push_back(c);
    if (f.size() != cols.size()) {
      throw std::runtime_error((dir / "trace.csv").string() + ": row " + std::to_string(n) +
                               " has " + std::to_string(f.size()) + " fields, the header " +
                               std::to_string(cols.size()));
    }
    auto get = [&](long i) { return std::stoi(f[static_cast<std::size_t>(i)]); };
    if (zone >= 0) r.zone.push_back(get(zone));
    if (kind >= 0) {
      r.kind.push_back(get(kind));
      r.gaze.push_back(get(gaze));
      r.bite.push_back(get(bite));
      r.bash.push_back(get(bash));
    }
  }
  if (zone >= 0) {
    double u = ToyRoomParams{}.unlearnable_share;
    if (std::ifstream sj(dir / "summary.json"); sj) {
      try {
        const Json j = Json::parse(sj);
        u = j.at("config").at("toy_room").at("unlearnable_share").get<double>();
      } catch (const std::exception&) {
        // no config in the summary: the default share
      }
    }
    const auto s = analysis::ClassifyShift(r.zone, u);
    Json j{{"steps", r.zone.size()},
           {"first_focus", s.first_focus},
           {"first_f3_window", s.first_f3},
           {"first_f2_after_f3_window", s.first_f2_after_f3},
           {"f1_share", s.f1_share},
           {"f1_avoided", s.f1_avoided},
           {"shift", s.shift}};
    WriteText(dir / "shift.json", j.dump(2) + "\n");
    std::printf("%s\n", j.dump(2).c_str());
  } else if (kind >= 0 && gaze >= 0 && bite >= 0 && bash >= 0) {
    const auto p = analysis::DetectPeaks(analysis::MakeCurves(r.kind, r.gaze, r.bite, r.bash));
    WritePeaks(dir / "peaks.csv", p);
    const Json j = Table1Json(analysis::MeasureTable1(p));
    WriteText(dir / "table1.json", j.dump(2) + "\n");
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    throw std::runtime_error((dir / "trace.csv").string() +
                             ": no zone or kind/gaze/bite/bash columns");
  }
  return 0;
}

}  // namespace iac::experiments
