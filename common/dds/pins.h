// Writer pinning on an open domain (docs/topics.md, "Writer tags and pinning"):
// which writers a service takes its samples from.
//
// Every writer of the stack declares a writer tag in its QoS user data: its
// role, its instance name and its run (WriterTag). A sample belongs to the
// run when its writer
//  - declares this run and a role that may write the topic
//    (TopicInfo::writers) (a predictor also one of the run's instance names),
//    and
//  - belongs to the participant pinned to that role's slot: the first one
//    seen declaring it. A role has one slot, except the predictors and the
//    tools (observers): one for each instance name ("predictor",
//    "predictor-2", "foxglove_bridge"). A later participant
//    declaring a slot that is held is foreign while the holder is alive;
//    once the holder is gone (Cyclone disposed it: it left, or its lease ran
//    out after a kill), the next claimant takes the slot: a restarted
//    service.
// Anything else is foreign: refused, counted, and its writer logged once.
// Without DDS Security this keeps out strangers and mistakes, not an
// attacker who can forge a tag and start first (docs/security.md: --secure).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "common/dds/dds.h"
#include "common/dds/status.h"
#include "common/dds/topics.h"

namespace iac::dds {

// The user data of a writer of instance `name` (of `role`) in run `run_id`.
std::string WriterTag(std::string_view role, std::string_view name, std::string_view run_id);

// A writer tag taken apart; nullopt for user data that is not one.
struct ParsedWriterTag {
  std::string role, name, run;
};
std::optional<ParsedWriterTag> ParseWriterTag(std::string_view user_data);

// Whether `name` names a predictor instance of a run of `predictors`:
// "predictor" when there is one, else "predictor-K" for K in 1 ...
// kMaxInstances (instances that join have indices above N).
bool NamesPredictor(std::string_view name, std::uint32_t predictors);

// The identity a matched writer declares: its GUID, its participant's and its
// user data (all empty once the writer is gone).
struct WriterIdentity {
  std::string guid, participant, user_data;
};
WriterIdentity IdentifyWriter(const ReaderBase& reader, dds_instance_handle_t publication);

// The pins of one service, and its verdicts. Not thread-safe: the service
// calls it with its state's mutex held.
class WriterPins {
 public:
  // `participant` is the service's own: it tells which participants are
  // alive. `predictors`: the run's predictor instances. With `open`, every
  // writer of the run id is taken (--no-pinning).
  WriterPins(const Participant& participant, std::string run_id, std::uint32_t predictors,
             bool open = false);

  struct Verdict {
    bool run = false;    // the run's writer: take the sample
    bool first = false;  // the first refusal of this writer: log `reason`
    std::string reason;  // with `first`: why it is foreign, naming the writer's GUID
    std::string name;    // the instance the writer declares (if tagged)
  };
  // The verdict on a sample that `reader` (of `topic`) took from
  // `publication` (its sample info's publication_handle).
  Verdict Check(const ReaderBase& reader, dds_instance_handle_t publication, TopicId topic);
  // Samples refused as foreign so far (any thread may ask).
  std::uint64_t foreign() const { return foreign_.load(); }

 private:
  struct Entry {
    bool run = false;
    bool retry = false;  // foreign only while the pin's holder lives: ask again
    std::string reason, name, participant;
    std::chrono::steady_clock::time_point asked{};
  };
  Entry Judge(const ReaderBase& reader, dds_instance_handle_t publication, TopicId topic);
  // Pins `slot` to `participant` unless a live participant holds it; true
  // if `participant` holds it now.
  bool Pin(const std::string& slot, const std::string& participant);
  bool Alive(const std::string& participant);

  std::string run_id_;
  std::uint32_t predictors_;
  bool open_;
  ReaderBase participants_;  // of the DCPSParticipant built-in topic
  std::unordered_map<dds_instance_handle_t, Entry> verdicts_;
  std::map<std::string, std::string> pins_;  // slot -> participant GUID
  std::atomic<std::uint64_t> foreign_{0};
};

}  // namespace iac::dds
