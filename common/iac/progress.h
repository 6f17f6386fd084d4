// Learning progress in each region (paper §4.5): the list of a region's
// prediction errors, smoothed over θ+1 errors, and the decrease of that mean
// over a window of τ errors. O(1) work per error.
#pragma once

#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "common/iac/params.h"
#include "common/iac/partition.h"

namespace iac {

// The tail of a region's error list that learning progress needs: the last
// θ+τ+1 errors, with running sums of the two means.
class ErrorWindow {
 public:
  ErrorWindow(std::size_t smoothing, std::size_t window);

  // Appends e_n(t+1) (region-local time).
  void Push(double error);

  // Errors recorded so far, inherited ones included.
  std::uint64_t count() const { return count_; }
  // ⟨e_n(t+1)⟩: mean of the last θ+1 errors, or of all of them while fewer
  // are recorded; 0 for an empty list.
  double mean_error() const;
  // LP = ⟨e_n(t+1−τ)⟩ − ⟨e_n(t+1)⟩, signed (eq. 1-2). While the list holds
  // fewer than θ+τ+1 errors the older mean is not defined and LP is 0.
  double progress() const;
  // The last min(count, θ+τ+1) errors, oldest first.
  std::vector<double> Tail() const;

  std::size_t smoothing() const { return smoothing_; }
  std::size_t window() const { return window_; }

  // Everything the window holds, exactly (a region handed to another
  // predictor instance goes on with the same sums, bit for bit).
  struct State {
    std::vector<double> ring;  // as stored: error n lives at n % (θ+τ+1)
    std::uint64_t count = 0;
    double recent_sum = 0.0;
    double older_sum = 0.0;
  };
  State state() const { return State{ring_, count_, recent_sum_, older_sum_}; }
  // The window whose state() is `s`; throws std::invalid_argument if `s`
  // cannot be one of a window of these sizes.
  static ErrorWindow FromState(std::size_t smoothing, std::size_t window, State s);

  bool operator==(const ErrorWindow& o) const { return Tail() == o.Tail() && count_ == o.count_; }

 private:
  double at_back(std::size_t back) const;  // error `back` places before the newest (0 = newest)
  void Recompute();

  std::size_t smoothing_;
  std::size_t window_;
  std::vector<double> ring_;  // capacity θ+τ+1
  std::uint64_t count_ = 0;
  double recent_sum_ = 0.0;  // sum of the last θ+1
  double older_sum_ = 0.0;   // sum of the θ+1 ending τ before the newest
};

// What a selector needs to know of each region: its latest learning progress
// (eq. 4), its mean error (for MAX) and its mean outcome (for extrinsic
// rewards). Indexed by region id.
struct RegionValue {
  double progress = 0.0;
  double mean_error = 0.0;
  std::uint64_t errors = 0;         // length of the region's error list
  std::vector<float> mean_outcome;  // mean S(t+1) of the region's exemplars
};

class ProgressTable {
 public:
  const RegionValue& at(RegionId id) const { return id < values_.size() ? values_[id] : empty_; }
  RegionValue& Mutable(RegionId id) {
    if (id >= values_.size()) values_.resize(static_cast<std::size_t>(id) + 1);
    return values_[id];
  }
  std::size_t size() const { return values_.size(); }

 private:
  std::vector<RegionValue> values_;
  RegionValue empty_;
};

// The learning-progress assessor: one error list per leaf region, inherited
// by both children at a split.
class ProgressAssessor {
 public:
  // `params` must be valid (Invalid(params) empty), else the process aborts.
  explicit ProgressAssessor(const ProgressParams& params, RegionId root = 0);

  // Records the error of a prediction made in `region`; returns its list.
  const ErrorWindow& Record(RegionId region, double error);
  // Gives both children a copy of the parent's list, and drops the parent's.
  void Split(const SplitEvent& split);

  // Throws std::invalid_argument for a region that is not a current leaf.
  const ErrorWindow& at(RegionId region) const;
  // Takes the list of a leaf that another process now keeps, and gives one
  // back (predictor shards, docs/distribution.md). Throw std::invalid_argument
  // for an unknown region, or one that already has a list.
  ErrorWindow Drop(RegionId region);
  void Adopt(RegionId region, ErrorWindow list);
  bool Contains(RegionId region) const { return lists_.count(region) != 0; }
  const ProgressParams& params() const { return params_; }

 private:
  ProgressParams params_;
  std::unordered_map<RegionId, ErrorWindow> lists_;
};

}  // namespace iac
