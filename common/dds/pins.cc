#include "common/dds/pins.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <utility>
#include <vector>

#include "common/iac/ownership.h"

namespace iac::dds {
namespace {

constexpr std::string_view kTagPrefix = "iac-writer ";
constexpr auto kRetry = std::chrono::milliseconds(250);

// The value of `key=` in a space-separated tag; empty if absent.
std::string Field(std::string_view tag, std::string_view key) {
  std::size_t pos = 0;
  while (pos < tag.size()) {
    std::size_t end = tag.find(' ', pos);
    if (end == std::string_view::npos) end = tag.size();
    const std::string_view word = tag.substr(pos, end - pos);
    if (word.size() > key.size() && word.substr(0, key.size()) == key && word[key.size()] == '=') {
      return std::string(word.substr(key.size() + 1));
    }
    pos = end + 1;
  }
  return {};
}

bool MayWrite(TopicId topic, std::string_view role) {
  const auto& w = Info(topic).writers;
  return std::find(w.begin(), w.end(), role) != w.end();
}

std::string Describe(const WriterIdentity& id) {
  return "writer " + id.guid + " (participant " + id.participant + ")";
}

}  // namespace

std::string WriterTag(std::string_view role, std::string_view name, std::string_view run_id) {
  return std::string(kTagPrefix) + "role=" + std::string(role) + " name=" + std::string(name) +
         " run=" + std::string(run_id);
}

std::optional<ParsedWriterTag> ParseWriterTag(std::string_view user_data) {
  if (user_data.substr(0, kTagPrefix.size()) != kTagPrefix) return std::nullopt;
  const std::string_view rest = user_data.substr(kTagPrefix.size());
  ParsedWriterTag t{Field(rest, "role"), Field(rest, "name"), Field(rest, "run")};
  if (t.role.empty() || t.name.empty() || t.run.empty()) return std::nullopt;
  return t;
}

bool NamesPredictor(std::string_view name, std::uint32_t predictors) {
  if (predictors <= 1) return name == kPredictor;
  // Instances that join later have indices above N (docs/distribution.md).
  for (std::uint32_t k = 1; k <= kMaxInstances; ++k) {
    if (name == std::string(kPredictor) + "-" + std::to_string(k)) return true;
  }
  return false;
}

WriterIdentity IdentifyWriter(const ReaderBase& reader, dds_instance_handle_t publication) {
  WriterIdentity id;
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader.get(), publication);
  if (!ep) return id;
  id.guid = GuidHex(ep->key);
  id.participant = GuidHex(ep->participant_key);
  void* value = nullptr;
  std::size_t size = 0;
  if (ep->qos && dds_qget_userdata(ep->qos, &value, &size) && value) {
    id.user_data.assign(static_cast<const char*>(value), size);
    dds_free(value);
  }
  dds_builtintopic_free_endpoint(ep);
  return id;
}

WriterPins::WriterPins(const Participant& participant, std::string run_id, std::uint32_t predictors,
                       bool open)
    : run_id_(std::move(run_id)),
      predictors_(predictors),
      open_(open),
      participants_(participant, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, Qos()) {}

WriterPins::Verdict WriterPins::Check(const ReaderBase& reader, dds_instance_handle_t publication,
                                      TopicId topic) {
  if (open_) return {true, false, {}, {}};
  auto it = verdicts_.find(publication);
  if (it == verdicts_.end()) {  // a writer not seen before: ask discovery
    it = verdicts_.emplace(publication, Judge(reader, publication, topic)).first;
    it->second.asked = std::chrono::steady_clock::now();
    if (!it->second.run) {
      ++foreign_;
      return {false, true, it->second.reason, it->second.name};
    }
  } else if (it->second.retry) {  // refused while its slot's holder lived: ask again now and then
    const auto now = std::chrono::steady_clock::now();
    if (now - it->second.asked >= kRetry) {
      it->second = Judge(reader, publication, topic);
      it->second.asked = now;
    }
  }
  const Entry& e = it->second;
  if (!e.run) ++foreign_;
  return {e.run, false, {}, e.name};
}

WriterPins::Entry WriterPins::Judge(const ReaderBase& reader, dds_instance_handle_t publication,
                                    TopicId topic) {
  Entry e;
  const WriterIdentity id = IdentifyWriter(reader, publication);
  const std::string topic_name = Info(topic).name;
  if (id.guid.empty()) {
    e.reason = "a writer of " + topic_name + " that was gone before it could be identified";
    return e;
  }
  e.participant = id.participant;
  const std::optional<ParsedWriterTag> tag = ParseWriterTag(id.user_data);
  if (!tag) {
    e.reason = Describe(id) + " declares no writer tag: not a service of run '" + run_id_ + "'";
  } else if (tag->run != run_id_) {
    e.reason = Describe(id) + " belongs to run '" + tag->run + "'";
  } else if (!MayWrite(topic, tag->role)) {
    e.reason =
        Describe(id) + " declares role " + tag->role + ", which does not write " + topic_name;
  } else if (tag->role == kPredictor && !NamesPredictor(tag->name, predictors_)) {
    e.reason = Describe(id) + " declares '" + tag->name + "', not a predictor of this run (" +
               std::to_string(predictors_) + " instance(s))";
  } else {
    e.name = tag->name;
    // One participant per role, but one per instance of the predictors and
    // of the tools (observers such as the Foxglove bridge, each its own).
    const bool per_instance = tag->role == kPredictor || tag->role == kTool;
    const std::string slot = per_instance ? tag->name : tag->role;
    e.run = Pin(slot, id.participant);
    if (!e.run) {
      e.retry = true;
      e.reason = Describe(id) + " declares to be the " + slot + " of run '" + run_id_ +
                 "', which participant " + pins_[slot] + " already is";
    }
  }
  return e;
}

bool WriterPins::Pin(const std::string& slot, const std::string& participant) {
  auto it = pins_.find(slot);
  if (it == pins_.end()) {
    pins_.emplace(slot, participant);
    return true;
  }
  if (it->second == participant) return true;
  if (Alive(it->second)) return false;
  spdlog::info("the {} of run '{}' moves from participant {} (gone) to {}", slot, run_id_,
               it->second, participant);
  it->second = participant;
  return true;
}

bool WriterPins::Alive(const std::string& participant) {
  constexpr std::size_t kBatch = 64;
  std::vector<void*> buf(kBatch, nullptr);
  std::vector<dds_sample_info_t> info(kBatch);
  const std::uint32_t mask = DDS_ANY_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ALIVE_INSTANCE_STATE;
  const dds_return_t n =
      dds_read_mask(participants_.get(), buf.data(), info.data(), kBatch, kBatch, mask);
  if (n < 0) return true;  // cannot tell: keep the pin
  bool alive = false;
  for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
    const auto* p = static_cast<const dds_builtintopic_participant_t*>(buf[i]);
    if (info[i].valid_data && GuidHex(p->key) == participant) alive = true;
  }
  dds_return_loan(participants_.get(), buf.data(), n);
  // More participants than one batch, and the pinned one not among these:
  // keep the pin rather than guess.
  return alive || static_cast<std::size_t>(n) == kBatch;
}

}  // namespace iac::dds
