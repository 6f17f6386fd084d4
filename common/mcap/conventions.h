// How this project fills MCAP's free-form fields (docs/mcap.md): the names
// the recorder writes and the tools read, in one place.
#pragma once

#include <string_view>

namespace iac::mcap {

// Header.profile: none of the well-known profiles ("ros2" would require
// ros2msg/ros2idl schemas and a YAML QoS key).
inline constexpr std::string_view kProfile = "";
// Schema.encoding, with Schema.name the IDL type's scoped name
// ("iac_msgs::Transition") and Schema.data the IDL text that defines it.
inline constexpr std::string_view kSchemaEncodingOmgIdl = "omgidl";
// Channel.message_encoding: each message is the sample's serialized bytes
// as DDS carries them (XCDR with its 4-byte encapsulation header).
inline constexpr std::string_view kMessageEncodingCdr = "cdr";

// Channel.metadata keys: the DDS topic the channel records and the QoS the
// recorder's reader matched with (values in the words of the DDS spec).
namespace channel_key {
inline constexpr std::string_view kTypeName = "dds.type_name";       // "iac_msgs::Transition"
inline constexpr std::string_view kPartition = "dds.partition";      // "" or a name
inline constexpr std::string_view kReliability = "qos.reliability";  // "reliable" | "best_effort"
inline constexpr std::string_view kDurability =
    "qos.durability";                                        // "volatile" | "transient_local" | ...
inline constexpr std::string_view kHistory = "qos.history";  // "keep_last" | "keep_all"
inline constexpr std::string_view kHistoryDepth = "qos.history_depth";  // "16"
inline constexpr std::string_view kDeadline = "qos.deadline_ns";  // "" (infinite) or nanoseconds
}  // namespace channel_key

}  // namespace iac::mcap
