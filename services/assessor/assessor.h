// The learning-progress assessor (paper §4.5; docs/architecture.md): wraps
// iac::ProgressAssessor, one error list per leaf region, and records each
// step with iac::RecordProgress, the learner's own code. It records each
// PredictionError in its region's list and publishes that region's
// LearningProgress; when the error caused a split (caused_split), it waits
// for the RegionSplit of that step, applies it after the error and
// publishes the progress of both children.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include "common/dds/service.h"
#include "common/iac/progress.h"
#include "common/iac/step.h"

namespace iac::svc {

class Assessor final : public dds::Service {
 public:
  Assessor(const dds::ServiceOptions& opts, const Experiment& config);

  const ProgressAssessor& assessor() const { return assessor_; }

 protected:
  void Poll() override;
  // What the run waits for from a peer now (docs/architecture.md, "No silent hang").
  std::optional<dds::Awaited> Awaiting() const override;

 private:
  // A received PredictionError, waiting for its turn (and for its split).
  struct Pending {
    RegionId region = 0;
    double error = 0.0;
    bool caused_split = false;
    std::chrono::steady_clock::time_point since;
  };
  void TakeSplits();
  void TakeErrors();
  // Applies the errors of consecutive steps while their inputs are in.
  void Process();
  // The index of the first usable candidate error of the step (dropping
  // those of regions no longer leaves), or candidates.size().
  std::size_t Choose(std::vector<Pending>& candidates, const SplitEvent** split);
  // Refuses the candidates that waited longer than the patience.
  void Expire(std::vector<Pending>& candidates);
  // Records the chosen error of the step (and its split), publishes the
  // progress of the touched regions and moves to the next step.
  void ApplyStep(const Pending& p, const std::optional<SplitEvent>& split);
  // Returns whether `p`, an error of `step`, could be applied now; refuses
  // it and returns false when it can never be.
  bool Usable(std::uint64_t step, const Pending& p, const SplitEvent** split);
  void Publish(const ProgressUpdate& u, std::uint64_t step, double error, RegionId step_region,
               bool split);
  // --recover-from: applies the recorded errors and splits again, checking
  // each progress against the recorded one, and holds the progress of the
  // last kRepublish recorded steps, and each region's latest before them
  // (what a restarted selector resumes from), to publish once ready; a
  // recorded error whose split is not recorded waits for it (splits are
  // latched).
  void Recover();

  // One LearningProgress held back during a recovery.
  struct Held {
    ProgressUpdate u;
    std::uint64_t step;
    double error;
    RegionId step_region;
    bool split;
  };

  dds::Topic<iac_msgs_PredictionError> error_topic_;
  dds::Reader<iac_msgs_PredictionError> error_reader_;
  dds::Topic<iac_msgs_RegionSplit> split_topic_;
  dds::Reader<iac_msgs_RegionSplit> split_reader_;
  dds::Topic<iac_msgs_LearningProgress> progress_topic_;
  dds::Writer<iac_msgs_LearningProgress> progress_writer_;

  ProgressAssessor assessor_;
  dds::CopyFilter error_copies_, split_copies_;           // replicas' copies (docs/distribution.md)
  std::set<RegionId> split_regions_;                      // regions that are no longer leaves
  std::map<std::uint64_t, std::vector<Pending>> errors_;  // by step
  std::multimap<RegionId, SplitEvent> splits_;            // received, not yet applied, by parent
  std::uint64_t next_step_ = 0;
  std::map<RegionId, SplitEvent> applied_splits_;  // by parent: a latched copy is dropped
  // While recovering: the recorded progress to check against, and where
  // publishing starts again.
  const std::map<std::pair<std::uint64_t, RegionId>, double>* recorded_ = nullptr;
  std::uint64_t hold_from_ = 0;
  std::vector<Held> held_;
  std::map<RegionId, Held> latest_;  // each region's before hold_from_ (the latched state)
  bool holding_ = false;             // latest_, then held_, are published once ready
};

}  // namespace iac::svc
