// A region's memory of exemplars (SM(t), S(t+1)) (paper §4.3), stored as
// float32 rows, contiguous per region: row i is SM(t) followed by S(t+1).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace iac {

class ExemplarBlock {
 public:
  // Rows grow by this many at a time, so that the unused capacity of a block
  // stays below kGrowRows rows (the memory target of 1.25 x raw size).
  static constexpr std::size_t kGrowRows = 16;

  ExemplarBlock() = default;
  ExemplarBlock(std::size_t sm_dim, std::size_t s_dim) : sm_dim_(sm_dim), s_dim_(s_dim) {}

  std::size_t size() const { return stride() == 0 ? 0 : data_.size() / stride(); }
  bool empty() const { return data_.empty(); }
  std::size_t sm_dim() const { return sm_dim_; }
  std::size_t s_dim() const { return s_dim_; }
  std::size_t stride() const { return sm_dim_ + s_dim_; }

  const float* row(std::size_t i) const { return data_.data() + i * stride(); }
  std::span<const float> sm(std::size_t i) const { return {row(i), sm_dim_}; }
  std::span<const float> outcome(std::size_t i) const { return {row(i) + sm_dim_, s_dim_}; }
  const float* data() const { return data_.data(); }

  // Appends one exemplar; sizes are the caller's to check.
  void Append(std::span<const float> sm, std::span<const float> s_next) {
    if (data_.size() == data_.capacity()) data_.reserve(data_.size() + kGrowRows * stride());
    data_.insert(data_.end(), sm.begin(), sm.end());
    data_.insert(data_.end(), s_next.begin(), s_next.end());
  }
  // Appends row `i` of `other` (same dimensions).
  void AppendRow(const ExemplarBlock& other, std::size_t i) {
    if (data_.size() == data_.capacity()) data_.reserve(data_.size() + kGrowRows * stride());
    data_.insert(data_.end(), other.row(i), other.row(i) + stride());
  }
  // Reserves room for `rows` rows, rounded up to whole growth steps.
  void Reserve(std::size_t rows) {
    const std::size_t r = (rows + kGrowRows - 1) / kGrowRows * kGrowRows;
    data_.reserve(r * stride());
  }
  // Frees every row and the memory behind them.
  void Release() { std::vector<float>().swap(data_); }
  // Bytes allocated for rows.
  std::size_t MemoryBytes() const { return data_.capacity() * sizeof(float); }

 private:
  std::size_t sm_dim_ = 0;
  std::size_t s_dim_ = 0;
  std::vector<float> data_;
};

}  // namespace iac
