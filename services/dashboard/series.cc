#include "services/dashboard/series.h"

namespace iac::dashboard {

void Series::Add(std::uint64_t rev, double x, std::vector<double> ys) {
  if (offered_++ % stride_ != 0) return;
  points_.push_back({rev, x, std::move(ys)});
  last_rev_ = rev;
  if (points_.size() >= capacity_) Compact(rev);
}

void Series::Compact(std::uint64_t rev) {
  std::size_t kept = 0;
  for (std::size_t i = 0; i < points_.size(); i += 2) points_[kept++] = std::move(points_[i]);
  points_.resize(kept);
  // Offer k was kept iff k % stride_ == 0, so the even positions are the
  // offers that are multiples of the doubled stride, and so are the next ones.
  stride_ *= 2;
  compacted_ = rev;
}

nlohmann::json Series::Since(std::uint64_t since) const {
  const bool full = compacted_ > since;
  nlohmann::json pts = nlohmann::json::array();
  for (const Point& p : points_) {
    if (!full && p.rev <= since) continue;
    nlohmann::json row = nlohmann::json::array({p.x});
    for (double y : p.ys) row.push_back(y);
    pts.push_back(std::move(row));
  }
  return {{"full", full}, {"points", std::move(pts)}};
}

}  // namespace iac::dashboard
