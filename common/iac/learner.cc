#include "common/iac/learner.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "common/iac/step.h"

namespace iac {

Learner::Learner(const WorldSpec& spec, const ExpertParams& expert, const RegionParams& regions,
                 const ProgressParams& progress)
    : spec_(spec), region_params_(regions), experts_(expert, spec), assessor_(progress) {
  spec_.Validate();
  AssertValid(Invalid(regions), "regions");  // expert and progress: in their own constructors
  regions_.emplace_back();
  regions_[0].block = ExemplarBlock(spec_.sm_dim(), spec_.sensor_dim());
  regions_[0].expert = experts_.Make();
  regions_[0].outcome_sum.assign(spec_.sensor_dim(), 0.0);
  if (expert.monolithic) {
    global_ = std::make_unique<Region>();
    global_->block = ExemplarBlock(spec_.sm_dim(), spec_.sensor_dim());
    global_->expert = experts_.Make();
  }
  prediction_.resize(spec_.sensor_dim());
  RefreshOutcome(0);
}

Learner::~Learner() = default;

void Learner::CheckSm(std::span<const float> sm) const {
  if (sm.size() != spec_.sm_dim()) {
    throw std::invalid_argument("SM(t) has " + std::to_string(sm.size()) + " values, world '" +
                                spec_.name + "' declares " + std::to_string(spec_.sm_dim()));
  }
  spec_.CheckAction(sm.first(spec_.motor_dim()));
  spec_.CheckSensors(sm.subspan(spec_.motor_dim()));
}

void Learner::CheckExemplar(std::span<const float> sm, std::span<const float> s_next) const {
  CheckSm(sm);
  if (s_next.size() != spec_.sensor_dim()) {
    throw std::invalid_argument("S(t+1) has " + std::to_string(s_next.size()) + " values, world '" +
                                spec_.name + "' declares " + std::to_string(spec_.sensor_dim()) +
                                " sensors");
  }
  spec_.CheckSensors(s_next);
}

void Learner::Predict(std::span<const float> sm, std::span<float> out) const {
  CheckSm(sm);
  if (out.size() != spec_.sensor_dim()) {
    throw std::invalid_argument("prediction buffer has " + std::to_string(out.size()) +
                                " values, world declares " + std::to_string(spec_.sensor_dim()) +
                                " sensors");
  }
  PredictUnchecked(partition_.Locate(sm), sm, out);
}

void Learner::PredictUnchecked(RegionId id, std::span<const float> sm, std::span<float> out) const {
  if (global_) {
    global_->expert->Predict(global_->block, sm, out);
  } else {
    const Region& r = regions_[id];
    r.expert->Predict(r.block, sm, out);
  }
}

LearnResult Learner::Learn(std::span<const float> sm, std::span<const float> s_next,
                           std::uint64_t step) {
  CheckExemplar(sm, s_next);
  LearnResult result;
  result.region = partition_.Locate(sm);
  if (!Holds(result.region) && !global_) {
    throw std::logic_error("exemplar of step " + std::to_string(step) + " in region " +
                           std::to_string(result.region) + ", which this learner does not hold");
  }
  PredictUnchecked(result.region, sm, prediction_);
  double e = 0.0;
  for (std::size_t k = 0; k < s_next.size(); ++k) {
    const double d = static_cast<double>(s_next[k]) - prediction_[k];
    e += d * d;
  }
  result.error = e;
  Insert(result.region, sm, s_next);
  Region& r = regions_[result.region];
  if (r.block.size() > region_params_.split_threshold && r.block.size() >= r.retry_at) {
    result.split = MaybeSplit(result.region, step);
  }
  // The step's learning progress: the error in the region's list, then the
  // split (RecordProgress is the assessor service's code too).
  for (const ProgressUpdate& u : RecordProgress(assessor_, result.region, e, result.split)) {
    SetProgress(table_.Mutable(u.region), u);
  }
  const RegionValue& v = table_.at(result.region);
  result.progress = v.progress;
  result.mean_error = v.mean_error;
  return result;
}

void Learner::Insert(RegionId id, std::span<const float> sm, std::span<const float> s_next) {
  Region& r = regions_[id];
  r.block.Append(sm, s_next);
  for (std::size_t k = 0; k < s_next.size(); ++k) r.outcome_sum[k] += s_next[k];
  r.expert->Learn(r.block);
  if (global_) {
    global_->block.Append(sm, s_next);
    global_->expert->Learn(global_->block);
  }
  ++exemplar_count_;
  RefreshOutcome(id);
}

std::optional<SplitEvent> Learner::MaybeSplit(RegionId id, std::uint64_t step) {
  const CutChoice cut = FindBestCut(regions_[id].block, region_params_.min_child_size, scratch_,
                                    region_params_.balanced_ties);
  if (!cut.found) {
    // Every SM value is equal on every dimension (or min_child_size cannot
    // be met): try again once the region has doubled, not at every exemplar.
    regions_[id].retry_at = 2 * regions_[id].block.size();
    return std::nullopt;
  }
  SplitEvent ev;
  ev.step = step;
  ev.parent = id;
  ev.left = next_left_.value_or(static_cast<RegionId>(regions_.size()));
  ev.right = ev.left + 1;
  next_left_.reset();
  ev.dim = cut.dim;
  ev.cut = cut.cut;
  ev.left_count = static_cast<std::uint32_t>(cut.left_count);
  ev.right_count = static_cast<std::uint32_t>(regions_[id].block.size() - cut.left_count);

  if (regions_.size() <= ev.right) regions_.resize(ev.right + 1);
  Region& parent = regions_[id];
  Region& left = regions_[ev.left];
  Region& right = regions_[ev.right];
  left.block = ExemplarBlock(spec_.sm_dim(), spec_.sensor_dim());
  right.block = ExemplarBlock(spec_.sm_dim(), spec_.sensor_dim());
  left.outcome_sum.assign(spec_.sensor_dim(), 0.0);
  right.outcome_sum.assign(spec_.sensor_dim(), 0.0);
  left.block.Reserve(ev.left_count);
  right.block.Reserve(ev.right_count);
  for (std::size_t i = 0; i < parent.block.size(); ++i) {
    const bool below = static_cast<double>(parent.block.sm(i)[cut.dim]) < cut.cut;
    Region& child = below ? left : right;
    child.block.AppendRow(parent.block, i);
    const auto y = parent.block.outcome(i);
    for (std::size_t k = 0; k < y.size(); ++k) child.outcome_sum[k] += y[k];
  }
  left.expert = experts_.Make();
  right.expert = experts_.Make();
  left.expert->Rebuild(left.block);
  right.expert->Rebuild(right.block);
  parent.block.Release();
  parent.expert.reset();
  std::vector<double>().swap(parent.outcome_sum);

  partition_.Apply(ev);
  RefreshOutcome(ev.left);
  RefreshOutcome(ev.right);
  return ev;
}

bool Learner::Holds(RegionId id) const {
  return id < regions_.size() && regions_[id].expert != nullptr;
}

std::size_t Learner::held_leaves() const {
  std::size_t n = 0;
  for (const Region& r : regions_) n += r.expert != nullptr;
  return n;
}

bool Learner::SearchesSplitNext(RegionId id) const {
  const Region& r = regions_.at(id);
  const std::size_t n = r.block.size() + 1;
  return n > region_params_.split_threshold && n >= r.retry_at;
}

void Learner::ApplyRemoteSplit(const SplitEvent& split) {
  if (Holds(split.parent)) {
    throw std::invalid_argument("region " + std::to_string(split.parent) +
                                " is held here, so only this learner splits it");
  }
  if (split.right != split.left + 1 || split.left == 0) {
    throw std::invalid_argument("split of region " + std::to_string(split.parent) + " into " +
                                std::to_string(split.left) + " and " + std::to_string(split.right) +
                                ": a split makes two new ids in a row");
  }
  partition_.Apply(split);  // throws for a parent that is not a leaf, or ids in use
  if (regions_.size() <= split.right) regions_.resize(split.right + 1);
}

Learner::RegionState Learner::State(RegionId id) const {
  if (!Holds(id) || global_) {
    throw std::invalid_argument("region " + std::to_string(id) + " is not held here");
  }
  const Region& r = regions_[id];
  RegionState out;
  out.region = id;
  out.rows.assign(r.block.data(), r.block.data() + r.block.size() * r.block.stride());
  out.errors = assessor_.at(id).state();
  out.retry_at = r.retry_at;
  return out;
}

Learner::RegionState Learner::Release(RegionId id) {
  RegionState out = State(id);
  assessor_.Drop(id);
  exemplar_count_ -= regions_[id].block.size();
  regions_[id] = Region{};
  return out;
}

void Learner::Adopt(RegionState state) {
  const RegionId id = state.region;
  if (!partition_.Contains(id) || !partition_.IsLeaf(id) || Holds(id) || global_) {
    throw std::invalid_argument("region " + std::to_string(id) + " cannot be adopted here");
  }
  const std::size_t stride = spec_.sm_dim() + spec_.sensor_dim();
  if (state.rows.size() % stride != 0) {
    throw std::invalid_argument("region " + std::to_string(id) + ": " +
                                std::to_string(state.rows.size()) +
                                " values are no whole number of exemplars");
  }
  const ProgressParams& pp = assessor_.params();
  ErrorWindow list = ErrorWindow::FromState(pp.smoothing, pp.window, std::move(state.errors));
  Region& r = regions_[id];
  r.block = ExemplarBlock(spec_.sm_dim(), spec_.sensor_dim());
  r.outcome_sum.assign(spec_.sensor_dim(), 0.0);
  const std::size_t n = state.rows.size() / stride;
  r.block.Reserve(n);
  const std::span<const float> rows(state.rows);
  for (std::size_t i = 0; i < n; ++i) {
    const auto row = rows.subspan(i * stride, stride);
    r.block.Append(row.first(spec_.sm_dim()), row.subspan(spec_.sm_dim()));
    for (std::size_t k = 0; k < spec_.sensor_dim(); ++k)
      r.outcome_sum[k] += row[spec_.sm_dim() + k];
  }
  r.expert = experts_.Make();
  r.expert->Rebuild(r.block);
  r.retry_at = state.retry_at;
  exemplar_count_ += n;
  SetProgress(table_.Mutable(id),
              ProgressUpdate{id, list.progress(), list.mean_error(), list.count()});
  assessor_.Adopt(id, std::move(list));
  RefreshOutcome(id);
}

void Learner::RefreshOutcome(RegionId id) {
  RegionValue& v = table_.Mutable(id);
  const Region& r = regions_[id];
  v.mean_outcome.assign(spec_.sensor_dim(), 0.0f);
  const std::size_t n = r.block.size();
  if (n == 0) return;
  for (std::size_t k = 0; k < v.mean_outcome.size(); ++k) {
    v.mean_outcome[k] = static_cast<float>(r.outcome_sum[k] / static_cast<double>(n));
  }
}

std::size_t Learner::MemoryBytes() const {
  std::size_t bytes = partition_.MemoryBytes() + regions_.capacity() * sizeof(Region);
  for (const Region& r : regions_) {
    bytes += r.block.MemoryBytes();
    if (r.expert) bytes += 32;
  }
  if (global_) bytes += global_->block.MemoryBytes();
  const std::size_t list_bytes =
      (assessor_.params().smoothing + assessor_.params().window + 1) * sizeof(double) + 96;
  bytes += partition_.leaf_count() * list_bytes;
  bytes += table_.size() * (sizeof(RegionValue) + spec_.sensor_dim() * sizeof(float));
  return bytes;
}

}  // namespace iac

namespace iac {

void MakeOutcome(const Learner& learner, const LearnResult& r, std::uint64_t step,
                 StepOutcome& out) {
  out.step = step;
  out.region = r.region;
  out.error = r.error;
  out.split = r.split;
  out.updates.resize(r.split ? 3 : 1);
  auto set = [&](std::size_t i, RegionId id) {
    const RegionValue& v = learner.table().at(id);
    out.updates[i].value = ProgressUpdate{id, v.progress, v.mean_error, v.errors};
    out.updates[i].mean_outcome.assign(v.mean_outcome.begin(), v.mean_outcome.end());
  };
  set(0, r.region);
  if (r.split) {
    set(1, r.split->left);
    set(2, r.split->right);
  }
}

StepOutcome MakeOutcome(const Learner& learner, const LearnResult& r, std::uint64_t step) {
  StepOutcome o;
  MakeOutcome(learner, r, step, o);
  return o;
}

}  // namespace iac
