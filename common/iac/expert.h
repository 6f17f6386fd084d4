// The experts of paper §4.4: one learning machine per region, trained on that
// region's exemplars only, predicting S(t+1) from SM(t). Distances are taken on
// SM normalised by the world's declared ranges.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "common/iac/exemplars.h"
#include "common/iac/params.h"
#include "common/iac/spec.h"

namespace iac {

// Squared distance on SM normalised by the declared ranges:
// Σ_j ((a_j − b_j) / (hi_j − lo_j))².
class Metric {
 public:
  explicit Metric(const WorldSpec& spec);
  explicit Metric(std::vector<float> weights) : weights_(std::move(weights)) {}
  float Distance(const float* a, const float* b) const {
    float d = 0.0f;
    for (std::size_t j = 0; j < weights_.size(); ++j) {
      const float x = a[j] - b[j];
      d += weights_[j] * x * x;
    }
    return d;
  }
  std::size_t dim() const { return weights_.size(); }
  // Index of the row of `block` nearest to `q` (the first of equal ones);
  // the block must not be empty. Unrolled for SM dimensions up to 8.
  std::size_t Nearest(const ExemplarBlock& block, const float* q) const;

 private:
  std::vector<float> weights_;  // 1 / range²
};

// The learning machine of one region. Memory-based experts keep no state of
// their own (the expert *is* the set of exemplars, footnote 3); the hooks let
// a trained model keep up with its region's exemplars.
class Expert {
 public:
  virtual ~Expert() = default;
  // Called after `block` gained one exemplar (its last row).
  virtual void Learn(const ExemplarBlock& block) { (void)block; }
  // Called once a region has been created by a split, with the exemplars it
  // inherited: a fresh expert is trained on them.
  virtual void Rebuild(const ExemplarBlock& block) { (void)block; }
  // Writes the predicted S(t+1) for `sm` into `out`; with no exemplar the
  // prediction is `fallback` (the middle of the declared sensor ranges).
  virtual void Predict(const ExemplarBlock& block, std::span<const float> sm,
                       std::span<float> out) const = 0;
};

// Makes the experts of one learner; shares the metric and parameters.
class ExpertFactory {
 public:
  // `params` must be valid (Invalid(params) empty), else the process aborts.
  ExpertFactory(const ExpertParams& params, const WorldSpec& spec);
  std::unique_ptr<Expert> Make() const;
  const Metric& metric() const { return metric_; }
  const ExpertParams& params() const { return params_; }

 private:
  ExpertParams params_;
  Metric metric_;
  std::vector<float> fallback_;
  std::vector<float> out_lo_, out_hi_;
};

// The k rows of `block` nearest to `sm` under `metric`, nearest first; ties go
// to the older row. Exposed for the tests' linear-scan oracle.
std::vector<std::size_t> NearestRows(const ExemplarBlock& block, const Metric& metric,
                                     std::span<const float> sm, std::size_t k);

}  // namespace iac
