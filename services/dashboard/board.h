// What the dashboard shows (docs/dashboard.md): the run's samples, live or
// from a recording, aggregated in memory within fixed bounds, and served as
// JSON with a revision cursor. No DDS here: the sources (sources.h) decode
// samples and hand them over; the HTTP server (main.cc) asks for State().
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/config/config.h"
#include "common/iac/partition.h"
#include "common/iac/spec.h"
#include "common/worlds/world.h"
#include "idl/iac.h"
#include "services/dashboard/series.h"

namespace iac::dashboard {

struct BoardOptions {
  std::size_t points = 400;         // points kept of the shares curve (Series capacity)
  std::size_t region_points = 100;  // points kept per region curve
  std::size_t share_window = 250;   // steps per point of the shares curve
  std::size_t max_regions = 1024;   // regions whose curves are kept (the first ones)
  std::string run_id;               // only this run's samples ("": every run's)
};

class Board {
 public:
  // `config`: the experiment whose world labels the transitions (the one the
  // services run; nullopt: the recorded world's defaults).
  Board(BoardOptions o, std::optional<Experiment> config);

  // Each sample of the run, in arrival order; `now_s` is the arrival time in
  // seconds (any clock, the same for every call and for State()).
  void OnWorldSpec(const iac_msgs_WorldSpec& m);
  void OnTransition(const iac_msgs_Transition& m);
  void OnSplit(const iac_msgs_RegionSplit& m);
  void OnProgress(const iac_msgs_LearningProgress& m);
  void OnStatus(const iac_msgs_ServiceStatus& m, double now_s);

  // Everything that changed after revision `since` (0: everything), with
  // "cursor", the revision to ask from next time (docs/dashboard.md, "API").
  nlohmann::json State(std::uint64_t since, double now_s) const;

  // Samples refused: of another run, malformed, or a split that does not fit
  // the tree.
  std::uint64_t refused() const { return refused_; }
  std::size_t split_count() const { return splits_.size(); }

 private:
  struct Split {
    std::uint64_t rev;
    SplitEvent e;
  };
  struct Service {
    std::string role, state, message;
    std::uint64_t step = 0, received = 0, published = 0, refused = 0, foreign = 0;
    std::uint64_t first_heartbeat = 0, last_heartbeat = 0, heard = 0;
    std::int32_t pid = 0;
    double seen_s = 0;
  };
  bool Ours(const char* run_id);
  void FlushWindow();
  void ApplyPending();
  nlohmann::json SharesJson(std::uint64_t since) const;
  nlohmann::json RegionsJson(std::uint64_t since) const;
  nlohmann::json SplitsJson(std::uint64_t since) const;
  nlohmann::json MapJson() const;
  nlohmann::json ServicesJson(double now_s) const;

  BoardOptions o_;
  std::optional<Experiment> config_;
  std::uint64_t rev_ = 0;  // bumped by every change
  std::uint64_t refused_ = 0;
  // The world and its labeller.
  std::optional<WorldSpec> spec_;
  std::string world_;
  std::uint64_t steps_ = 0;
  std::unique_ptr<World> labeller_;
  std::vector<std::string> values_;  // names of the first label's values
  std::optional<std::uint64_t> last_step_;
  // The shares: the labels of the window in progress, then one point a window.
  std::optional<std::uint64_t> window_;  // index of the window in progress
  std::vector<int> window_labels_;
  Series shares_;
  // Each region's mean error and learning progress; its latest values.
  std::map<RegionId, Series> curves_;
  std::map<RegionId, std::pair<double, double>> latest_;  // error, progress
  // The tree: splits applied in order; those whose parent is not yet a leaf wait.
  Partition tree_;
  std::set<RegionId> leaves_{0};
  std::vector<Split> splits_;
  std::vector<SplitEvent> pending_;
  std::map<std::string, Service> services_;
};

}  // namespace iac::dashboard
