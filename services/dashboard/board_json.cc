// Board::State and its parts: the JSON of docs/dashboard.md, "API".
#include <algorithm>

#include "services/dashboard/board.h"

namespace iac::dashboard {

using nlohmann::json;

namespace {

// The SM dimensions (motors first, then sensors) with their ranges.
std::vector<Channel> SmChannels(const WorldSpec& spec) {
  std::vector<Channel> out = spec.motors;
  out.insert(out.end(), spec.sensors.begin(), spec.sensors.end());
  return out;
}

// The two dimensions most cut (ties: the lower one), filled up with the
// lowest dimensions not cut, for `dims` dimensions in all.
std::pair<std::uint32_t, std::uint32_t> MapDims(const std::vector<SplitEvent>& splits,
                                                std::size_t dims) {
  std::vector<std::pair<long, std::uint32_t>> use;
  for (std::uint32_t d = 0; d < dims; ++d) {
    const auto n = std::count_if(splits.begin(), splits.end(),
                                 [d](const SplitEvent& s) { return s.dim == d; });
    use.emplace_back(-static_cast<long>(n), d);
  }
  std::sort(use.begin(), use.end());
  const std::uint32_t a = use.empty() ? 0 : use[0].second;
  const std::uint32_t b = use.size() < 2 ? a : use[1].second;
  return {std::min(a, b), std::max(a, b)};
}

}  // namespace

json Board::SharesJson(std::uint64_t since) const {
  json j = shares_.Since(since);
  j["window"] = o_.share_window;
  j["values"] = values_;
  j["label"] = labeller_ && !labeller_->LabelNames().empty() ? labeller_->LabelNames()[0] : "";
  return j;
}

json Board::RegionsJson(std::uint64_t since) const {
  json out = json::object();
  for (const auto& [region, s] : curves_) {
    if (s.ChangedSince(since)) out[std::to_string(region)] = s.Since(since);
  }
  return out;
}

json Board::SplitsJson(std::uint64_t since) const {
  json out = json::array();
  for (const Split& s : splits_) {
    if (s.rev <= since) continue;
    const SplitEvent& e = s.e;
    out.push_back({{"step", e.step},
                   {"parent", e.parent},
                   {"left", e.left},
                   {"right", e.right},
                   {"dim", e.dim},
                   {"cut", e.cut},
                   {"left_count", e.left_count},
                   {"right_count", e.right_count}});
  }
  return out;
}

// Each leaf's box in the two map dimensions, with its latest values.
json Board::MapJson() const {
  if (!spec_) return nullptr;
  const std::vector<Channel> ch = SmChannels(*spec_);
  const auto [dx, dy] = MapDims(tree_.splits(), ch.size());
  if (ch.empty()) return nullptr;
  json leaves = json::array();
  for (RegionId leaf : leaves_) {
    double box[2][2] = {{ch[dx].lo, ch[dx].hi}, {ch[dy].lo, ch[dy].hi}};
    for (const CutTest& t : tree_.History(leaf)) {
      for (int k = 0; k < 2; ++k) {
        if (t.dim != (k == 0 ? dx : dy)) continue;
        if (t.below) box[k][1] = std::min(box[k][1], t.cut);
        else box[k][0] = std::max(box[k][0], t.cut);
      }
    }
    const auto it = latest_.find(leaf);
    leaves.push_back({{"region", leaf},
                      {"x", {box[0][0], box[0][1]}},
                      {"y", {box[1][0], box[1][1]}},
                      {"mean_error", it == latest_.end() ? json(nullptr) : json(it->second.first)},
                      {"progress", it == latest_.end() ? json(nullptr) : json(it->second.second)}});
  }
  return {{"dims", {dx, dy}},
          {"names", {ch[dx].name, ch[dy].name}},
          {"x", {ch[dx].lo, ch[dx].hi}},
          {"y", {ch[dy].lo, ch[dy].hi}},
          {"leaves", std::move(leaves)}};
}

json Board::ServicesJson(double now_s) const {
  json out = json::array();
  for (const auto& [name, s] : services_) {
    const double age = now_s - s.seen_s;
    const std::uint64_t span = s.last_heartbeat - s.first_heartbeat + 1;
    out.push_back({{"service", name},
                   {"role", s.role},
                   {"state", s.state},
                   {"step", s.step},
                   {"received", s.received},
                   {"published", s.published},
                   {"refused", s.refused},
                   {"foreign", s.foreign},
                   {"missed", span > s.heard ? span - s.heard : 0},
                   {"pid", s.pid},
                   {"heartbeat_age_s", age},
                   {"healthy", s.state != "failed" && age < 3.0},
                   {"message", s.message}});
  }
  return out;
}

json Board::State(std::uint64_t since, double now_s) const {
  if (since > rev_) since = 0;  // a cursor of an earlier board (a restarted server)
  std::optional<std::uint64_t> world_step;
  for (const auto& [name, s] : services_)
    if (s.role == "world_bridge") world_step = std::max(world_step.value_or(0), s.step);
  std::vector<std::string> dims;
  if (spec_)
    for (const Channel& c : SmChannels(*spec_)) dims.push_back(c.name);
  return {{"cursor", rev_},
          {"since", since},
          {"world", world_},
          {"steps", steps_},
          {"step", world_step ? json(*world_step) : json(nullptr)},
          {"last_transition", last_step_ ? json(*last_step_) : json(nullptr)},
          {"dims", dims},
          {"shares", SharesJson(since)},
          {"regions", RegionsJson(since)},
          {"splits", SplitsJson(since)},
          {"split_count", splits_.size()},
          {"map", MapJson()},
          {"services", ServicesJson(now_s)},
          {"refused", refused_}};
}

}  // namespace iac::dashboard
