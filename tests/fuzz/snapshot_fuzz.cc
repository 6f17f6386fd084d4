// Fuzz target: the predictor snapshot loader (common/snapshot,
// docs/distribution.md "Snapshots") on any bytes: snapshot::Decode, then
// Shard::Load of what decodes into a single toy-room predictor (the stack's
// world). The contract under test: a damaged file throws SnapshotError
// naming what is wrong, content that does not fit the world throws
// std::invalid_argument; nothing else escapes, nothing crashes, leaks or
// hits undefined behaviour; a snapshot that loads is saved again to the same
// bytes (the load is exact), and the loaded predictor learns a step.
// docs/fuzzing.md.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "common/config/config.h"
#include "common/snapshot/snapshot.h"

namespace {

using namespace iac;

struct TheWorld {
  Experiment config;
  WorldSpec spec;
  TheWorld() {
    config.world = WorldKind::kToyRoom;
    spec = MakeWorld(config)->spec();
  }
};

// The middle of every declared range: an exemplar that fits.
std::vector<float> Middle(const std::vector<Channel>& channels) {
  std::vector<float> v;
  for (const Channel& c : channels) v.push_back(static_cast<float>(0.5 * (c.lo + c.hi)));
  return v;
}

void Use(const TheWorld& w, snapshot::PredictorSnapshot s) {
  const std::string again = snapshot::Encode(s);
  Shard shard(w.spec, w.config.expert, w.config.regions, w.config.progress, ShardLayout{});
  const std::uint64_t step = s.shard.step;
  shard.Load(std::move(s.shard));
  snapshot::PredictorSnapshot saved = s;
  saved.shard = shard.Save();
  if (snapshot::Encode(saved) != again) {
    std::fprintf(stderr, "a loaded snapshot saves to other bytes\n");
    std::abort();
  }
  std::vector<float> sm = Middle(w.spec.motors);
  const std::vector<float> sensors = Middle(w.spec.sensors);
  sm.insert(sm.end(), sensors.begin(), sensors.end());
  if (step == UINT64_MAX) return;
  shard.AddTransition(step, sm, sensors);
  std::size_t learnt = 0;
  shard.Advance([&](const ShardOutput&) { ++learnt; });
  if (learnt != 1) {
    std::fprintf(stderr, "a loaded snapshot did not learn the next step\n");
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const TheWorld world;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    Use(world, snapshot::Decode(bytes, std::size_t{16} << 20));
  } catch (const snapshot::SnapshotError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
