#include "common/iac/expert.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace iac {

Metric::Metric(const WorldSpec& spec) {
  weights_.resize(spec.sm_dim());
  for (std::size_t j = 0; j < spec.sm_dim(); ++j) {
    const double range = spec.sm_hi(j) - spec.sm_lo(j);
    weights_[j] = static_cast<float>(1.0 / (range * range));
  }
}

namespace {

template <std::size_t D>
std::size_t NearestFixed(const float* data, std::size_t n, std::size_t stride, const float* w,
                         const float* q) {
  std::size_t best = 0;
  float best_d = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const float* r = data + i * stride;
    float d = 0.0f;
    for (std::size_t j = 0; j < D; ++j) {
      const float x = r[j] - q[j];
      d += w[j] * x * x;
    }
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

}  // namespace

std::size_t Metric::Nearest(const ExemplarBlock& block, const float* q) const {
  const float* w = weights_.data();
  const std::size_t n = block.size(), stride = block.stride();
  switch (weights_.size()) {
    case 1:
      return NearestFixed<1>(block.data(), n, stride, w, q);
    case 2:
      return NearestFixed<2>(block.data(), n, stride, w, q);
    case 3:
      return NearestFixed<3>(block.data(), n, stride, w, q);
    case 4:
      return NearestFixed<4>(block.data(), n, stride, w, q);
    case 5:
      return NearestFixed<5>(block.data(), n, stride, w, q);
    case 6:
      return NearestFixed<6>(block.data(), n, stride, w, q);
    case 7:
      return NearestFixed<7>(block.data(), n, stride, w, q);
    case 8:
      return NearestFixed<8>(block.data(), n, stride, w, q);
    default:
      break;
  }
  std::size_t best = 0;
  float best_d = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const float d = Distance(block.row(i), q);
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

std::vector<std::size_t> NearestRows(const ExemplarBlock& block, const Metric& metric,
                                     std::span<const float> sm, std::size_t k) {
  k = std::min(k, block.size());
  // A small sorted list of the best k (k is small): insertion keeps ties in
  // row order because a new row must be strictly nearer to move up.
  std::vector<std::pair<float, std::size_t>> best;
  best.reserve(k + 1);
  for (std::size_t i = 0; i < block.size(); ++i) {
    const float d = metric.Distance(block.row(i), sm.data());
    if (best.size() == k && !(d < best.back().first)) continue;
    auto pos = std::upper_bound(best.begin(), best.end(), d,
                                [](float v, const auto& e) { return v < e.first; });
    best.insert(pos, {d, i});
    if (best.size() > k) best.pop_back();
  }
  std::vector<std::size_t> out(best.size());
  for (std::size_t i = 0; i < best.size(); ++i) out[i] = best[i].second;
  return out;
}

namespace {

class NearestNeighbourExpert final : public Expert {
 public:
  NearestNeighbourExpert(const Metric& metric, const std::vector<float>& fallback)
      : metric_(metric), fallback_(fallback) {}
  void Predict(const ExemplarBlock& block, std::span<const float> sm,
               std::span<float> out) const override {
    if (block.empty()) {
      std::copy(fallback_.begin(), fallback_.end(), out.begin());
      return;
    }
    const auto y = block.outcome(metric_.Nearest(block, sm.data()));
    std::copy(y.begin(), y.end(), out.begin());
  }

 private:
  const Metric& metric_;
  const std::vector<float>& fallback_;
};

class KnnExpert final : public Expert {
 public:
  KnnExpert(const Metric& metric, const std::vector<float>& fallback, std::size_t k)
      : metric_(metric), fallback_(fallback), k_(k) {}
  void Predict(const ExemplarBlock& block, std::span<const float> sm,
               std::span<float> out) const override {
    if (block.empty()) {
      std::copy(fallback_.begin(), fallback_.end(), out.begin());
      return;
    }
    const auto rows = NearestRows(block, metric_, sm, k_);
    for (std::size_t k = 0; k < out.size(); ++k) {
      double s = 0.0;
      for (std::size_t r : rows) s += block.outcome(r)[k];
      out[k] = static_cast<float>(s / static_cast<double>(rows.size()));
    }
  }

 private:
  const Metric& metric_;
  const std::vector<float>& fallback_;
  std::size_t k_;
};

// Locally weighted linear regression on the k nearest exemplars: Gaussian
// weights with a bandwidth equal to the k-th neighbour's distance, an affine
// model centred on the query, ridge on the slopes only; the prediction is the
// intercept, clamped to the declared sensor ranges.
class LwrExpert final : public Expert {
 public:
  LwrExpert(const Metric& metric, const std::vector<float>& fallback, std::size_t k, double ridge,
            const std::vector<float>& lo, const std::vector<float>& hi)
      : metric_(metric), fallback_(fallback), k_(k), ridge_(ridge), lo_(lo), hi_(hi) {}
  void Predict(const ExemplarBlock& block, std::span<const float> sm,
               std::span<float> out) const override {
    if (block.empty()) {
      std::copy(fallback_.begin(), fallback_.end(), out.begin());
      return;
    }
    const auto rows = NearestRows(block, metric_, sm, k_);
    const std::size_t d = block.sm_dim();
    const std::size_t m = rows.size();
    const auto p = static_cast<Eigen::Index>(d + 1);
    const double h2 =
        std::max(static_cast<double>(metric_.Distance(block.row(rows.back()), sm.data())), 1e-12);
    Eigen::MatrixXd x(static_cast<Eigen::Index>(m), p);
    Eigen::MatrixXd y(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(block.s_dim()));
    Eigen::VectorXd w(static_cast<Eigen::Index>(m));
    for (std::size_t i = 0; i < m; ++i) {
      const auto r = rows[i];
      const auto ii = static_cast<Eigen::Index>(i);
      const double dist = metric_.Distance(block.row(r), sm.data());
      w(ii) = std::exp(-dist / h2);
      x(ii, 0) = 1.0;
      for (std::size_t j = 0; j < d; ++j) {
        x(ii, static_cast<Eigen::Index>(j + 1)) = static_cast<double>(block.sm(r)[j]) - sm[j];
      }
      for (std::size_t k = 0; k < block.s_dim(); ++k) {
        y(ii, static_cast<Eigen::Index>(k)) = block.outcome(r)[k];
      }
    }
    Eigen::MatrixXd a = x.transpose() * w.asDiagonal() * x;
    for (Eigen::Index j = 1; j < p; ++j) a(j, j) += ridge_ + 1e-9;
    const Eigen::MatrixXd b = x.transpose() * w.asDiagonal() * y;
    const Eigen::MatrixXd beta = a.ldlt().solve(b);
    for (std::size_t k = 0; k < out.size(); ++k) {
      double v = beta(0, static_cast<Eigen::Index>(k));
      if (!std::isfinite(v)) v = fallback_[k];
      out[k] = std::clamp(static_cast<float>(v), lo_[k], hi_[k]);
    }
  }

 private:
  const Metric& metric_;
  const std::vector<float>& fallback_;
  std::size_t k_;
  double ridge_;
  const std::vector<float>& lo_;
  const std::vector<float>& hi_;
};

}  // namespace

ExpertFactory::ExpertFactory(const ExpertParams& params, const WorldSpec& spec)
    : params_(params), metric_(spec) {
  AssertValid(Invalid(params), "expert");
  for (const Channel& c : spec.sensors) {
    fallback_.push_back(static_cast<float>(0.5 * (c.lo + c.hi)));
    out_lo_.push_back(static_cast<float>(c.lo));
    out_hi_.push_back(static_cast<float>(c.hi));
  }
}

std::unique_ptr<Expert> ExpertFactory::Make() const {
  switch (params_.kind) {
    case ExpertKind::kNearestNeighbour:
      return std::make_unique<NearestNeighbourExpert>(metric_, fallback_);
    case ExpertKind::kKnn:
      return std::make_unique<KnnExpert>(metric_, fallback_, params_.k);
    case ExpertKind::kLwr:
      return std::make_unique<LwrExpert>(metric_, fallback_, params_.k, params_.lwr_ridge, out_lo_,
                                         out_hi_);
  }
  return nullptr;
}

}  // namespace iac
