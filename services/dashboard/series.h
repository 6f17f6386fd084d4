// A bounded time series for the dashboard (docs/dashboard.md, "Bounds"):
// points (x, y...) stamped with the board's revision when they were added.
// When it holds `capacity` points it drops every other one and keeps only
// every stride-th point offered from then on (the stride doubles), so a long
// run is downsampled evenly and memory stays at most `capacity` points.
#pragma once

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

namespace iac::dashboard {

class Series {
 public:
  explicit Series(std::size_t capacity = 400) : capacity_(capacity < 2 ? 2 : capacity) {}

  // Offers a point at revision `rev`; kept or skipped by the stride.
  void Add(std::uint64_t rev, double x, std::vector<double> ys);

  // The points added after revision `since` as [[x, y...], ...]; every point
  // (and "full": true) when the series was compacted after `since`, so that
  // a client replaces what it holds instead of appending.
  nlohmann::json Since(std::uint64_t since) const;
  // True if anything changed after revision `since`.
  bool ChangedSince(std::uint64_t since) const { return last_rev_ > since; }

  std::size_t size() const { return points_.size(); }
  std::size_t stride() const { return stride_; }

 private:
  struct Point {
    std::uint64_t rev;
    double x;
    std::vector<double> ys;
  };
  void Compact(std::uint64_t rev);

  std::size_t capacity_;
  std::size_t stride_ = 1;
  std::uint64_t offered_ = 0;    // points offered so far; offer k is kept iff k % stride_ == 0
  std::uint64_t compacted_ = 0;  // revision of the last compaction (0: never)
  std::uint64_t last_rev_ = 0;   // revision of the last change
  std::vector<Point> points_;
};

}  // namespace iac::dashboard
