// Conversions between the idlc-generated C samples and the core's C++ types
// (WorldSpec, SplitEvent, float vectors), with the validation of incoming
// samples: a sample from the network is outside input, so a wrong size, a NaN,
// a value out of range or a foreign run id throws SampleError with the reason,
// and the service refuses the sample (counts it, logs it, learns nothing).
//
// Outgoing samples *view* C++ storage (strings, vectors): build them right
// before Write() and keep the storage alive until it returns.
#pragma once

#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "common/iac/partition.h"
#include "common/iac/policy.h"
#include "common/iac/resume.h"
#include "common/iac/spec.h"
#include "idl/iac.h"

namespace iac::dds {

// An incoming sample that a service refuses; what() says why.
class SampleError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// A view of `v` as a generated float sequence (never freed by Cyclone).
inline dds_sequence_float FloatSeq(std::span<const float> v) {
  dds_sequence_float s{};
  s._maximum = static_cast<std::uint32_t>(v.size());
  s._length = static_cast<std::uint32_t>(v.size());
  s._buffer = const_cast<float*>(v.data());
  s._release = false;
  return s;
}

// A view of `v` as a generated uint64 sequence (never freed by Cyclone).
inline dds_sequence_uint64 U64Seq(std::span<const std::uint64_t> v) {
  dds_sequence_uint64 s{};
  s._maximum = static_cast<std::uint32_t>(v.size());
  s._length = static_cast<std::uint32_t>(v.size());
  s._buffer = const_cast<std::uint64_t*>(v.data());
  s._release = false;
  return s;
}

// The values of a received uint64 sequence.
inline std::span<const std::uint64_t> Values(const dds_sequence_uint64& s) {
  return {s._buffer, s._buffer ? s._length : 0u};
}

// A view of `s` as a generated string field.
inline char* Str(const std::string& s) { return const_cast<char*>(s.c_str()); }

// The values of a received float sequence.
inline std::span<const float> Values(const dds_sequence_float& s) {
  return {s._buffer, s._buffer ? s._length : 0u};
}

// A received string field (null-safe).
inline std::string_view View(const char* s) { return s ? std::string_view(s) : std::string_view(); }

// Throws SampleError unless the sample's run id is `expected`.
void CheckRun(const char* run_id, const std::string& expected);
// Throws SampleError naming `field` unless v is finite.
void CheckFinite(double v, const char* field);
// Throws SampleError naming `field` unless every value is finite.
void CheckFinite(std::span<const float> v, const char* field);

// A world spec sample with its own storage.
class WorldSpecSample {
 public:
  WorldSpecSample(const WorldSpec& spec, const std::string& run_id, std::uint64_t steps);
  const iac_msgs_WorldSpec& get() const { return sample_; }

 private:
  std::string run_id_;
  WorldSpec spec_;
  std::vector<iac_msgs_Channel> motors_, sensors_;
  std::vector<std::vector<std::uint32_t>> dims_;
  std::vector<iac_msgs_Primitive> primitives_;
  iac_msgs_WorldSpec sample_{};
};

// The spec a sample declares; throws SampleError naming the field if it is
// inconsistent (WorldSpec::Validate).
WorldSpec ToWorldSpec(const iac_msgs_WorldSpec& m);

// The region split a sample announces; throws SampleError for a non-finite
// cut or child ids that are not two fresh, distinct ids.
SplitEvent ToSplitEvent(const iac_msgs_RegionSplit& m);
// Throws SampleError unless the split's dimension and cut fit `spec`'s SM
// space.
void CheckSplitFits(const SplitEvent& split, const WorldSpec& spec);

// M(step) as a MotorCommand sample; `age`: completed steps whose progress
// the decision did not see; `draws` and `visits`: the policy's state once it
// chose (views: they must outlive the write).
iac_msgs_MotorCommand ToCommand(const Decision& d, const std::string& run_id, std::uint64_t step,
                                std::uint64_t age, std::uint64_t draws,
                                std::span<const std::uint64_t> visits);

// A received LearningProgress as the step protocol's record. Throws
// SampleError for a non-finite value or a step_samples that does not fit
// the split flag.
ProgressRecord ToProgressRecord(const iac_msgs_LearningProgress& m);
// A received RegionStats as the step protocol's record. Throws SampleError
// for a non-finite mean or a step_samples other than 1 or 3.
StatsRecord ToStatsRecord(const iac_msgs_RegionStats& m);
// The sample of a split (views `run_id`).
iac_msgs_RegionSplit ToSample(const SplitEvent& split, const std::string& run_id);

// Throws SampleError unless a Transition's SM(t) and S(t+1) have the sizes
// and ranges `spec` declares.
void CheckTransition(const iac_msgs_Transition& m, const WorldSpec& spec);

}  // namespace iac::dds
