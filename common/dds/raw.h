// Serialized samples: readers that take each sample's bytes as DDS
// carries them (dds_takecdr: the 4-byte encapsulation header and the CDR
// stream), untyped topics and writers over a topic descriptor, and the
// decoding of such bytes back into the idlc-generated C type with Cyclone's
// own CDR code (dds_stream_normalize_data validates and byte-swaps, then
// dds_stream_read). The recorder stores the bytes; the tools decode them.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/dds/dds.h"
#include "common/dds/topics.h"

namespace iac::dds {

// Bytes that are not a valid serialized sample of the type; what() says why.
class CdrError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A topic the raw layer can record, decode and publish.
struct RawTopic {
  std::string name;       // "iac/transition"
  std::string type_name;  // the IDL scoped name, "iac_msgs::Transition"
  const dds_topic_descriptor_t* desc = nullptr;
  std::optional<TopicId> id;  // set for the stack's own topics
};

// The stack's topics, in TopicTable() order.
const std::vector<RawTopic>& StackRawTopics();
// The stack topic named `name`, or null.
const RawTopic* FindStackTopic(const std::string& name);
// The text of idl/iac.idl, compiled in (the `omgidl` schema of every stack type).
const std::string& StackIdl();

// The QoS of `q` in the words of docs/mcap.md's channel metadata
// (qos.reliability, qos.durability, qos.history, qos.history_depth,
// qos.deadline_ns).
std::vector<std::pair<std::string, std::string>> DescribeQos(const Qos& q);

// A topic of any type, from its descriptor.
class RawTopicEntity : public Entity {
 public:
  RawTopicEntity(const Participant& p, const RawTopic& t, const Qos& qos);
};

// A reader that takes serialized samples.
class RawReader : public ReaderBase {
 public:
  RawReader(const Participant& p, const RawTopicEntity& topic, const Qos& qos)
      : ReaderBase(p, topic.get(), qos) {}
  // Takes every sample the reader holds; calls f(bytes, info) for each one
  // with valid data (the bytes are only valid during the call). Returns the
  // count of valid samples.
  std::size_t TakeAll(
      const std::function<void(std::span<const std::uint8_t>, const dds_sample_info_t&)>& f);
  // The endpoint GUID (GuidHex) of the matched writer `publication`; empty
  // once it is gone.
  std::string WriterGuid(dds_instance_handle_t publication) const;
  // Samples Cyclone reports lost or rejected for this reader so far.
  std::uint64_t LostOrRejected() const;
};

// A writer of any type: Write() takes a decoded sample (the C type).
class RawWriter : public WriterBase {
 public:
  RawWriter(const Participant& p, const RawTopicEntity& topic, const Qos& qos)
      : WriterBase(p, topic.get(), qos) {}
  void Write(const void* sample) { Check(dds_write(get(), sample), "dds_write"); }
  // Waits until every matched reliable reader has acknowledged what was
  // written; false on timeout.
  bool WaitForAcks(dds_duration_t timeout) {
    const dds_return_t rc = dds_wait_for_acks(get(), timeout);
    if (rc == DDS_RETCODE_TIMEOUT) return false;
    Check(rc, "dds_wait_for_acks");
    return true;
  }
};

// A sample decoded from its serialized bytes into the generated C type
// (owned: freed with dds_sample_free). Throws CdrError for bytes that are
// cut short, have an unknown encapsulation, or do not match the type. Beyond
// Cyclone's normalize, every read dds_stream_read will make is checked to
// lie within the bytes, and booleans must be 0 or 1 and enums in range; the
// types must use the member layouts of idl/iac.idl (docs/fuzzing.md).
class DecodedSample {
 public:
  DecodedSample(const dds_topic_descriptor_t* desc, std::span<const std::uint8_t> bytes);
  ~DecodedSample();
  DecodedSample(const DecodedSample&) = delete;
  DecodedSample& operator=(const DecodedSample&) = delete;
  const void* get() const { return sample_; }
  template <class T>
  const T& as() const {
    return *static_cast<const T*>(sample_);
  }

 private:
  const dds_topic_descriptor_t* desc_;
  void* sample_ = nullptr;
};

// A decoded sample of stack topic `id` as JSON (common/dds/json.h).
nlohmann::json SampleJson(TopicId id, const void* sample);

}  // namespace iac::dds
