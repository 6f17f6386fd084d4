// The predictor-and-region service (docs/architecture.md): wraps iac::Learner. For each
// Transition (SM(t), S(t+1)) it measures the error of the region's expert,
// learns the exemplar, and publishes the PredictionError, the RegionSplit if
// criterion C1 split the region, and the RegionStats of the regions it
// changed. Region ids are the learner's, global to the run.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "common/dds/service.h"
#include "common/iac/learner.h"

namespace iac::svc {

class Predictor final : public dds::Service {
 public:
  Predictor(const dds::ServiceOptions& opts, const Experiment& config);

  // The learner, once the world spec is known (null before).
  const Learner* learner() const { return learner_.get(); }

 protected:
  void Poll() override;
  // What the run waits for from a peer now (docs/architecture.md, "No silent hang").
  std::optional<dds::Awaited> Awaiting() const override;
  bool Prepared() const override { return learner_ != nullptr; }

 private:
  void TakeSpec();
  void TakeTransitions();
  void Learn(const iac_msgs_Transition& m);
  void PublishStats(RegionId id, std::uint64_t step, std::uint32_t step_samples);

  dds::Topic<iac_msgs_WorldSpec> spec_topic_;
  dds::Reader<iac_msgs_WorldSpec> spec_reader_;
  dds::Topic<iac_msgs_Transition> transition_topic_;
  dds::Reader<iac_msgs_Transition> transition_reader_;
  dds::Topic<iac_msgs_PredictionError> error_topic_;
  dds::Writer<iac_msgs_PredictionError> error_writer_;
  dds::Topic<iac_msgs_RegionSplit> split_topic_;
  dds::Writer<iac_msgs_RegionSplit> split_writer_;
  dds::Topic<iac_msgs_RegionStats> stats_topic_;
  dds::Writer<iac_msgs_RegionStats> stats_writer_;

  std::optional<WorldSpec> spec_;
  std::unique_ptr<Learner> learner_;
  std::uint64_t steps_ = 0;      // steps the world will make (0: unbounded)
  std::uint64_t next_step_ = 0;  // the step of the next transition to learn
};

}  // namespace iac::svc
