// The one C++ layer over the Cyclone DDS C API (docs/topics.md): RAII entities that dds_delete
// themselves, typed writers and readers over the idlc topic descriptors, waitsets and guard
// conditions, and return codes turned into exceptions that name the call. Nothing above this file
// calls the C API's entity functions directly.
#pragma once

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace iac::dds {

// A Cyclone call that failed: what() is "<call>: <dds_strretcode(code)>".
class DdsError : public std::runtime_error {
 public:
  DdsError(const std::string& call, dds_return_t code);
  const std::string& call() const { return call_; }
  dds_return_t code() const { return code_; }

 private:
  std::string call_;
  dds_return_t code_;
};

// Returns `rc` when it is not an error (entity handles, counts), and throws
// DdsError naming `call` when it is negative.
inline dds_return_t Check(dds_return_t rc, const char* call) {
  if (rc < 0) throw DdsError(call, rc);
  return rc;
}

// Owns one entity handle; deleting it deletes its children too. Destruction
// never throws: a failed dds_delete is logged. Move-only.
class Entity {
 public:
  Entity() = default;
  // Takes ownership of `handle`, the result of `call`; throws DdsError if it
  // is an error code.
  Entity(dds_entity_t handle, const char* call) : handle_(Check(handle, call)) {}
  ~Entity() { Reset(); }
  Entity(Entity&& o) noexcept : handle_(std::exchange(o.handle_, 0)) {}
  Entity& operator=(Entity&& o) noexcept {
    if (this != &o) {
      Reset();
      handle_ = std::exchange(o.handle_, 0);
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  dds_entity_t get() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }
  // Deletes the entity now (logged on failure); the handle becomes empty.
  void Reset() noexcept;

 private:
  dds_entity_t handle_ = 0;
};

// An owned dds_qos_t; the profiles below build the ones the topics use.
class Qos {
 public:
  Qos();
  Qos(const Qos& o);
  Qos& operator=(const Qos& o);
  Qos(Qos&&) noexcept = default;
  Qos& operator=(Qos&&) noexcept = default;
  ~Qos() = default;

  const dds_qos_t* get() const { return qos_.get(); }
  dds_qos_t* get() { return qos_.get(); }

  Qos& Reliable(dds_duration_t max_blocking = DDS_SECS(10));
  Qos& BestEffort();
  Qos& KeepAll();
  Qos& KeepLast(std::int32_t depth);
  Qos& Volatile();
  // TRANSIENT_LOCAL with the history a late joiner gets (docs/topics.md: it
  // is the durability-service history that counts, not the writer's). depth <= 0
  // means KEEP_ALL.
  Qos& TransientLocal(std::int32_t late_joiner_depth);
  // Opaque bytes readers and writers carry in discovery (we put the role).
  Qos& UserData(const std::string& data);
  Qos& EntityName(const std::string& name);
  // A reader that never receives what its own participant writes.
  Qos& IgnoreOwnParticipant();

 private:
  struct Deleter {
    void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
  };
  std::unique_ptr<dds_qos_t, Deleter> qos_;
};

// The QoS profiles (docs/topics.md says which topic uses which).
// Lockstep streams: every sample delivered, in order, none kept for late
// joiners.
Qos StreamQos();
// Events a late joiner must replay in full (region splits, the world spec):
// reliable, TRANSIENT_LOCAL with a KEEP_ALL durability-service history; each
// split is an instance of its own.
Qos LatchedQos();
// State whose latest value a late joiner needs (learning progress and
// region statistics per region instance; the sensor state, where a restarted
// selector resumes): every sample delivered to the readers that are there,
// and the latest of each instance kept for late joiners.
Qos StateQos();
// Status heartbeats: best effort, volatile, the last few per instance.
Qos HeartbeatQos();

// A GUID as 32 hex digits.
std::string GuidHex(const dds_guid_t& guid);

// A domain participant.
class Participant : public Entity {
 public:
  explicit Participant(dds_domainid_t domain);
  dds_domainid_t domain() const { return domain_; }
  // The participant's GUID (GuidHex), as its writers' samples name it.
  std::string guid() const;

 private:
  dds_domainid_t domain_;
};

// Maps an idlc-generated C type to its descriptor; specialised in topics.h.
template <class T>
struct TopicTraits;

// A topic of type T.
template <class T>
class Topic : public Entity {
 public:
  Topic(const Participant& p, const std::string& name, const Qos& qos)
      : Entity(dds_create_topic(p.get(), TopicTraits<T>::descriptor(), name.c_str(), qos.get(),
                                nullptr),
               "dds_create_topic"),
        name_(name) {}
  const std::string& name() const { return name_; }

 private:
  std::string name_;
};

// Write batching (dds_write_set_batch), for this whole process: a write
// then only queues its message in the writer's packet, which goes out when
// it is full or on Flush(). Writers send at once all the same (Write flushes)
// unless they are Deferred(). Call after the first participant exists.
void EnableWriteBatching();
bool WriteBatching();

// The untyped half of a writer: matching, for readiness checks.
class WriterBase : public Entity {
 public:
  WriterBase(const Participant& p, dds_entity_t topic, const Qos& qos);
  // Readers currently matched.
  std::uint32_t matched() const;
  // The user data of each matched reader (empty for readers without any).
  std::vector<std::string> MatchedReaderUserData() const;
  // Sends what the writer has queued (write batching).
  void Flush();
  // Waits until every matched reader has acknowledged what was written, for
  // at most `timeout`; false if some has not.
  bool WaitForAcks(std::chrono::milliseconds timeout) const;
  // With write batching on, Write() leaves the sample queued until Flush()
  // (or until a packet is full).
  void Defer() { deferred_ = true; }

 protected:
  void AfterWrite() {
    if (!deferred_ && WriteBatching()) Flush();
  }

 private:
  bool deferred_ = false;
};

// Writes samples of the generated C type T.
template <class T>
class Writer : public WriterBase {
 public:
  Writer(const Participant& p, const Topic<T>& topic, const Qos& qos)
      : WriterBase(p, topic.get(), qos) {}
  void Write(const T& sample) {
    Check(dds_write(get(), &sample), "dds_write");
    AfterWrite();
  }
};

// An owned dds_listener_t with a data-available callback, for readers. The
// callback runs on the Cyclone thread that delivers the sample: the receive
// thread for a sample from another process, the writing thread itself for a
// sample written in this process (so it must not block on what that writer
// may hold).
class Listener {
 public:
  // Calls `f(reader, arg)` whenever a reader with this listener gets data.
  Listener(void (*f)(dds_entity_t reader, void* arg), void* arg);
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;
  const dds_listener_t* get() const { return l_.get(); }

 private:
  struct Deleter {
    void operator()(dds_listener_t* l) const { dds_delete_listener(l); }
  };
  std::unique_ptr<dds_listener_t, Deleter> l_;
};

// The untyped half of a reader: its read condition, for waitsets.
class ReaderBase : public Entity {
 public:
  // `listener` (may be null) is copied into the reader.
  ReaderBase(const Participant& p, dds_entity_t topic, const Qos& qos,
             const Listener* listener = nullptr);
  // A condition that is triggered while the reader holds any sample. It is a
  // child of the reader and goes with it.
  dds_entity_t condition() const { return condition_; }
  // Writers currently matched.
  std::uint32_t matched() const;
  // The GUID (GuidHex) of the participant of the matched writer
  // `publication` (a sample's publication_handle); empty once it is gone.
  std::string WriterParticipant(dds_instance_handle_t publication) const;

 protected:
  // Takes up to `n` loaned samples; returns the count.
  std::int32_t TakeLoan(void** buf, dds_sample_info_t* info, std::int32_t n);
  void ReturnLoan(void** buf, std::int32_t n) noexcept;

 private:
  dds_entity_t condition_ = 0;
};

// Reads samples of the generated C type T.
template <class T>
class Reader : public ReaderBase {
 public:
  Reader(const Participant& p, const Topic<T>& topic, const Qos& qos,
         const Listener* listener = nullptr)
      : ReaderBase(p, topic.get(), qos, listener) {}

  // Takes every sample the reader holds, calling f(const T&, const
  // dds_sample_info_t&) for each one with valid data, in the reader's order.
  // The samples are loaned: `f` must copy what it keeps. Returns the count
  // of valid samples.
  template <class F>
  std::size_t TakeAll(F&& f) {
    constexpr std::int32_t kBatch = 64;
    std::size_t valid = 0;
    for (;;) {
      void* buf[kBatch] = {};
      dds_sample_info_t info[kBatch];
      const std::int32_t n = TakeLoan(buf, info, kBatch);
      struct Loan {
        Reader* r;
        void** b;
        std::int32_t n;
        ~Loan() { r->ReturnLoan(b, n); }
      } loan{this, buf, n};
      for (std::int32_t i = 0; i < n; ++i) {
        if (!info[i].valid_data) continue;
        ++valid;
        f(*static_cast<const T*>(buf[i]), info[i]);
      }
      if (n < kBatch) return valid;
    }
  }
};

// A condition the application triggers, e.g. to wake a waitset on a stop
// request. Trigger() is safe from any thread, but not from a signal handler.
class GuardCondition : public Entity {
 public:
  explicit GuardCondition(const Participant& p);
  void Trigger();
  // Returns whether it was triggered, and resets it.
  bool TakeTriggered();
};

// Blocks until one of its attached conditions triggers.
class WaitSet : public Entity {
 public:
  explicit WaitSet(const Participant& p);
  // Attaches a condition (or entity); `tag` comes back from Wait.
  void Attach(dds_entity_t condition, dds_attach_t tag);
  // Waits up to `timeout` ns; returns the tags of the triggered conditions
  // (empty on timeout).
  std::vector<dds_attach_t> Wait(dds_duration_t timeout);
};

}  // namespace iac::dds
