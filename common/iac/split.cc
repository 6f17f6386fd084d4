#include "common/iac/split.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

namespace iac {

namespace {

// One run of FindBestCut: the block's centred outputs, then every dimension
// sorted and scanned for its cheapest cut.
class CutSearch {
 public:
  CutSearch(const ExemplarBlock& block, std::size_t min_child, SplitScratch& scratch,
            bool balanced_ties)
      : block_(block),
        n_(block.size()),
        sd_(block.s_dim()),
        min_child_(min_child),
        balanced_ties_(balanced_ties),
        scratch_(scratch),
        left_(sd_) {}

  CutChoice Run() {
    CentreOutcomes();
    tie_ = 1e-12 * (1.0 + total_sq_);
    scratch_.order.resize(n_);
    for (std::uint32_t j = 0; j < block_.sm_dim(); ++j) {
      SortRows(j);
      ScanCuts(j);
    }
    return best_;
  }

 private:
  // Centres the outputs first: SSE = Σ||y||² − ||Σy||²/n loses precision
  // when the mean is far from zero. Fills scratch.centred, total_sq_ and
  // total_ (Σ of the centred rows, 0 up to rounding: the right side's sum is
  // minus the left's).
  void CentreOutcomes() {
    std::vector<double> mean(sd_, 0.0);
    for (std::size_t i = 0; i < n_; ++i) {
      const auto y = block_.outcome(i);
      for (std::size_t k = 0; k < sd_; ++k) mean[k] += y[k];
    }
    for (double& m : mean) m /= static_cast<double>(n_);
    scratch_.centred.resize(n_ * sd_);
    for (std::size_t i = 0; i < n_; ++i) {
      const auto y = block_.outcome(i);
      for (std::size_t k = 0; k < sd_; ++k) {
        const double c = y[k] - mean[k];
        scratch_.centred[i * sd_ + k] = c;
        total_sq_ += c * c;
      }
    }
    total_.assign(sd_, 0.0);
    for (std::size_t i = 0; i < n_; ++i) {
      for (std::size_t k = 0; k < sd_; ++k) total_[k] += scratch_.centred[i * sd_ + k];
    }
  }

  // Puts into scratch.order the rows sorted by (SM[j], row), with one 64-bit
  // key per row, value bits mapped to an unsigned order (−0 taken as +0, so
  // equal floats tie and go by row): the same order as comparing (value,
  // row), several times faster than an indirect comparator.
  void SortRows(std::uint32_t j) {
    const float* base = block_.data() + j;
    const std::size_t stride = block_.stride();
    scratch_.keys.resize(n_);
    for (std::uint32_t i = 0; i < n_; ++i) {
      float x = base[i * stride];
      if (x == 0.0f) x = 0.0f;
      std::uint32_t u;
      std::memcpy(&u, &x, sizeof u);
      u = (u & 0x80000000u) ? ~u : (u | 0x80000000u);
      scratch_.keys[i] = (static_cast<std::uint64_t>(u) << 32) | i;
    }
    std::sort(scratch_.keys.begin(), scratch_.keys.end());
    for (std::size_t i = 0; i < n_; ++i) {
      scratch_.order[i] = static_cast<std::uint32_t>(scratch_.keys[i] & 0xFFFFFFFFu);
    }
  }

  // SSE(left) + SSE(right) for the first nl sorted rows on the left, from
  // left_ (their centred sum) and left_sq (their Σ||y||²).
  double CutCost(std::size_t nl, double left_sq) const {
    const std::size_t nr = n_ - nl;
    double l2 = 0.0, r2 = 0.0;
    for (std::size_t k = 0; k < sd_; ++k) {
      const double rk = total_[k] - left_[k];
      l2 += left_[k] * left_[k];
      r2 += rk * rk;
    }
    return (left_sq - l2 / static_cast<double>(nl)) +
           ((total_sq_ - left_sq) - r2 / static_cast<double>(nr));
  }

  // Every cut between consecutive distinct values of dimension j (rows in
  // scratch.order) that leaves min_child rows each side; keeps the cheapest
  // in best_.
  void ScanCuts(std::uint32_t j) {
    const float* base = block_.data() + j;
    const std::size_t stride = block_.stride();
    std::fill(left_.begin(), left_.end(), 0.0);
    double left_sq = 0.0;
    for (std::size_t i = 0; i + 1 < n_; ++i) {
      const std::uint32_t r = scratch_.order[i];
      const double* y = &scratch_.centred[r * sd_];
      for (std::size_t k = 0; k < sd_; ++k) {
        left_[k] += y[k];
        left_sq += y[k] * y[k];
      }
      const std::size_t nl = i + 1, nr = n_ - nl;
      if (nl < min_child_ || nr < min_child_) continue;
      const float x0 = base[r * stride];
      const float x1 = base[scratch_.order[i + 1] * stride];
      if (!(x0 < x1)) continue;  // no cut between equal values
      Offer(j, x0, x1, nl, CutCost(nl, left_sq));
    }
  }

  // Keeps the cut between x0 and x1 if it is cheaper than the best so far.
  // Costs within a relative 1e-12 are ties, kept by the earlier cut, so
  // rounding noise does not decide between mathematically equal cuts.
  // With balanced_ties_, a tie replaces the best if its smaller side is
  // larger; the best's cost stays the lowest of the tied costs.
  void Offer(std::uint32_t j, float x0, float x1, std::size_t nl, double cost) {
    double kept_cost = cost;
    if (best_.found && !(cost < best_.cost - tie_)) {
      if (!balanced_ties_ || !(cost <= best_.cost + tie_)) return;
      const std::size_t l = best_.left_count;
      if (!(std::min(nl, n_ - nl) > std::min(l, n_ - l))) return;
      kept_cost = std::min(cost, best_.cost);
    }
    best_.found = true;
    best_.dim = j;
    // The midpoint of two distinct floats, in double, lies strictly between
    // them, so no row sits on the cut.
    best_.cut = 0.5 * (static_cast<double>(x0) + static_cast<double>(x1));
    best_.cost = kept_cost;
    best_.left_count = nl;
  }

  const ExemplarBlock& block_;
  const std::size_t n_, sd_, min_child_;
  const bool balanced_ties_;
  SplitScratch& scratch_;
  std::vector<double> total_;  // Σ of the centred rows
  double total_sq_ = 0.0;      // Σ ||centred row||²
  double tie_ = 0.0;           // costs closer than this are equal
  std::vector<double> left_;   // Σ of the centred rows left of the cut
  CutChoice best_;
};

}  // namespace

CutChoice FindBestCut(const ExemplarBlock& block, std::size_t min_child, SplitScratch& scratch,
                      bool balanced_ties) {
  min_child = std::max<std::size_t>(min_child, 1);
  if (block.size() < 2 * min_child) return CutChoice{};
  return CutSearch(block, min_child, scratch, balanced_ties).Run();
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
