#include "services/dashboard/board.h"

#include <algorithm>
#include <span>

#include "common/analysis/analysis.h"
#include "common/dds/convert.h"
#include "common/dds/status.h"
#include "services/tools/runner_layout.h"

namespace iac::dashboard {

using nlohmann::json;

Board::Board(BoardOptions o, std::optional<Experiment> config)
    : o_(std::move(o)), config_(std::move(config)), shares_(o_.points) {
  if (o_.share_window == 0) o_.share_window = 1;
}

bool Board::Ours(const char* run_id) {
  if (o_.run_id.empty() || dds::View(run_id) == o_.run_id) return true;
  ++refused_;
  return false;
}

void Board::OnWorldSpec(const iac_msgs_WorldSpec& m) {
  if (spec_ || !Ours(m.run_id)) return;
  try {
    spec_ = dds::ToWorldSpec(m);
  } catch (const std::exception&) {
    ++refused_;  // an inconsistent spec
    return;
  }
  world_ = std::string(dds::View(m.world));
  steps_ = m.steps;
  labeller_ = tools::LabelWorld(config_, world_);
  if (labeller_ && !labeller_->LabelNames().empty()) values_ = tools::LabelValueNames(world_);
  ++rev_;
}

void Board::OnTransition(const iac_msgs_Transition& m) {
  if (!Ours(m.run_id)) return;
  last_step_ = std::max(last_step_.value_or(0), m.step);
  ++rev_;
  if (!labeller_ || values_.empty()) return;
  const std::uint64_t w = m.step / o_.share_window;
  if (window_ && w < *window_) return;  // a window already drawn
  if (window_ && w > *window_) FlushWindow();
  if (!window_) {
    window_ = w;
    window_labels_.assign(o_.share_window, -1);
  }
  const auto sm = dds::Values(m.sm);
  const std::size_t md = labeller_->spec().motor_dim();
  std::vector<int> lab(labeller_->LabelNames().size(), -1);
  try {
    if (sm.size() >= md) labeller_->Label(sm.subspan(0, md), dds::Values(m.s_next), lab);
  } catch (const std::exception&) {
    lab[0] = -1;
  }
  window_labels_[m.step % o_.share_window] = lab[0];
  if (m.step % o_.share_window == o_.share_window - 1) FlushWindow();  // its last step
}

// The window in progress becomes one point of the shares curve, at the
// window's last step, with the share of each value (analysis::WindowShares,
// as the experiments compute them).
void Board::FlushWindow() {
  const auto rows =
      analysis::WindowShares(window_labels_, static_cast<int>(values_.size()), o_.share_window);
  const double x = static_cast<double>((*window_ + 1) * o_.share_window - 1);
  if (!rows.empty()) shares_.Add(rev_, x, rows[0]);
  window_.reset();
}

void Board::OnSplit(const iac_msgs_RegionSplit& m) {
  if (!Ours(m.run_id)) return;
  SplitEvent e;
  try {
    e = dds::ToSplitEvent(m);
  } catch (const std::exception&) {
    ++refused_;  // a malformed split
    return;
  }
  // Replicas publish copies of each split (docs/distribution.md).
  for (const Split& s : splits_)
    if (s.e.parent == e.parent) return;
  for (const SplitEvent& p : pending_)
    if (p.parent == e.parent) return;
  pending_.push_back(e);
  ApplyPending();
}

// Applies the waiting splits whose parent is a leaf, until none applies.
void Board::ApplyPending() {
  for (bool applied = true; applied;) {
    applied = false;
    for (auto it = pending_.begin(); it != pending_.end(); ++it) {
      if (!leaves_.count(it->parent)) continue;
      try {
        tree_.Apply(*it);
      } catch (const std::exception&) {
        ++refused_;
        pending_.erase(it);
        applied = true;
        break;
      }
      leaves_.erase(it->parent);
      leaves_.insert({it->left, it->right});
      splits_.push_back({++rev_, *it});
      pending_.erase(it);
      applied = true;
      break;
    }
  }
}

void Board::OnProgress(const iac_msgs_LearningProgress& m) {
  if (!Ours(m.run_id)) return;
  ++rev_;
  latest_[m.region] = {m.mean_error, m.progress};
  auto it = curves_.find(m.region);
  if (it == curves_.end()) {
    if (curves_.size() >= o_.max_regions) return;
    it = curves_.emplace(m.region, Series(o_.region_points)).first;
  }
  it->second.Add(rev_, static_cast<double>(m.step), {m.mean_error, m.progress});
}

void Board::OnStatus(const iac_msgs_ServiceStatus& m, double now_s) {
  if (!Ours(m.run_id)) return;
  ++rev_;
  Service& s = services_[std::string(dds::View(m.service))];
  if (s.heard == 0 || m.heartbeat < s.last_heartbeat) {
    s.first_heartbeat = m.heartbeat;  // first heard, or restarted
    s.heard = 0;
  }
  ++s.heard;
  s.last_heartbeat = m.heartbeat;
  s.role = dds::ToString(dds::RoleOf(m));
  s.state = dds::ToString(dds::StateOf(m));
  s.message = dds::View(m.message);
  s.step = m.step;
  s.received = m.received;
  s.published = m.published;
  s.refused = m.refused;
  s.foreign = m.foreign;
  s.pid = m.pid;
  s.seen_s = now_s;
}

}  // namespace iac::dashboard
