// iac::Learner, its snapshot half: Save() copies out everything learnt,
// Load() puts it back (common/snapshot writes it to a file).
#include <algorithm>
#include <stdexcept>
#include <string>

#include "common/iac/learner.h"

namespace iac {

namespace {

std::string RegionText(RegionId id) { return "region " + std::to_string(id); }

}  // namespace

Learner::Snapshot Learner::Save() const {
  Snapshot s;
  s.splits = partition_.splits();
  for (RegionId id = 0; id < regions_.size(); ++id) {
    const Region& r = regions_[id];
    if (!r.expert) continue;
    RegionState st;
    st.region = id;
    st.rows.assign(r.block.data(), r.block.data() + r.block.size() * r.block.stride());
    st.errors = assessor_.at(id).state();
    st.retry_at = r.retry_at;
    s.held.push_back(std::move(st));
  }
  s.table.reserve(table_.size());
  for (RegionId id = 0; id < table_.size(); ++id) s.table.push_back(table_.at(id));
  s.exemplars = exemplar_count_;
  s.next_left = next_left_;
  if (global_) {
    const ExemplarBlock& g = global_->block;
    s.monolithic_rows.assign(g.data(), g.data() + g.size() * g.stride());
  }
  return s;
}

namespace {

// The exemplar rows `rows` of `what` as a block, each row checked as Learn
// checks an exemplar.
ExemplarBlock Block(const Learner& l, const std::vector<float>& rows, const std::string& what) {
  const std::size_t sm = l.spec().sm_dim(), stride = sm + l.spec().sensor_dim();
  if (rows.size() % stride != 0) {
    throw std::invalid_argument(what + ": " + std::to_string(rows.size()) +
                                " values are no whole number of exemplars of " +
                                std::to_string(stride));
  }
  ExemplarBlock b(sm, l.spec().sensor_dim());
  b.Reserve(rows.size() / stride);
  const std::span<const float> all(rows);
  for (std::size_t i = 0; i < rows.size() / stride; ++i) {
    const auto row = all.subspan(i * stride, stride);
    try {
      l.CheckExemplar(row.first(sm), row.subspan(sm));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(what + ", exemplar " + std::to_string(i) + ": " + e.what());
    }
    b.Append(row.first(sm), row.subspan(sm));
  }
  return b;
}

}  // namespace

std::uint64_t Learner::LoadHeld(std::vector<RegionState>& held, const Partition& tree,
                                std::vector<Region>& regions, ProgressAssessor& assessor) const {
  std::uint64_t rows = 0;
  for (std::size_t i = 0; i < held.size(); ++i) {
    RegionState& st = held[i];
    const RegionId id = st.region;
    if (id >= regions.size() || !tree.Contains(id) || !tree.IsLeaf(id) ||
        (i > 0 && id <= held[i - 1].region)) {
      throw std::invalid_argument(RegionText(id) +
                                  " is held, but is no leaf of the tree or is not after " +
                                  (i > 0 ? RegionText(held[i - 1].region) : "nothing"));
    }
    Region& r = regions[id];
    r.block = Block(*this, st.rows, RegionText(id));
    r.outcome_sum.assign(spec_.sensor_dim(), 0.0);  // summed in row order, as Insert sums
    for (std::size_t j = 0; j < r.block.size(); ++j) {
      const auto y = r.block.outcome(j);
      for (std::size_t k = 0; k < y.size(); ++k) r.outcome_sum[k] += y[k];
    }
    r.expert = experts_.Make();
    r.expert->Rebuild(r.block);
    r.retry_at = st.retry_at;
    rows += r.block.size();
    const ProgressParams& pp = assessor_.params();
    try {
      assessor.Adopt(id, ErrorWindow::FromState(pp.smoothing, pp.window, std::move(st.errors)));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(RegionText(id) + ": " + e.what());
    }
  }
  return rows;
}

std::unique_ptr<Learner::Region> Learner::LoadMonolithic(const Snapshot& s) const {
  if (!global_) {
    if (s.monolithic_rows.empty()) return nullptr;
    throw std::invalid_argument("exemplars of a monolithic expert, but expert.monolithic is off");
  }
  auto global = std::make_unique<Region>();
  global->block = Block(*this, s.monolithic_rows, "the monolithic expert");
  global->expert = experts_.Make();
  global->expert->Rebuild(global->block);
  if (global->block.size() != s.exemplars) {
    throw std::invalid_argument("the monolithic expert has " +
                                std::to_string(global->block.size()) +
                                " exemplars, the held regions " + std::to_string(s.exemplars));
  }
  return global;
}

void Learner::Load(Snapshot s) {
  Partition tree;
  RegionId top = 0;
  for (const SplitEvent& e : s.splits) {
    if (e.dim >= spec_.sm_dim()) {
      throw std::invalid_argument("split of step " + std::to_string(e.step) + " cuts dimension " +
                                  std::to_string(e.dim) + ", SM has " +
                                  std::to_string(spec_.sm_dim()));
    }
    try {
      tree.Apply(e);
    } catch (const std::invalid_argument& ex) {
      throw std::invalid_argument("split of step " + std::to_string(e.step) + ": " + ex.what());
    }
    top = std::max(top, e.right);
  }
  const std::size_t n = static_cast<std::size_t>(top) + 1;  // as MaybeSplit sizes regions_
  if (s.table.size() > n) {
    throw std::invalid_argument("the progress table has " + std::to_string(s.table.size()) +
                                " regions, the tree " + std::to_string(n) + " ids");
  }
  std::vector<Region> regions(n);
  ProgressAssessor assessor(assessor_.params());
  assessor.Drop(0);
  const std::uint64_t rows = LoadHeld(s.held, tree, regions, assessor);
  if (rows != s.exemplars) {
    throw std::invalid_argument("the held regions have " + std::to_string(rows) +
                                " exemplars, the snapshot says " + std::to_string(s.exemplars));
  }
  std::unique_ptr<Region> global = LoadMonolithic(s);
  ProgressTable table;
  for (RegionId id = 0; id < s.table.size(); ++id) {
    const std::size_t m = s.table[id].mean_outcome.size();
    if (m != 0 && m != spec_.sensor_dim()) {
      throw std::invalid_argument(RegionText(id) + ": a mean outcome of " + std::to_string(m) +
                                  " values, the world has " + std::to_string(spec_.sensor_dim()) +
                                  " sensors");
    }
    table.Mutable(id) = std::move(s.table[id]);
  }
  // Everything fits: nothing below throws.
  partition_ = std::move(tree);
  regions_ = std::move(regions);
  assessor_ = std::move(assessor);
  table_ = std::move(table);
  global_ = std::move(global);
  exemplar_count_ = s.exemplars;
  next_left_ = s.next_left;
}

}  // namespace iac
