// The predictor's snapshots (docs/distribution.md, "Snapshots"): one every
// --snapshot-every steps into --snapshot-dir, written off the step loop;
// the newest whole one loaded by a recovery.
#include <spdlog/spdlog.h>

#include "services/predictor/predictor.h"

namespace iac::svc {

namespace {

void ReportWrite(const snapshot::Writer::Result& r) {
  if (r.error.empty()) {
    spdlog::info("snapshot before step {} written: {} ({} bytes in {:.1f} ms)", r.step,
                 r.path.string(), r.bytes, 1e3 * r.seconds);
  } else {
    spdlog::error(
        "snapshot before step {} not written: {}; the previous snapshot is kept and the run goes "
        "on",
        r.step, r.error);
  }
}

}  // namespace

void Predictor::StartSnapshots() {
  if (snap_.dir.empty() || snap_.every == 0) return;
  if (sharded()) {
    spdlog::warn(
        "--snapshot-dir {}: an instance of several writes no snapshot yet (docs/distribution.md, "
        "\"Snapshots\"); a restart relearns from step 0",
        snap_.dir.string());
    return;
  }
  std::error_code ec;
  std::filesystem::create_directories(snap_.dir, ec);
  if (ec)
    spdlog::error("cannot create the snapshot directory {}: {}", snap_.dir.string(), ec.message());
  snap_writer_ = std::make_unique<snapshot::Writer>(snap_.dir, 2, ReportWrite);
  next_snapshot_ = snap_.every;
}

void Predictor::MaybeSnapshot() {
  if (!snap_writer_) return;
  const std::uint64_t s = shard_->next_step();
  if (s < next_snapshot_ || (steps_ != 0 && s >= steps_) || !shard_->Snapshottable()) return;
  if (snap_writer_->Busy()) return;  // the last one is still being written: at a later step
  snapshot::PredictorSnapshot p;
  p.run_id = run_id_;
  p.instance = layout_.index;
  p.instances = layout_.count;
  p.world = spec_->name;
  p.sm_dim = static_cast<std::uint32_t>(spec_->sm_dim());
  p.sensor_dim = static_cast<std::uint32_t>(spec_->sensor_dim());
  p.shard = shard_->Save();
  for (const snapshot::StatsMark& m : stats_marks_) {
    if (m.step_samples != 0) p.stats.push_back(m);
  }
  snap_writer_->Submit(std::move(p));
  next_snapshot_ = (s / snap_.every + 1) * snap_.every;
}

namespace {

// Throws SnapshotError if `s`, read from `path`, is not of this run and world.
void CheckFits(const snapshot::PredictorSnapshot& s, const snapshot::Listed& f,
               const std::string& run_id, const WorldSpec& spec) {
  std::string what;
  if (s.run_id != run_id) {
    what = "a snapshot of run '" + s.run_id + "', not of this run '" + run_id + "'";
  } else if (s.world != spec.name || s.sm_dim != spec.sm_dim() ||
             s.sensor_dim != spec.sensor_dim()) {
    what = "a snapshot of world '" + s.world + "' (" + std::to_string(s.sm_dim) + "+" +
           std::to_string(s.sensor_dim) + " dimensions), not of '" + spec.name + "'";
  } else if (s.shard.step != f.step) {
    what = "it holds the state before step " + std::to_string(s.shard.step) +
           ", its name says step " + std::to_string(f.step);
  } else if (s.instances != 1) {
    what = "a snapshot of instance " + std::to_string(s.instance) + " of " +
           std::to_string(s.instances);
  }
  if (!what.empty()) throw snapshot::SnapshotError(f.path.string() + ": " + what);
}

}  // namespace

std::uint64_t Predictor::LoadSnapshot(std::uint64_t limit) {
  for (const snapshot::Listed& f : snapshot::List(snap_.dir)) {
    if (f.step > limit) {
      spdlog::info("snapshot {} not used: the recording holds the outputs up to step {} only",
                   f.path.string(), limit);
      continue;
    }
    try {
      snapshot::PredictorSnapshot s = snapshot::ReadFile(f.path);
      CheckFits(s, f, run_id_, *spec_);
      std::vector<OwnedSplit> splits;  // to publish again
      for (std::size_t i = 0; i < s.shard.learner.splits.size(); ++i) {
        splits.push_back(
            {s.shard.learner.splits[i], s.shard.left_owners.at(i), s.shard.right_owners.at(i)});
      }
      shard_->Load(std::move(s.shard));  // unchanged if it throws
      pending_splits_ = std::move(splits);
      const Learner& l = shard_->learner();
      for (const snapshot::StatsMark& m : s.stats) {
        const auto& mean = l.table().at(m.region).mean_outcome;
        pending_stats_[m.region] = Stats{
            m.region, m.step, l.partition().Contains(m.region) ? l.exemplars(m.region).size() : 0,
            std::vector<float>(mean.begin(), mean.end()), m.step_samples};
      }
      spdlog::info("loaded the snapshot {}: the state before step {}", f.path.string(), f.step);
      return f.step;
    } catch (const snapshot::SnapshotError& e) {
      spdlog::error("snapshot not used: {}; trying the one before", e.what());
    } catch (const std::exception& e) {  // invalid_argument, out_of_range: what does not fit
      spdlog::error("snapshot {} not used: {}; trying the one before", f.path.string(), e.what());
    }
  }
  spdlog::info("no snapshot in {} to recover from: relearning from step 0", snap_.dir.string());
  return 0;
}

}  // namespace iac::svc
