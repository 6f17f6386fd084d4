// Criterion C2 (paper §4.3): the cut of a region's exemplars that minimises
// |G1|·σ(G1) + |G2|·σ(G2), where σ is the mean squared distance of a side's
// S(t+1) vectors to their mean. Exact: every SM dimension and every cut
// between consecutive distinct sorted values, in O(d · n log n).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/iac/exemplars.h"

namespace iac {

struct CutChoice {
  bool found = false;          // false if no cut leaves min_child rows each side
  std::uint32_t dim = 0;       // SM dimension cut
  double cut = 0.0;            // midpoint between the two sorted values it falls between
  double cost = 0.0;           // |G1|σ(G1) + |G2|σ(G2) = SSE(G1) + SSE(G2)
  std::size_t left_count = 0;  // rows with SM[dim] < cut
};

// Finds the C2 cut of `block` with at least `min_child` rows on each side.
// Ties (equal cost) go to the lowest dimension, then the lowest cut, so the
// result depends on the rows' values and order only; with `balanced_ties`,
// to the tied cut whose smaller side is largest, then to the earlier one. `scratch` is reused
// between calls to avoid allocation; any empty object will do.
struct SplitScratch {
  std::vector<std::uint32_t> order;
  std::vector<std::uint64_t> keys;  // (value bits, row) sort keys
  std::vector<double> centred;      // S(t+1) rows minus their mean
  std::vector<double> prefix;       // running sum of the sorted rows' S(t+1)
};
CutChoice FindBestCut(const ExemplarBlock& block, std::size_t min_child, SplitScratch& scratch,
                      bool balanced_ties = false);

// Sum over rows of ||S(t+1) - mean||², computed directly (two passes); the
// quantity C2 minimises on each side.
double SumSquaredDeviation(const ExemplarBlock& block, const std::vector<std::size_t>& rows);

}  // namespace iac
