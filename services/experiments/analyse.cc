// iac-experiment analyse: the observer's measures of one runner-layout folder.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "services/experiments/batch.h"
#include "services/experiments/experiments.h"
#include "services/experiments/format.h"
#include "services/experiments/playground_report.h"

namespace iac::experiments {
namespace {

using Json = nlohmann::ordered_json;

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream s(line);
  std::string c;
  while (std::getline(s, c, ',')) f.push_back(c);
  return f;
}

// The labels of a trace.csv: the toy room's zone, or the playground's
// kind, gaze, bite and bash (all four), whichever columns it has.
struct TraceLabels {
  bool toy = false, playground = false;
  RunRecord labels;
};

// Reads `file`'s label columns. Throws std::runtime_error when it cannot be
// read or a row's field count differs from the header's.
TraceLabels ReadTraceLabels(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> cols = SplitCsvLine(line);
  auto col = [&](const std::string& n) -> long {
    const auto it = std::find(cols.begin(), cols.end(), n);
    return it == cols.end() ? -1 : static_cast<long>(it - cols.begin());
  };
  const long zone = col("zone"), kind = col("kind"), gaze = col("gaze"), bite = col("bite"),
             bash = col("bash");
  TraceLabels t{.toy = zone >= 0,
                .playground = kind >= 0 && gaze >= 0 && bite >= 0 && bash >= 0,
                .labels = {}};
  RunRecord& r = t.labels;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    const std::vector<std::string> f = SplitCsvLine(line);
    if (f.size() != cols.size()) {
      throw std::runtime_error(file.string() + ": row " + std::to_string(n) + " has " +
                               std::to_string(f.size()) + " fields, the header " +
                               std::to_string(cols.size()));
    }
    auto get = [&](long i) { return std::stoi(f[static_cast<std::size_t>(i)]); };
    if (t.toy) r.zone.push_back(get(zone));
    if (t.playground) {
      r.kind.push_back(get(kind));
      r.gaze.push_back(get(gaze));
      r.bite.push_back(get(bite));
      r.bash.push_back(get(bash));
    }
  }
  return t;
}

// The unlearnable share of the run's config in dir/summary.json, or the
// default share without one.
double UnlearnableShare(const std::filesystem::path& dir) {
  double u = ToyRoomParams{}.unlearnable_share;
  if (std::ifstream sj(dir / "summary.json"); sj) {
    try {
      const Json j = Json::parse(sj);
      u = j.at("config").at("toy_room").at("unlearnable_share").get<double>();
    } catch (const std::exception&) {
      // no config in the summary: the default share
    }
  }
  return u;
}

// shift.json of a toy-room run, also printed on stdout.
void WriteShift(const std::filesystem::path& dir, const std::vector<int>& zone) {
  const auto s = analysis::ClassifyShift(zone, UnlearnableShare(dir));
  const Json j{{"steps", zone.size()},
               {"first_focus", s.first_focus},
               {"first_f3_window", s.first_f3},
               {"first_f2_after_f3_window", s.first_f2_after_f3},
               {"f1_share", s.f1_share},
               {"f1_avoided", s.f1_avoided},
               {"shift", s.shift}};
  WriteText(dir / "shift.json", j.dump(2) + "\n");
  std::printf("%s\n", j.dump(2).c_str());
}

// peaks.csv and table1.json of a playground run, the latter also on stdout.
void WriteTable1(const std::filesystem::path& dir, const RunRecord& r) {
  const auto p = analysis::DetectPeaks(analysis::MakeCurves(r.kind, r.gaze, r.bite, r.bash));
  WritePeaks(dir / "peaks.csv", p);
  const Json j = Table1Json(analysis::MeasureTable1(p));
  WriteText(dir / "table1.json", j.dump(2) + "\n");
  std::printf("%s\n", j.dump(2).c_str());
}

}  // namespace

int Analyse(const std::filesystem::path& dir) {
  const auto trace = dir / "trace.csv";
  const TraceLabels t = ReadTraceLabels(trace);
  if (t.toy) {
    WriteShift(dir, t.labels.zone);
  } else if (t.playground) {
    WriteTable1(dir, t.labels);
  } else {
    throw std::runtime_error(trace.string() + ": no zone or kind/gaze/bite/bash columns");
  }
  return 0;
}

}  // namespace iac::experiments
