#include "common/iac/split.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

namespace iac {

CutChoice FindBestCut(const ExemplarBlock& block, std::size_t min_child, SplitScratch& scratch) {
  CutChoice best;
  const std::size_t n = block.size();
  const std::size_t sd = block.s_dim();
  min_child = std::max<std::size_t>(min_child, 1);
  if (n < 2 * min_child) return best;

  // Centre the outputs first: SSE = Σ||y||² − ||Σy||²/n loses precision when
  // the mean is far from zero.
  std::vector<double> mean(sd, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto y = block.outcome(i);
    for (std::size_t k = 0; k < sd; ++k) mean[k] += y[k];
  }
  for (double& m : mean) m /= static_cast<double>(n);
  scratch.centred.resize(n * sd);
  double total_sq = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto y = block.outcome(i);
    for (std::size_t k = 0; k < sd; ++k) {
      const double c = y[k] - mean[k];
      scratch.centred[i * sd + k] = c;
      total_sq += c * c;
    }
  }
  // After centring, Σy over all rows is 0 (up to rounding): the right side's
  // sum is minus the left's.
  std::vector<double> total(sd, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < sd; ++k) total[k] += scratch.centred[i * sd + k];
  }

  const double tie = 1e-12 * (1.0 + total_sq);
  scratch.order.resize(n);
  std::vector<double> left(sd);
  for (std::uint32_t j = 0; j < block.sm_dim(); ++j) {
    const float* base = block.data() + j;
    const std::size_t stride = block.stride();
    // Sorts by (value, row) with one 64-bit key per row, value bits mapped to
    // an unsigned order (−0 taken as +0, so equal floats tie and go by row):
    // the same order as comparing (value, row), several times faster than an
    // indirect comparator.
    scratch.keys.resize(n);
    for (std::uint32_t i = 0; i < n; ++i) {
      float x = base[i * stride];
      if (x == 0.0f) x = 0.0f;
      std::uint32_t u;
      std::memcpy(&u, &x, sizeof u);
      u = (u & 0x80000000u) ? ~u : (u | 0x80000000u);
      scratch.keys[i] = (static_cast<std::uint64_t>(u) << 32) | i;
    }
    std::sort(scratch.keys.begin(), scratch.keys.end());
    for (std::size_t i = 0; i < n; ++i) {
      scratch.order[i] = static_cast<std::uint32_t>(scratch.keys[i] & 0xFFFFFFFFu);
    }
    std::fill(left.begin(), left.end(), 0.0);
    double left_sq = 0.0;
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const std::uint32_t r = scratch.order[i];
      const double* y = &scratch.centred[r * sd];
      for (std::size_t k = 0; k < sd; ++k) {
        left[k] += y[k];
        left_sq += y[k] * y[k];
      }
      const std::size_t nl = i + 1, nr = n - nl;
      if (nl < min_child || nr < min_child) continue;
      const float x0 = base[r * stride];
      const float x1 = base[scratch.order[i + 1] * stride];
      if (!(x0 < x1)) continue;  // no cut between equal values
      double l2 = 0.0, r2 = 0.0;
      for (std::size_t k = 0; k < sd; ++k) {
        const double rk = total[k] - left[k];
        l2 += left[k] * left[k];
        r2 += rk * rk;
      }
      const double cost = (left_sq - l2 / static_cast<double>(nl)) +
                          ((total_sq - left_sq) - r2 / static_cast<double>(nr));
      // Costs within a relative 1e-12 are ties, kept by the earlier cut, so
      // rounding noise does not decide between mathematically equal cuts.
      if (!best.found || cost < best.cost - tie) {
        best.found = true;
        best.dim = j;
        // The midpoint of two distinct floats, in double, lies strictly
        // between them, so no row sits on the cut.
        best.cut = 0.5 * (static_cast<double>(x0) + static_cast<double>(x1));
        best.cost = cost;
        best.left_count = nl;
      }
    }
  }
  return best;
}

double SumSquaredDeviation(const ExemplarBlock& block, const std::vector<std::size_t>& rows) {
  if (rows.empty()) return 0.0;
  const std::size_t sd = block.s_dim();
  std::vector<double> mean(sd, 0.0);
  for (std::size_t r : rows) {
    for (std::size_t k = 0; k < sd; ++k) mean[k] += block.outcome(r)[k];
  }
  for (double& m : mean) m /= static_cast<double>(rows.size());
  double s = 0.0;
  for (std::size_t r : rows) {
    for (std::size_t k = 0; k < sd; ++k) {
      const double d = block.outcome(r)[k] - mean[k];
      s += d * d;
    }
  }
  return s;
}

}  // namespace iac
