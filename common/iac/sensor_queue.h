// The sensor states S(t) a selector has received and not yet decided on
// (docs/architecture.md, "The step protocol"). Lockstep, S(t+1) may arrive
// while step t is in flight; free-running, only S(t) of the next step.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/iac/decider.h"

namespace iac {

class SensorQueue {
 public:
  // Keeps S(step) for the decision of `step`; throws std::invalid_argument
  // if `step` is not one `d` can decide next (stale, ahead of the run, a
  // duplicate) or `s` does not fit the world.
  void Add(const Decider& d, bool lockstep, std::uint64_t step, std::vector<float> s) {
    const std::uint64_t t = d.next_step();
    if (step < t || (step == t && d.in_flight())) throw std::invalid_argument("stale");
    if (step > t + 1 || (!lockstep && step > t)) {
      throw std::invalid_argument("ahead of the run: the selector is at step " + std::to_string(t));
    }
    d.spec().CheckSensors(s);
    if (!s_.emplace(step, std::move(s)).second) {
      throw std::invalid_argument("duplicate sensor state");
    }
  }
  // Removes and returns S(step), if it is in.
  std::optional<std::vector<float>> Take(std::uint64_t step) {
    const auto it = s_.find(step);
    if (it == s_.end()) return std::nullopt;
    std::vector<float> s = std::move(it->second);
    s_.erase(it);
    return s;
  }
  bool Has(std::uint64_t step) const { return s_.count(step) != 0; }
  // Keeps S(step) without a check: where a run starts.
  void Start(std::uint64_t step, std::vector<float> s) { s_.emplace(step, std::move(s)); }

 private:
  std::map<std::uint64_t, std::vector<float>> s_;
};

}  // namespace iac
