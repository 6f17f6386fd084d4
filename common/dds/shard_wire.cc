#include "common/dds/shard_wire.h"

#include <algorithm>
#include <bit>
#include <cmath>

namespace iac::dds {
namespace {

Owners OwnersOf(const dds_sequence_uint32& s, const char* field) {
  Owners o(s._buffer, s._buffer + (s._buffer ? s._length : 0u));
  for (std::size_t i = 0; i < o.size(); ++i) {
    if (o[i] == 0 || (i > 0 && o[i] <= o[i - 1])) {
      throw SampleError(std::string(field) + " are not ascending, distinct instance indices");
    }
  }
  return o;
}

// FNV-1a over 64-bit words.
class Hasher {
 public:
  Hasher& Add(std::uint64_t v) {
    for (int i = 0; i < 8; ++i, v >>= 8) h_ = (h_ ^ (v & 0xff)) * 0x100000001b3ull;
    return *this;
  }
  Hasher& Add(double v) { return Add(std::bit_cast<std::uint64_t>(v)); }
  Hasher& Add(std::span<const float> v) {
    for (float x : v) Add(std::uint64_t{std::bit_cast<std::uint32_t>(x)});
    return Add(std::uint64_t{v.size()});
  }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ull;
};

}  // namespace

dds_sequence_uint32 U32Seq(std::span<const std::uint32_t> v) {
  dds_sequence_uint32 s{};
  s._maximum = s._length = static_cast<std::uint32_t>(v.size());
  s._buffer = const_cast<std::uint32_t*>(v.data());
  s._release = false;
  return s;
}

dds_sequence_double DoubleSeq(std::span<const double> v) {
  dds_sequence_double s{};
  s._maximum = s._length = static_cast<std::uint32_t>(v.size());
  s._buffer = const_cast<double*>(v.data());
  s._release = false;
  return s;
}

Owners LeftOwners(const iac_msgs_RegionSplit& m) { return OwnersOf(m.left_owners, "left_owners"); }
Owners RightOwners(const iac_msgs_RegionSplit& m) {
  return OwnersOf(m.right_owners, "right_owners");
}

Handover ToHandover(const iac_msgs_RegionHandover& m, const WorldSpec& spec) {
  Handover h;
  h.step = m.step;
  h.owners = OwnersOf(m.owners, "owners");
  h.state.region = m.region;
  const auto rows = Values(m.rows);
  CheckFinite(rows, "rows");
  const std::size_t stride = spec.sm_dim() + spec.sensor_dim();
  if (rows.size() % stride != 0) {
    throw SampleError("rows hold " + std::to_string(rows.size()) +
                      " values, not whole exemplars of " + std::to_string(stride));
  }
  h.state.rows.assign(rows.begin(), rows.end());
  const std::span<const double> ring(m.error_ring._buffer,
                                     m.error_ring._buffer ? m.error_ring._length : 0u);
  for (double e : ring) CheckFinite(e, "error_ring");
  CheckFinite(m.recent_sum, "recent_sum");
  CheckFinite(m.older_sum, "older_sum");
  h.state.errors =
      ErrorWindow::State{{ring.begin(), ring.end()}, m.errors, m.recent_sum, m.older_sum};
  h.state.retry_at = m.retry_at;
  return h;
}

HandoverSample::HandoverSample(const Handover& h, const std::string& run_id) {
  sample.region = h.state.region;
  sample.run_id = Str(run_id);
  sample.step = h.step;
  sample.owners = U32Seq(h.owners);
  sample.rows = FloatSeq(h.state.rows);
  sample.error_ring = DoubleSeq(h.state.errors.ring);
  sample.errors = h.state.errors.count;
  sample.recent_sum = h.state.errors.recent_sum;
  sample.older_sum = h.state.errors.older_sum;
  sample.retry_at = h.state.retry_at;
}

CopyFilter::Seen CopyFilter::Check(std::uint64_t key, std::uint64_t digest) {
  const auto [it, added] = digests_.emplace(key, digest);
  if (!added) return it->second == digest ? Seen::kCopy : Seen::kDiffers;
  order_.push_back(key);
  if (order_.size() > capacity_) {
    digests_.erase(order_.front());
    order_.pop_front();
  }
  return Seen::kNew;
}

std::uint64_t Digest(const iac_msgs_PredictionError& m) {
  return Hasher()
      .Add(std::uint64_t{m.region})
      .Add(m.error)
      .Add(m.progress)
      .Add(m.mean_error)
      .Add(std::uint64_t{m.caused_split})
      .value();
}

std::uint64_t Digest(const iac_msgs_RegionSplit& m) {
  return Hasher()
      .Add(m.step)
      .Add(std::uint64_t{m.left} << 32 | m.right)
      .Add(std::uint64_t{m.dim})
      .Add(m.cut)
      .Add(std::uint64_t{m.left_count} << 32 | m.right_count)
      .value();
}

std::uint64_t Digest(const iac_msgs_RegionStats& m) {
  return Hasher()
      .Add(m.exemplars)
      .Add(Values(m.mean_outcome))
      .Add(std::uint64_t{m.step_samples})
      .value();
}

std::uint64_t TransitionDigest(std::span<const float> sm, std::span<const float> s_next) {
  return Hasher().Add(sm).Add(s_next).value();
}

std::uint64_t Digest(const iac_msgs_Transition& m) {
  return TransitionDigest(Values(m.sm), Values(m.s_next));
}

MembershipMsg ToMembership(const iac_msgs_PredictorMembership& m) {
  if (m.kind < 1 || m.kind > 6) {
    throw SampleError("membership kind " + std::to_string(m.kind) + " is not in [1, 6]");
  }
  if (m.change < 1 || m.change > 2) {
    throw SampleError("membership change " + std::to_string(m.change) + " is not 1 or 2");
  }
  if (m.epoch == 0) throw SampleError("membership epoch 0 (they start at 1)");
  for (std::uint32_t i : {m.subject, m.sender}) {
    if (i < 1 || i > kMaxInstances) {
      throw SampleError("predictor instance " + std::to_string(i) + " is not in [1, " +
                        std::to_string(kMaxInstances) + "]");
    }
  }
  MembershipMsg msg;
  msg.kind = static_cast<MembershipMsg::Kind>(m.kind);
  msg.epoch = m.epoch;
  msg.change = static_cast<MemberChange::Kind>(m.change);
  msg.subject = m.subject;
  msg.sender = m.sender;
  msg.step = m.step;
  msg.splits = m.splits;
  return msg;
}

iac_msgs_PredictorMembership MembershipSample(const MembershipMsg& msg, const std::string& run_id) {
  iac_msgs_PredictorMembership s{};
  s.run_id = Str(run_id);
  s.epoch = msg.epoch;
  s.kind = static_cast<std::uint8_t>(msg.kind);
  s.change = static_cast<std::uint8_t>(msg.change);
  s.subject = msg.subject;
  s.sender = msg.sender;
  s.step = msg.step;
  s.splits = msg.splits;
  return s;
}

}  // namespace iac::dds
