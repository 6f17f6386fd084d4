#include "services/experiments/study_report.h"

#include <cstdio>

#include "services/experiments/format.h"
#include "services/experiments/playground_report.h"
#include "services/experiments/toy_room_report.h"

namespace iac::experiments {

std::vector<std::uint64_t> StudyMseTimes(std::uint64_t toy_steps) {
  return TimesUpTo({2000, 5000}, toy_steps);
}

StudyReport::StudyReport(const StudyPlan& plan) : plan_(plan) {
  results_["command"] = "iac-experiment study";
  results_["toy_runs"] = plan.toy_runs;
  results_["toy_steps"] = plan.toy_steps;
  results_["playground_runs"] = plan.playground_runs;
  results_["playground_steps"] = plan.playground_steps;
  toy_md_ << "| group | setting | f3 → f2, f1 avoided | sustained | f1/f2/f3 after 500 | f1/f2/f3 "
             "per 2000 steps |";
  const std::vector<std::uint64_t> times = StudyMseTimes(plan.toy_steps);
  for (std::size_t i = 0; i < times.size(); ++i) {
    toy_md_ << (i ? " t=" : " f2 MSE t=") << times[i] << (i ? " |" : ": setting / RANDOM |");
  }
  toy_md_ << " steps to MSE ≤ 0.005 (runs reaching it): setting / RANDOM |\n|";
  for (std::size_t i = 0; i < 7 + times.size(); ++i) toy_md_ << "---|";
  toy_md_ << "\n";
  play_md_ << "| group | setting | peaks | (2) | (3) | (4) | (5) | (6) | (7) | (8) | (9) | "
              "structure | regions | max bite / gaze bitable / bite success / bash success |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
}

void StudyReport::Add(const Setting& s, const SettingResult& r) {
  nlohmann::ordered_json js;
  js["group"] = s.group;
  js["overrides"] = s.sets;
  if (r.toy) {
    js["toy_room"] = ToyJson(r.toy->setting, plan_.rules);
    js["toy_room_random"] = ToyJson(r.toy->random, plan_.rules);
    AddToyRow(s, *r.toy);
  }
  if (r.playground) {
    js["playground"] = PlayJson(r.playground->summary);
    js["playground"]["regions"] = r.playground->regions;
    AddPlaygroundRow(s, *r.playground);
  }
  results_["settings"][s.name] = js;
}

void StudyReport::AddToyRow(const Setting& st, const ToyOutcome& t) {
  const ToySummary& s = t.setting;
  const ToySummary& r = t.random;
  const std::uint64_t period = plan_.eval_period;
  const std::size_t l01 = 1;  // the 0.005 level
  auto mse = [&](std::uint64_t step) {
    return F(MseAt(s, step, period), 3) + " / " + F(MseAt(r, step, period), 3);
  };
  toy_md_ << "| " << st.group << " | " << st.name << " | " << Pct(s.shift) << " | "
          << Pct(s.sustained) << " | " << Shares3(s.f1, s.f2, s.f3) << " | " << ZoneSharesText(s, 2)
          << " |";
  for (std::uint64_t step : StudyMseTimes(plan_.toy_steps)) toy_md_ << " " << mse(step) << " |";
  toy_md_ << " " << F(Mean(s.level_t[l01]), 4) << " (" << s.level_t[l01].size() << ") / "
          << F(Mean(r.level_t[l01]), 4) << " (" << r.level_t[l01].size() << ") |\n";
}

void StudyReport::AddPlaygroundRow(const Setting& st, const PlayOutcome& p) {
  const PlaySummary& s = p.summary;
  play_md_ << "| " << st.group << " | " << st.name << " | " << F(Mean(s.peaks), 3);
  for (double f : s.flags) play_md_ << " | " << Pct(f);
  char mx[96];
  std::snprintf(mx, sizeof mx, "%.2f / %.2f / %.3f / %.3f", s.max_bite, s.max_gaze_bitable,
                s.max_bite_success, s.max_bash_success);
  play_md_ << " | " << Pct(s.structure) << " | " << F(p.regions, 4) << " | " << mx << " |\n";
}

std::string StudyReport::Tables() const {
  return "## Toy room\n\n" + toy_md_.str() + "\n## Playground\n\n" + play_md_.str();
}

void StudyReport::WritePartial(const std::filesystem::path& out) const {
  WriteText(out / "study.json", results_.dump(2) + "\n");
  WriteText(out / "study.md", "<!-- written by iac-experiment study; do not edit -->\n" + Tables());
}

std::string StudyReport::WriteFinal(const std::filesystem::path& out, double wall_seconds) {
  results_["wall_seconds"] = wall_seconds;
  WriteText(out / "study.json", results_.dump(2) + "\n");
  const std::string text =
      "<!-- written by iac-experiment study; do not edit -->\n"
      "Toy room: " +
      std::to_string(plan_.toy_runs) + " runs x " + std::to_string(plan_.toy_steps) +
      " steps per setting (RANDOM with the same expert, regions and world beside it); "
      "playground: " +
      std::to_string(plan_.playground_runs) + " runs x " + std::to_string(plan_.playground_steps) +
      " steps; seeds from " + std::to_string(plan_.first_seed) + ".\n\n" + Tables() +
      "\nWall time: " + F(wall_seconds, 4) + " s\n";
  WriteText(out / "study.md", text);
  return text;
}

}  // namespace iac::experiments
