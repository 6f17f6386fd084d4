// Benchmarks of the IAC core: predict + insert in a tree of 1 k to
// 3 M exemplars of 8 and 20 floats, action choice among K candidates, memory
// per exemplar, whole toy-room steps, and a predictor snapshot's copy and
// encoding. Run: deploy/bootstrap.sh bench.
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <map>
#include <memory>

#include "common/iac/learner.h"
#include "common/iac/policy.h"
#include "common/runner/runner.h"
#include "common/snapshot/snapshot.h"

namespace iac {
namespace {

// A synthetic world of `total` floats per exemplar: SM = (M, S) and S(t+1)
// with s_dim sensors, so total = motors + 2 * sensors.
WorldSpec SyntheticSpec(int total) {
  const int sensors = total >= 20 ? 2 : 1;
  const int motors = total - 2 * sensors;
  WorldSpec s;
  s.name = "synthetic" + std::to_string(total);
  for (int i = 0; i < motors; ++i) s.motors.push_back({"m" + std::to_string(i), 0.0, 1.0});
  for (int i = 0; i < sensors; ++i) s.sensors.push_back({"s" + std::to_string(i), 0.0, 1.0});
  return s;
}

// A smooth map with a few regimes, so that splits follow structure.
void Exemplar(const WorldSpec& spec, Rng& rng, std::vector<float>& sm, std::vector<float>& y) {
  for (auto& v : sm) v = static_cast<float>(rng.Uniform());
  for (std::size_t k = 0; k < y.size(); ++k) {
    const double v = sm[0] > 0.5f ? 0.5 * sm[1 + k] : 0.2 + 0.3 * sm[2 + k] * sm[2 + k];
    y[k] = static_cast<float>(std::clamp(v + 0.01 * rng.Normal(), 0.0, 1.0));
  }
  (void)spec;
}

std::size_t HeapInUse() {
  const struct mallinfo2 mi = mallinfo2();
  return mi.uordblks + mi.hblkhd;
}

struct Filled {
  std::unique_ptr<Learner> learner;
  std::size_t heap_bytes = 0;  // heap growth while filling
  Rng rng{99};
};

// Trees are built once per (size, dimension) and kept for all repetitions.
Filled& TreeOf(std::size_t n, int total) {
  static std::map<std::pair<std::size_t, int>, std::unique_ptr<Filled>> cache;
  auto& slot = cache[{n, total}];
  if (!slot) {
    cache.clear();  // keep one big tree in memory at a time
    auto& fresh = cache[{n, total}];
    fresh = std::make_unique<Filled>();
    const WorldSpec spec = SyntheticSpec(total);
    const std::size_t before = HeapInUse();
    fresh->learner =
        std::make_unique<Learner>(spec, ExpertParams{}, RegionParams{}, ProgressParams{});
    std::vector<float> sm(spec.sm_dim()), y(spec.sensor_dim());
    for (std::size_t i = 0; i < n; ++i) {
      Exemplar(spec, fresh->rng, sm, y);
      fresh->learner->Learn(sm, y, i);
    }
    fresh->heap_bytes = HeapInUse() - before;
    return *fresh;
  }
  return *slot;
}

void BM_PredictInsert(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const int total = static_cast<int>(state.range(1));
  Filled& f = TreeOf(n, total);
  const WorldSpec& spec = f.learner->spec();
  // New exemplars are drawn before timing; each timed step predicts one and
  // then learns it.
  const auto batch = static_cast<std::size_t>(state.max_iterations);
  std::vector<float> sms(batch * spec.sm_dim()), ys(batch * spec.sensor_dim());
  std::vector<float> sm(spec.sm_dim()), y(spec.sensor_dim()), out(spec.sensor_dim());
  for (std::size_t i = 0; i < batch; ++i) {
    Exemplar(spec, f.rng, sm, y);
    std::copy(sm.begin(), sm.end(), sms.begin() + static_cast<std::ptrdiff_t>(i * sm.size()));
    std::copy(y.begin(), y.end(), ys.begin() + static_cast<std::ptrdiff_t>(i * y.size()));
  }
  std::uint64_t step = f.learner->exemplar_count();
  std::size_t i = 0;
  for (auto _ : state) {
    const std::span<const float> q(&sms[i * spec.sm_dim()], spec.sm_dim());
    const std::span<const float> a(&ys[i * spec.sensor_dim()], spec.sensor_dim());
    ++i;
    f.learner->Predict(q, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::DoNotOptimize(f.learner->Learn(q, a, step++));
  }
  const double raw = static_cast<double>(n) * total * sizeof(float);
  state.counters["exemplars"] = static_cast<double>(f.learner->exemplar_count());
  state.counters["regions"] = static_cast<double>(f.learner->partition().leaf_count());
  state.counters["heap_bytes_per_exemplar"] =
      static_cast<double>(f.heap_bytes) / static_cast<double>(n);
  state.counters["heap_over_raw"] = static_cast<double>(f.heap_bytes) / raw;
  state.counters["counted_over_raw"] =
      static_cast<double>(f.learner->MemoryBytes()) /
      (static_cast<double>(f.learner->exemplar_count()) * total * sizeof(float));
}
// Each size gets at most n/10 timed steps per repetition, so the tree holds
// about n exemplars throughout.
const bool kRegistered = [] {
  for (int total : {8, 20}) {
    for (std::int64_t n : {1000, 10000, 100000, 1000000, 3000000}) {
      benchmark::RegisterBenchmark("BM_PredictInsert", BM_PredictInsert)
          ->Args({n, total})
          ->ArgNames({"exemplars", "floats"})
          ->Unit(benchmark::kMicrosecond)
          ->Iterations(std::clamp<std::int64_t>(n / 50, 20, 20000))
          ->Repetitions(5)
          ->DisplayAggregatesOnly(true);
    }
  }
  return true;
}();

void BM_ChooseAction(benchmark::State& state) {
  Experiment config;
  const WorldSpec spec = MakeWorld(config)->spec();
  static std::unique_ptr<Learner> learner;
  if (!learner) {
    // A toy-room tree of 100 k exemplars from random actions.
    learner = std::make_unique<Learner>(spec, ExpertParams{}, RegionParams{}, ProgressParams{});
    auto world = MakeWorld(config);
    world->Reset(1);
    Rng rng(3);
    std::vector<float> m(3), sm(4);
    for (std::uint64_t t = 0; t < 100000; ++t) {
      SampleAction(spec, rng, m);
      std::copy(m.begin(), m.end(), sm.begin());
      sm[3] = world->sensors()[0];
      world->Act(m);
      learner->Learn(sm, world->sensors(), t);
    }
  }
  PolicyParams p;
  p.candidates = static_cast<std::size_t>(state.range(0));
  p.epsilon = 0;
  Policy policy(p, ProgressParams{}, spec, 5);
  Decision d;
  const float s[] = {0.3f};
  for (auto _ : state) {
    policy.Choose(learner->partition(), learner->table(), s, d);
    benchmark::DoNotOptimize(d.action.data());
  }
  state.counters["regions"] = static_cast<double>(learner->partition().leaf_count());
}
BENCHMARK(BM_ChooseAction)
    ->Arg(100)
    ->Arg(1000)
    ->ArgName("K")
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->DisplayAggregatesOnly(true);

void BM_ToyRoomRun(benchmark::State& state) {
  // A whole IAC run on the toy room with the paper's parameters (K = 100),
  // no trace: choose, act, predict, learn, update progress.
  Experiment config;
  config.steps = static_cast<std::uint64_t>(state.range(0));
  std::uint64_t seed = 1;
  for (auto _ : state) {
    Runner runner(config, seed++);
    benchmark::DoNotOptimize(runner.Run(nullptr));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(config.steps));
}
BENCHMARK(BM_ToyRoomRun)
    ->Arg(5000)
    ->Arg(50000)
    ->Arg(200000)
    ->ArgName("steps")
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->DisplayAggregatesOnly(true);

void BM_SnapshotSave(benchmark::State& state) {
  // A predictor's snapshot (docs/distribution.md, "Snapshots"): the copy of
  // a learner of N exemplars of 8 floats that the step loop makes
  // (Learner::Save), and its encoding into the file's bytes, which the
  // writer's thread makes (snapshot::Encode: protobuf, zstd level 1).
  const WorldSpec spec = SyntheticSpec(8);
  Learner learner(spec, ExpertParams{}, RegionParams{}, ProgressParams{});
  Rng rng(5);
  std::vector<float> sm(spec.sm_dim()), y(spec.sensor_dim());
  for (std::int64_t t = 0; t < state.range(0); ++t) {
    Exemplar(spec, rng, sm, y);
    learner.Learn(sm, y, static_cast<std::uint64_t>(t));
  }
  const bool encode = state.range(1) != 0;
  std::size_t bytes = 0;
  for (auto _ : state) {
    snapshot::PredictorSnapshot p;
    p.shard.learner = learner.Save();
    if (encode) {
      for (const SplitEvent& e : p.shard.learner.splits) {
        (void)e;
        p.shard.left_owners.push_back({1});
        p.shard.right_owners.push_back({1});
      }
      bytes = snapshot::Encode(p).size();
    }
    benchmark::DoNotOptimize(p);
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_SnapshotSave)
    ->Args({200000, 0})
    ->Args({200000, 1})
    ->ArgNames({"exemplars", "encode"})
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

}  // namespace
}  // namespace iac

BENCHMARK_MAIN();
