// The door room's tables and data files (docs/experiments.md).
#include <cstdio>
#include <sstream>

#include "services/experiments/door.h"
#include "services/experiments/format.h"

namespace iac::experiments {
namespace {

template <typename F>
std::vector<double> Each(const DoorBatch& b, F f) {
  std::vector<double> v;
  for (const DoorRun& r : b.runs) v.push_back(f(r));
  return v;
}

std::string Row(const DoorBatch& b) {
  std::ostringstream s;
  s << "| " << b.setting << " | " << b.policy << " | "
    << MeanStd(Each(b, [](const DoorRun& r) { return 1.0 - r.room; }), 2) << " | "
    << MeanStd(Each(b, [](const DoorRun& r) { return r.door_open; }), 2) << " | "
    << MeanStd(Each(b, [](const DoorRun& r) { return r.open_room; }), 2) << " | ";
  const std::size_t windows = b.runs.empty() ? 0 : b.runs.front().open_room_windows.size();
  for (std::size_t w = 0; w < windows; ++w) {
    s << (w ? " " : "")
      << F(Mean(Each(b, [w](const DoorRun& r) { return r.open_room_windows[w]; })), 2);
  }
  s << " | " << MeanStd(Each(b, [](const DoorRun& r) { return r.final_mse; }), 3) << " | "
    << F(Mean(Each(b, [](const DoorRun& r) { return static_cast<double>(r.splits); })), 4) << " | "
    << F(Mean(Each(b,
                   [](const DoorRun& r) {
                     return r.splits
                                ? static_cast<double>(r.single_cuts) / static_cast<double>(r.splits)
                                : 0.0;
                   })),
         2)
    << " |\n";
  return s.str();
}

std::string RunsCsv(const std::vector<DoorBatch>& batches) {
  std::ostringstream s;
  s << "setting,policy,seed,hall,room,door_open,open_room,final_mse,regions,splits,single_cuts\n";
  for (const DoorBatch& b : batches) {
    for (const DoorRun& r : b.runs) {
      char line[256];
      std::snprintf(line, sizeof line, "%.9g,%.9g,%.9g,%.9g,%.17g,%zu,%zu,%zu\n", 1.0 - r.room,
                    r.room, r.door_open, r.open_room, r.final_mse, r.regions, r.splits,
                    r.single_cuts);
      s << b.setting << "," << b.policy << "," << r.seed << "," << line;
    }
  }
  return s.str();
}

// Per setting and policy, per evaluation: the mean test MSE over the runs,
// and per 1000-step window the mean open-room share.
std::string CurvesCsv(const std::vector<DoorBatch>& batches, std::uint64_t period) {
  std::ostringstream s;
  s << "setting,policy,measure,step,value\n";
  for (const DoorBatch& b : batches) {
    if (b.runs.empty()) continue;
    for (std::size_t i = 0; i < b.runs.front().mse.size(); ++i) {
      s << b.setting << "," << b.policy << ",mse," << i * period << ","
        << F(Mean(Each(b, [i](const DoorRun& r) { return r.mse[i]; })), 9) << "\n";
    }
    for (std::size_t w = 0; w < b.runs.front().open_room_windows.size(); ++w) {
      s << b.setting << "," << b.policy << ",open_room," << w * 1000 << ","
        << F(Mean(Each(b, [w](const DoorRun& r) { return r.open_room_windows[w]; })), 9) << "\n";
    }
  }
  return s.str();
}

}  // namespace

std::string WriteDoorReport(const DoorPlan& plan, const std::vector<DoorBatch>& batches,
                            const std::filesystem::path& out) {
  std::ostringstream md;
  md << "Door room: " << plan.runs << " runs x " << plan.steps << " steps per policy and setting, "
     << "seeds from " << plan.first_seed << "; open-room test set of " << plan.test_size
     << " transitions (seed " << plan.test_seed << "). Mean ± s.d. over the runs.\n\n"
     << "| setting | policy | hall share | door open | room with door open | "
        "room with door open per 1000 steps | final open-room MSE | splits | "
        "splits cutting one exemplar |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  for (const DoorBatch& b : batches) md << Row(b);
  WriteText(out / "door.md", md.str());
  WriteText(out / "runs.csv", RunsCsv(batches));
  WriteText(out / "curves.csv", CurvesCsv(batches, plan.eval_period));
  return md.str();
}

int DoorExperiment(const DoorOptions& o) {
  const DoorPlan plan = PlanDoor(o);
  std::filesystem::create_directories(o.out);
  const std::vector<DoorBatch> batches = RunDoor(plan);
  std::fprintf(stdout, "%s", WriteDoorReport(plan, batches, o.out).c_str());
  Log("door", "tables in " + (o.out / "door.md").string() + ", runs.csv, curves.csv");
  return 0;
}

}  // namespace iac::experiments
