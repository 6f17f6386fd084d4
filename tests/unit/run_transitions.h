// The transitions of an in-process run, as a TraceSink (for tests that feed
// them to a Learner or to shards and compare against the run).
#pragma once

#include <vector>

#include "common/runner/runner.h"

namespace iac {

struct Exemplar {
  std::vector<float> sm, s_next;  // SM(t) = (M(t), S(t)), and S(t+1)
};

class RunTransitions final : public TraceSink {
 public:
  void OnStep(const StepRow& r) override {
    Exemplar x;
    x.sm.assign(r.m.begin(), r.m.end());
    x.sm.insert(x.sm.end(), r.s.begin(), r.s.end());
    x.s_next.assign(r.s_next.begin(), r.s_next.end());
    steps.push_back(std::move(x));
  }
  void OnSplit(const SplitEvent&) override {}
  std::vector<Exemplar> steps;
};

}  // namespace iac
