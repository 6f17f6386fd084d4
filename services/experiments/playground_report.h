// The playground's report: results.md, results.json, runs.csv and the
// typical run's peaks.csv and table1.json (docs/experiments.md), written from
// the experiment's data; it runs nothing.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "common/analysis/analysis.h"
#include "services/experiments/playground.h"
#include "services/experiments/summary.h"

namespace iac::experiments {

// A batch's playground measures as JSON (results.json, study.json).
nlohmann::ordered_json PlayJson(const PlaySummary& s);

// One run's Table 1 as JSON (table1.json).
nlohmann::ordered_json Table1Json(const analysis::Table1& t);

// peaks.csv: curve,begin,end,top,affordant, one row per peak.
void WritePeaks(const std::filesystem::path& file, const analysis::RunPeaks& p);

// The timing line of the report (its last line): the two batches' wall times.
std::string TimingLine(const PlaygroundData& d);

// Writes the report's files into `out`. Returns the text of results.md.
std::string WritePlaygroundReport(const PlaygroundData& d, const std::filesystem::path& out);

}  // namespace iac::experiments
