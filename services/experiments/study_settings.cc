// The study's settings (docs/study.md): the paper's parameters one at a time,
// their combinations, then the same algorithm on other worlds.
#include "services/experiments/study.h"

namespace iac::experiments {
namespace {

using Sets = std::vector<std::string>;

// Appends settings to a list, each run on the toy room and the playground
// unless told otherwise.
class SettingList {
 public:
  void Add(std::string group, std::string name, Sets sets, bool toy = true, bool play = true) {
    v_.push_back({std::move(group), std::move(name), std::move(sets), toy, play});
  }
  std::vector<Setting> Take() { return std::move(v_); }

 private:
  std::vector<Setting> v_;
};

Sets With(Sets a, const Sets& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

const Sets kTheta100{"progress.smoothing=100", "progress.window=50"};
const Sets kTheta200{"progress.smoothing=200", "progress.window=100"};

// The paper's parameters, one at a time.
void AddParameterSweeps(SettingList& l) {
  for (auto [th, ta] :
       std::vector<std::pair<int, int>>{{10, 5}, {50, 25}, {100, 50}, {200, 100}, {25, 100}}) {
    l.Add("theta,tau", "theta=" + std::to_string(th) + " tau=" + std::to_string(ta),
          {"progress.smoothing=" + std::to_string(th), "progress.window=" + std::to_string(ta)});
  }
  for (int T : {100, 500})
    l.Add("T", "T=" + std::to_string(T), {"regions.split_threshold=" + std::to_string(T)});
  for (int m : {10, 50})
    l.Add("min child", "min_child=" + std::to_string(m),
          {"regions.min_child_size=" + std::to_string(m)});
  l.Add("expert", "kNN k=5", {"expert.kind=KNN", "expert.k=5"});
  l.Add("expert", "LWR k=10", {"expert.kind=LWR", "expert.k=10"});
  l.Add("|LP|", "|LP|", {"policy.absolute_progress=true"});
  l.Add("selection", "proportional", {"policy.selection=PROPORTIONAL"});
  l.Add("selection", "softmax T=0.001", {"policy.selection=SOFTMAX", "policy.temperature=0.001"});
  l.Add("selection", "softmax T=0.01", {"policy.selection=SOFTMAX", "policy.temperature=0.01"});
  for (const char* e : {"0.05", "0.15", "0.6"})
    l.Add("epsilon", std::string("eps=") + e, {std::string("policy.epsilon=") + e});
  for (int h : {100, 1000})
    l.Add("stale", "stale half-life=" + std::to_string(h),
          {"policy.stale_halflife=" + std::to_string(h)});
}

// Combinations (the toy-shift one is the preset
// services/experiments/presets/toy-shift.json).
void AddCombinations(SettingList& l) {
  l.Add("combined", "theta=100 tau=50 eps=0.15", With(kTheta100, {"policy.epsilon=0.15"}));
  l.Add("combined", "theta=100 tau=50 min_child=50",
        With(kTheta100, {"regions.min_child_size=50"}));
  l.Add("combined", "theta=200 tau=100 eps=0.15 min_child=50",
        With(kTheta200, {"policy.epsilon=0.15", "regions.min_child_size=50"}));
  l.Add("combined", "theta=200 tau=100 eps=0.15 stale=1000",
        With(kTheta200, {"policy.epsilon=0.15", "policy.stale_halflife=1000"}));
  l.Add("combined", "theta=200 tau=100 eps=0.15 softmax T=0.001",
        With(kTheta200,
             {"policy.epsilon=0.15", "policy.selection=SOFTMAX", "policy.temperature=0.001"}));
  l.Add("combined", "theta=200 tau=100 eps=0.15", With(kTheta200, {"policy.epsilon=0.15"}));
  l.Add("combined", "theta=200 tau=100 eps=0.05 (preset toy-shift)",
        With(kTheta200, {"policy.epsilon=0.05"}));
  l.Add("combined", "theta=200 tau=100 eps=0.05 min_child=50",
        With(kTheta200, {"policy.epsilon=0.05", "regions.min_child_size=50"}));
}

// The paper's algorithm (and the toy-shift preset) on other worlds.
void AddWorldSweeps(SettingList& l) {
  const Sets shift = With(kTheta200, {"policy.epsilon=0.05"});
  for (const char* u : {"0.5", "0.65", "0.8"}) {
    const std::string share = std::string("toy_room.unlearnable_share=") + u;
    l.Add("world: toy room", std::string("unlearnable share=") + u, {share}, true, false);
    l.Add("world: toy room", std::string("toy-shift, unlearnable share=") + u, With(shift, {share}),
          true, false);
  }
  for (const char* g : {"0.1", "0.2"}) {
    l.Add("world: playground", std::string("gaze radius=") + g,
          {std::string("playground.gaze_radius=") + g}, false, true);
  }
  for (const char* t : {"0.08", "0.25"}) {
    l.Add("world: playground", std::string("tolerances=") + t,
          {std::string("playground.bite_tolerance=") + t,
           std::string("playground.bash_tolerance=") + t},
          false, true);
  }
  l.Add("world: playground", "toy-shift, gaze radius=0.2 tolerances=0.25",
        With(shift, {"playground.gaze_radius=0.2", "playground.bite_tolerance=0.25",
                     "playground.bash_tolerance=0.25"}),
        false, true);
}

}  // namespace

std::vector<Setting> Settings() {
  SettingList l;
  l.Add("baseline", "paper", {});
  AddParameterSweeps(l);
  AddCombinations(l);
  AddWorldSweeps(l);
  return l.Take();
}

}  // namespace iac::experiments
