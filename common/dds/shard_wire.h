// The predictor shards' messages on the wire (docs/distribution.md): the
// owners in RegionSplit, RegionHandover both ways, and CopyFilter, which
// tells a replica's copy of a sample from a sample that contradicts it.
#pragma once

#include <cstdint>
#include <deque>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/dds/convert.h"
#include "common/iac/shard.h"

namespace iac::dds {

// A view of `v` as a generated sequence (never freed by Cyclone).
dds_sequence_uint32 U32Seq(std::span<const std::uint32_t> v);
dds_sequence_double DoubleSeq(std::span<const double> v);

// The owners a RegionSplit names for each child (empty with one predictor).
// Throws SampleError for owners that are not ascending, distinct indices.
Owners LeftOwners(const iac_msgs_RegionSplit& m);
Owners RightOwners(const iac_msgs_RegionSplit& m);

// The handover in a sample, checked against the spec (whole rows, finite
// values, a window of the configured size). Throws SampleError.
Handover ToHandover(const iac_msgs_RegionHandover& m, const WorldSpec& spec);

// A RegionHandover sample viewing `h` (which must outlive it).
struct HandoverSample {
  HandoverSample(const Handover& h, const std::string& run_id);
  iac_msgs_RegionHandover sample{};
};

// Remembers a digest of the last `capacity` samples by key, to tell a copy
// (same key, same content: a replica's, or one's own echo) from a sample
// that contradicts one already taken.
class CopyFilter {
 public:
  enum class Seen { kNew, kCopy, kDiffers };
  explicit CopyFilter(std::size_t capacity = 65536) : capacity_(capacity) {}
  Seen Check(std::uint64_t key, std::uint64_t digest);

 private:
  std::size_t capacity_;
  std::unordered_map<std::uint64_t, std::uint64_t> digests_;
  std::deque<std::uint64_t> order_;
};

// A PredictorMembership sample (docs/distribution.md, "Joining and leaving").
struct MembershipMsg {
  enum class Kind : std::uint8_t {
    kJoinRequest = 1,
    kLeaveRequest = 2,
    kAnswer = 3,
    kDecision = 4,
    kSplitsBefore = 5,
    kWithdrawn = 6,
  };
  Kind kind = Kind::kAnswer;
  std::uint32_t epoch = 0;
  MemberChange::Kind change = MemberChange::Kind::kJoin;
  std::uint32_t subject = 0, sender = 0;
  std::uint64_t step = 0, splits = 0;
  // The change a decision (or a request) names.
  MemberChange Change() const { return MemberChange{change, subject, step, epoch}; }
};
// Throws SampleError for a kind or change out of range, an epoch of 0 or an
// instance index outside [1, kMaxInstances].
MembershipMsg ToMembership(const iac_msgs_PredictorMembership& m);
// The sample of `msg` (its run id a view of `run_id`, which must outlive it).
iac_msgs_PredictorMembership MembershipSample(const MembershipMsg& msg, const std::string& run_id);

// Digests of what a copy must repeat exactly, and the keys they go by.
std::uint64_t Digest(const iac_msgs_PredictionError& m);
std::uint64_t Digest(const iac_msgs_RegionSplit& m);
std::uint64_t Digest(const iac_msgs_RegionStats& m);
std::uint64_t Digest(const iac_msgs_Transition& m);
std::uint64_t TransitionDigest(std::span<const float> sm, std::span<const float> s_next);
inline std::uint64_t KeyOf(const iac_msgs_PredictionError& m) { return m.step; }
inline std::uint64_t KeyOf(const iac_msgs_RegionSplit& m) { return m.region; }
inline std::uint64_t KeyOf(const iac_msgs_RegionStats& m) { return m.step << 24 ^ m.region; }

}  // namespace iac::dds
