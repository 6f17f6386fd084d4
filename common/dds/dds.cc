#include "common/dds/dds.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <cstring>

namespace iac::dds {

DdsError::DdsError(const std::string& call, dds_return_t code)
    : std::runtime_error(call + ": " + dds_strretcode(code)), call_(call), code_(code) {}

void Entity::Reset() noexcept {
  if (handle_ <= 0) return;
  const dds_return_t rc = dds_delete(handle_);
  // A child goes with its parent: deleting it afterwards reports a bad or
  // deleted handle, which is not a failure worth a warning.
  if (rc == DDS_RETCODE_BAD_PARAMETER || rc == DDS_RETCODE_ALREADY_DELETED) {
    spdlog::debug("dds_delete({}): {} (deleted with its parent)", handle_, dds_strretcode(rc));
  } else if (rc < 0) {
    spdlog::warn("dds_delete({}) failed: {}", handle_, dds_strretcode(rc));
  }
  handle_ = 0;
}

Qos::Qos() : qos_(dds_create_qos()) {
  if (!qos_) throw DdsError("dds_create_qos", DDS_RETCODE_OUT_OF_RESOURCES);
}

Qos::Qos(const Qos& o) : Qos() { dds_copy_qos(qos_.get(), o.qos_.get()); }

Qos& Qos::operator=(const Qos& o) {
  if (this != &o) {
    Qos copy(o);
    *this = std::move(copy);
  }
  return *this;
}

Qos& Qos::Reliable(dds_duration_t max_blocking) {
  dds_qset_reliability(qos_.get(), DDS_RELIABILITY_RELIABLE, max_blocking);
  return *this;
}
Qos& Qos::BestEffort() {
  dds_qset_reliability(qos_.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  return *this;
}
Qos& Qos::KeepAll() {
  dds_qset_history(qos_.get(), DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  return *this;
}
Qos& Qos::KeepLast(std::int32_t depth) {
  dds_qset_history(qos_.get(), DDS_HISTORY_KEEP_LAST, depth);
  return *this;
}
Qos& Qos::Volatile() {
  dds_qset_durability(qos_.get(), DDS_DURABILITY_VOLATILE);
  return *this;
}
Qos& Qos::TransientLocal(std::int32_t late_joiner_depth) {
  dds_qset_durability(qos_.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  if (late_joiner_depth <= 0) {
    dds_qset_durability_service(qos_.get(), 0, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED,
                                DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  } else {
    dds_qset_durability_service(qos_.get(), 0, DDS_HISTORY_KEEP_LAST, late_joiner_depth,
                                DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  }
  return *this;
}
Qos& Qos::UserData(const std::string& data) {
  dds_qset_userdata(qos_.get(), data.data(), data.size());
  return *this;
}
Qos& Qos::IgnoreOwnParticipant() {
  dds_qset_ignorelocal(get(), DDS_IGNORELOCAL_PARTICIPANT);
  return *this;
}

Qos& Qos::EntityName(const std::string& name) {
  dds_qset_entity_name(qos_.get(), name.c_str());
  return *this;
}

Qos StreamQos() {
  Qos q;
  q.Reliable().KeepAll().Volatile();
  return q;
}

Qos LatchedQos() {
  Qos q;
  q.Reliable().KeepAll().TransientLocal(0);
  return q;
}

Qos StateQos() {
  Qos q;
  q.Reliable().KeepAll().TransientLocal(1);
  return q;
}

Qos HeartbeatQos() {
  Qos q;
  q.BestEffort().KeepLast(8).Volatile();
  return q;
}

std::string GuidHex(const dds_guid_t& guid) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (std::uint8_t b : guid.v) {
    out.push_back(digits[b >> 4]);
    out.push_back(digits[b & 15]);
  }
  return out;
}

Participant::Participant(dds_domainid_t domain)
    : Entity(dds_create_participant(domain, nullptr, nullptr), "dds_create_participant"),
      domain_(domain) {}

std::string Participant::guid() const {
  dds_guid_t g;
  Check(dds_get_guid(get(), &g), "dds_get_guid");
  return GuidHex(g);
}

namespace {
std::atomic<bool> g_batching{false};
}  // namespace

void EnableWriteBatching() {
  dds_write_set_batch(true);
  g_batching.store(true);
}

bool WriteBatching() { return g_batching.load(std::memory_order_relaxed); }

bool WriterBase::WaitForAcks(std::chrono::milliseconds timeout) const {
  const dds_return_t rc = dds_wait_for_acks(get(), DDS_MSECS(timeout.count()));
  if (rc == DDS_RETCODE_TIMEOUT) return false;
  Check(rc, "dds_wait_for_acks");
  return true;
}

void WriterBase::Flush() { dds_write_flush(get()); }  // returns nothing in 0.10

WriterBase::WriterBase(const Participant& p, dds_entity_t topic, const Qos& qos)
    : Entity(dds_create_writer(p.get(), topic, qos.get(), nullptr), "dds_create_writer") {}

std::uint32_t WriterBase::matched() const {
  dds_publication_matched_status_t st;
  Check(dds_get_publication_matched_status(get(), &st), "dds_get_publication_matched_status");
  return st.current_count;
}

std::vector<std::string> WriterBase::MatchedReaderUserData() const {
  std::vector<dds_instance_handle_t> handles(16);
  for (;;) {
    const dds_return_t n =
        Check(dds_get_matched_subscriptions(get(), handles.data(), handles.size()),
              "dds_get_matched_subscriptions");
    if (static_cast<std::size_t>(n) <= handles.size()) {
      handles.resize(static_cast<std::size_t>(n));
      break;
    }
    handles.resize(static_cast<std::size_t>(n));
  }
  std::vector<std::string> out;
  for (dds_instance_handle_t ih : handles) {
    dds_builtintopic_endpoint_t* ep = dds_get_matched_subscription_data(get(), ih);
    if (!ep) continue;  // unmatched in between
    void* value = nullptr;
    std::size_t size = 0;
    std::string data;
    if (ep->qos && dds_qget_userdata(ep->qos, &value, &size) && value) {
      data.assign(static_cast<const char*>(value), size);
      dds_free(value);
    }
    dds_builtintopic_free_endpoint(ep);
    out.push_back(std::move(data));
  }
  return out;
}

Listener::Listener(void (*f)(dds_entity_t reader, void* arg), void* arg)
    : l_(dds_create_listener(arg)) {
  if (!l_) throw DdsError("dds_create_listener", DDS_RETCODE_OUT_OF_RESOURCES);
  dds_lset_data_available(l_.get(), f);
}

ReaderBase::ReaderBase(const Participant& p, dds_entity_t topic, const Qos& qos,
                       const Listener* listener)
    : Entity(dds_create_reader(p.get(), topic, qos.get(), listener ? listener->get() : nullptr),
             "dds_create_reader") {
  condition_ = Check(dds_create_readcondition(get(), DDS_ANY_STATE), "dds_create_readcondition");
}

std::uint32_t ReaderBase::matched() const {
  dds_subscription_matched_status_t st;
  Check(dds_get_subscription_matched_status(get(), &st), "dds_get_subscription_matched_status");
  return st.current_count;
}

std::string ReaderBase::WriterParticipant(dds_instance_handle_t publication) const {
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(get(), publication);
  if (!ep) return {};
  std::string out = GuidHex(ep->participant_key);
  dds_builtintopic_free_endpoint(ep);
  return out;
}

std::int32_t ReaderBase::TakeLoan(void** buf, dds_sample_info_t* info, std::int32_t n) {
  return Check(
      dds_take(get(), buf, info, static_cast<std::size_t>(n), static_cast<std::uint32_t>(n)),
      "dds_take");
}

void ReaderBase::ReturnLoan(void** buf, std::int32_t n) noexcept {
  if (n <= 0) return;
  const dds_return_t rc = dds_return_loan(get(), buf, n);
  if (rc < 0) spdlog::warn("dds_return_loan failed: {}", dds_strretcode(rc));
}

GuardCondition::GuardCondition(const Participant& p)
    : Entity(dds_create_guardcondition(p.get()), "dds_create_guardcondition") {}

void GuardCondition::Trigger() {
  Check(dds_set_guardcondition(get(), true), "dds_set_guardcondition");
}

bool GuardCondition::TakeTriggered() {
  bool triggered = false;
  Check(dds_take_guardcondition(get(), &triggered), "dds_take_guardcondition");
  return triggered;
}

WaitSet::WaitSet(const Participant& p)
    : Entity(dds_create_waitset(p.get()), "dds_create_waitset") {}

void WaitSet::Attach(dds_entity_t condition, dds_attach_t tag) {
  Check(dds_waitset_attach(get(), condition, tag), "dds_waitset_attach");
}

std::vector<dds_attach_t> WaitSet::Wait(dds_duration_t timeout) {
  dds_attach_t xs[32];
  const dds_return_t n = Check(dds_waitset_wait(get(), xs, 32, timeout), "dds_waitset_wait");
  return std::vector<dds_attach_t>(xs, xs + std::min<dds_return_t>(n, 32));
}

}  // namespace iac::dds
