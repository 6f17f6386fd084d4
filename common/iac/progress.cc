#include "common/iac/progress.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace iac {

ErrorWindow::ErrorWindow(std::size_t smoothing, std::size_t window)
    : smoothing_(smoothing), window_(window) {
  ring_.reserve(smoothing + window + 1);
}

double ErrorWindow::at_back(std::size_t back) const {
  const std::size_t cap = smoothing_ + window_ + 1;
  const std::uint64_t pos = count_ - 1 - back;
  return ring_[static_cast<std::size_t>(pos % cap)];
}

void ErrorWindow::Push(double error) {
  const std::size_t cap = smoothing_ + window_ + 1;
  const std::size_t w = smoothing_ + 1;
  // Read what leaves the two windows before the ring slot is overwritten.
  // With n = count_ before this push: the recent window loses error n−w, the
  // older one gains error n−τ and loses error n−τ−w.
  const std::uint64_t n = count_;
  double leaves_recent = 0.0, enters_older = 0.0, leaves_older = 0.0;
  if (n >= w) leaves_recent = ring_[static_cast<std::size_t>((n - w) % cap)];
  if (n >= window_)
    enters_older = window_ == 0 ? error : ring_[static_cast<std::size_t>((n - window_) % cap)];
  if (n >= window_ + w) leaves_older = ring_[static_cast<std::size_t>((n - window_ - w) % cap)];

  if (ring_.size() < cap) {
    ring_.push_back(error);
  } else {
    ring_[static_cast<std::size_t>(n % cap)] = error;
  }
  ++count_;
  recent_sum_ += error - leaves_recent;
  if (n >= window_) older_sum_ += enters_older - leaves_older;
  // Running sums drift by rounding; recomputing once per ring turn keeps the
  // work O(1) amortised and the error bounded.
  if (count_ % cap == 0) Recompute();
}

void ErrorWindow::Recompute() {
  const std::size_t w = smoothing_ + 1;
  recent_sum_ = 0.0;
  older_sum_ = 0.0;
  const std::uint64_t n = count_;
  for (std::size_t b = 0; b < w && b < n; ++b) recent_sum_ += at_back(b);
  for (std::size_t b = window_; b < window_ + w && b < n; ++b) older_sum_ += at_back(b);
}

double ErrorWindow::mean_error() const {
  if (count_ == 0) return 0.0;
  const std::uint64_t w = std::min<std::uint64_t>(count_, smoothing_ + 1);
  return recent_sum_ / static_cast<double>(w);
}

double ErrorWindow::progress() const {
  const std::size_t w = smoothing_ + 1;
  if (count_ < w + window_) return 0.0;
  return (older_sum_ - recent_sum_) / static_cast<double>(w);
}

std::vector<double> ErrorWindow::Tail() const {
  const std::size_t cap = smoothing_ + window_ + 1;
  const std::size_t k = static_cast<std::size_t>(std::min<std::uint64_t>(count_, cap));
  std::vector<double> out(k);
  for (std::size_t i = 0; i < k; ++i) out[i] = at_back(k - 1 - i);
  return out;
}

ErrorWindow ErrorWindow::FromState(std::size_t smoothing, std::size_t window, State s) {
  const std::size_t cap = smoothing + window + 1;
  if (s.ring.size() != std::min<std::uint64_t>(s.count, cap)) {
    throw std::invalid_argument("an error window of " + std::to_string(s.count) +
                                " errors must hold " +
                                std::to_string(std::min<std::uint64_t>(s.count, cap)) +
                                ", it holds " + std::to_string(s.ring.size()));
  }
  ErrorWindow w(smoothing, window);
  w.ring_ = std::move(s.ring);
  w.ring_.reserve(cap);
  w.count_ = s.count;
  w.recent_sum_ = s.recent_sum;
  w.older_sum_ = s.older_sum;
  return w;
}

ProgressAssessor::ProgressAssessor(const ProgressParams& params, RegionId root) : params_(params) {
  AssertValid(Invalid(params), "progress");
  lists_.emplace(root, ErrorWindow(params.smoothing, params.window));
}

const ErrorWindow& ProgressAssessor::Record(RegionId region, double error) {
  auto it = lists_.find(region);
  if (it == lists_.end()) {
    throw std::invalid_argument("error recorded for region " + std::to_string(region) +
                                ", which is not a leaf region");
  }
  it->second.Push(error);
  return it->second;
}

void ProgressAssessor::Split(const SplitEvent& split) {
  auto it = lists_.find(split.parent);
  if (it == lists_.end()) {
    throw std::invalid_argument("split of region " + std::to_string(split.parent) +
                                ", which is not a leaf region");
  }
  if (lists_.count(split.left) || lists_.count(split.right)) {
    throw std::invalid_argument("split of region " + std::to_string(split.parent) +
                                " names child ids already in use");
  }
  ErrorWindow inherited = std::move(it->second);
  lists_.erase(it);
  lists_.emplace(split.left, inherited);
  lists_.emplace(split.right, std::move(inherited));
}

ErrorWindow ProgressAssessor::Drop(RegionId region) {
  auto it = lists_.find(region);
  if (it == lists_.end()) {
    throw std::invalid_argument("region " + std::to_string(region) + " has no error list here");
  }
  ErrorWindow w = std::move(it->second);
  lists_.erase(it);
  return w;
}

void ProgressAssessor::Adopt(RegionId region, ErrorWindow list) {
  if (!lists_.emplace(region, std::move(list)).second) {
    throw std::invalid_argument("region " + std::to_string(region) + " already has an error list");
  }
}

const ErrorWindow& ProgressAssessor::at(RegionId region) const {
  auto it = lists_.find(region);
  if (it == lists_.end()) {
    throw std::invalid_argument("region " + std::to_string(region) + " is not a leaf region");
  }
  return it->second;
}

}  // namespace iac
