#include "common/dds/discovery.h"

namespace iac::dds {

Discovery::Discovery(const Participant& p)
    : self_(p.guid()),
      publications_(p, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, Qos()),
      subscriptions_(p, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, Qos()) {}

std::vector<Endpoint> Discovery::Writers() { return Read(publications_); }
std::vector<Endpoint> Discovery::Readers() { return Read(subscriptions_); }

namespace {

Endpoint FromBuiltin(const dds_builtintopic_endpoint_t& e) {
  Endpoint ep{e.topic_name ? e.topic_name : "", e.type_name ? e.type_name : "", GuidHex(e.key),
              GuidHex(e.participant_key), ""};
  void* value = nullptr;
  std::size_t size = 0;
  if (e.qos && dds_qget_userdata(e.qos, &value, &size) && value) {
    ep.user_data.assign(static_cast<const char*>(value), size);
    dds_free(value);
  }
  return ep;
}

}  // namespace

std::vector<Endpoint> Discovery::Read(ReaderBase& r) {
  const std::uint32_t mask = DDS_ANY_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ALIVE_INSTANCE_STATE;
  // Read (not take): the instances stay for the next call. A batch that
  // comes back full is read again, twice as large, until every one fits.
  for (std::size_t batch = 256;; batch *= 2) {
    std::vector<void*> buf(batch, nullptr);
    std::vector<dds_sample_info_t> info(batch);
    const auto max = static_cast<std::uint32_t>(batch);
    const dds_return_t n =
        Check(dds_read_mask(r.get(), buf.data(), info.data(), batch, max, mask), "dds_read_mask");
    std::vector<Endpoint> out;
    for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
      if (!info[i].valid_data) continue;
      Endpoint ep = FromBuiltin(*static_cast<const dds_builtintopic_endpoint_t*>(buf[i]));
      if (ep.participant != self_) out.push_back(std::move(ep));
    }
    if (n > 0) dds_return_loan(r.get(), buf.data(), n);
    if (static_cast<std::size_t>(n) < batch) return out;
  }
}

}  // namespace iac::dds
