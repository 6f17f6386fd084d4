// The toy room's report: results.md, results.json, runs.csv,
// generalisation.csv and zone_shares.csv (docs/experiments.md), written from
// the experiment's data and its summaries; it runs nothing.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "services/experiments/summary.h"
#include "services/experiments/toy_room.h"

namespace iac::experiments {

// A batch's toy-room measures as JSON (the "policies" entries of
// results.json, the "toy_room" entries of study.json).
nlohmann::ordered_json ToyJson(const ToySummary& s, const ToyRules& rules);

// The mean zone shares of every `every`-th 1000-step window, "a/b/c a/b/c ...".
std::string ZoneSharesText(const ToySummary& s, std::size_t every = 2);

// The times of results.md's table of the mean f2 MSE: 1000, 3000, 5000 and
// 10000 where they come before the run's last step `steps`, then `steps`
// (each once: a 3000-step --quick batch gives 1000 and 3000).
std::vector<std::uint64_t> MseTableTimes(std::uint64_t steps);

// Writes the report's files into `out`; `sums` are the summaries of
// d.batches, in the same order. Returns the text of results.md.
std::string WriteToyRoomReport(const ToyRoomData& d, const std::vector<ToySummary>& sums,
                               const std::filesystem::path& out);

}  // namespace iac::experiments
