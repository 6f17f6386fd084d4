// What DDS built-in discovery knows of a domain (docs/tools.md, `iac-tool
// list`): the writers and readers of every participant, from the
// DCPSPublication and DCPSSubscription built-in topics, with the tags the
// stack's endpoints declare in their QoS user data (pins.h, topics.h).
#pragma once

#include <string>
#include <vector>

#include "common/dds/dds.h"

namespace iac::dds {

// One remote writer or reader, as discovery announced it.
struct Endpoint {
  std::string topic, type;  // "iac/transition", "iac_msgs::Transition"
  std::string guid;         // the endpoint's GUID (GuidHex, 32 digits)
  std::string participant;  // its participant's GUID; its first 24 digits are the GUID prefix
  std::string user_data;    // the QoS user data, as declared ("" without any)
};

// Readers of the two built-in topics on a participant, from construction.
class Discovery {
 public:
  explicit Discovery(const Participant& p);
  // Every writer (publications) or reader (subscriptions) alive now,
  // those of `p` itself left out.
  std::vector<Endpoint> Writers();
  std::vector<Endpoint> Readers();

 private:
  std::vector<Endpoint> Read(ReaderBase& r);
  std::string self_;
  ReaderBase publications_, subscriptions_;
};

}  // namespace iac::dds
