// Predictor snapshot files (docs/snapshot.md): a
// predictor's learning state before one step, so that a restarted one
// relearns only the steps after it (docs/distribution.md, "Snapshots").
// A file is the 8 bytes "IACSNAP\n", the format version as a 32-bit
// little-endian integer, and one zstd frame (content size and XXH64 content
// checksum set) holding the protobuf message iac.snapshot.proto.Snapshot
// (common/snapshot/snapshot.proto).
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "common/iac/shard.h"

namespace iac::snapshot {

inline constexpr std::uint32_t kVersion = 1;
// The largest content a file may declare (32 M exemplars of 8 floats).
inline constexpr std::size_t kMaxContentBytes = std::size_t{1} << 30;

// A snapshot or a file that is not one, with what is wrong (and the file).
struct SnapshotError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What a predictor keeps of the last RegionStats of a region.
struct StatsMark {
  RegionId region = 0;
  std::uint64_t step = 0;
  std::uint32_t step_samples = 1;
  bool operator==(const StatsMark&) const = default;
};

struct PredictorSnapshot {
  std::string run_id;
  std::uint32_t instance = 1, instances = 1;
  std::string world;  // the world spec's name, and its dimensions
  std::uint32_t sm_dim = 0, sensor_dim = 0;
  Shard::Snapshot shard;
  std::vector<StatsMark> stats;  // ascending regions
};

// The bytes of the file. zstd level 1: the rows are floats that compress
// little, and the write must stay cheap.
std::string Encode(const PredictorSnapshot& s);
// Throws SnapshotError naming what is wrong: the magic, the version, a
// truncated or corrupt frame (zstd's checksum), bytes after it, a content
// above `max_content` bytes, or a message that does not parse. The shard
// state is checked when loaded (Shard::Load).
PredictorSnapshot Decode(std::string_view bytes, std::size_t max_content = kMaxContentBytes);

// Writes `bytes` to `path` atomically: a temporary file in its directory,
// fsync, rename over `path`, fsync of the directory. Throws SnapshotError
// naming the file and the cause (strerror); the temporary file is removed
// then and `path` is as it was.
void WriteAtomically(const std::filesystem::path& path, std::string_view bytes);
// Reads and decodes a file; SnapshotError messages start with its path.
PredictorSnapshot ReadFile(const std::filesystem::path& path);

// The file of the snapshot before `step` in `dir`: snapshot-<step, 12
// digits>.iacsnap.
std::filesystem::path FileOf(const std::filesystem::path& dir, std::uint64_t step);
struct Listed {
  std::uint64_t step;
  std::filesystem::path path;
};
// The snapshot files of `dir` by name, newest (highest step) first; none
// for a missing directory.
std::vector<Listed> List(const std::filesystem::path& dir);
// Removes all but the newest `keep` snapshot files of `dir`, and the
// temporary files of writes that did not finish. Errors are ignored.
void Prune(const std::filesystem::path& dir, std::size_t keep);

}  // namespace iac::snapshot
