#include "services/tools/edit.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <ostream>
#include <set>
#include <tuple>

#include "common/cli/cli.h"
#include "common/dds/raw.h"
#include "common/mcap/reader.h"
#include "common/mcap/writer.h"

namespace iac::tools {

std::optional<std::uint64_t> RecordedStep(const mcap::MessageView& v) {
  const dds::RawTopic* t = dds::FindStackTopic(v.channel->topic);
  if (!t || v.channel->message_encoding != "cdr") return std::nullopt;
  try {
    dds::DecodedSample s(t->desc, v.message.data);
    switch (*t->id) {
      case dds::TopicId::kWorldSpec:
        return s.as<iac_msgs_WorldSpec>().step;
      case dds::TopicId::kSensorState:
        return s.as<iac_msgs_SensorState>().step;
      case dds::TopicId::kMotorCommand:
        return s.as<iac_msgs_MotorCommand>().step;
      case dds::TopicId::kTransition:
        return s.as<iac_msgs_Transition>().step;
      case dds::TopicId::kPredictionError:
        return s.as<iac_msgs_PredictionError>().step;
      case dds::TopicId::kRegionSplit:
        return s.as<iac_msgs_RegionSplit>().step;
      case dds::TopicId::kRegionStats:
        return s.as<iac_msgs_RegionStats>().step;
      case dds::TopicId::kLearningProgress:
        return s.as<iac_msgs_LearningProgress>().step;
      case dds::TopicId::kServiceStatus:
        return s.as<iac_msgs_ServiceStatus>().step;
      case dds::TopicId::kRegionHandover:
        return s.as<iac_msgs_RegionHandover>().step;
      case dds::TopicId::kPredictorMembership:
        return s.as<iac_msgs_PredictorMembership>().step;
    }
  } catch (const dds::CdrError&) {
  }
  return std::nullopt;
}

namespace {

void Err(const std::string& s) { std::fprintf(stderr, "iac-tool: %s\n", s.c_str()); }

// The output recording: schemas and channels added once per distinct
// content (a channel is identified by its topic, encoding, schema content
// and metadata), messages copied with their times and sequence.
class Output {
 public:
  explicit Output(const std::string& path) {
    mcap::WriterOptions wo;
    wo.library = "iac-tool";
    wo.flush_period = {};  // chunks close when full: the same input gives the same file
    w_ = mcap::McapWriter::Create(path, wo);
  }

  // The output channel for channel `c` of input `input` (added if new).
  std::uint16_t Channel(std::size_t input, const mcap::Channel& c, const mcap::Schema* schema) {
    auto& id = by_input_[{input, c.id}];
    if (id) return id;
    const std::uint16_t sid =
        schema ? w_->AddSchema(schema->name, schema->encoding, schema->data) : 0;
    const auto key = std::make_tuple(c.topic, c.message_encoding, sid, c.metadata);
    auto& out = by_content_[key];
    if (!out) out = w_->AddChannel(sid, c.topic, c.message_encoding, c.metadata);
    return id = out;
  }

  void Write(std::uint16_t channel, const mcap::Message& m) {
    mcap::Message copy = m;
    copy.channel_id = channel;
    w_->Write(copy);
    ++messages_;
  }

  // Attachments and metadata records, each distinct one once.
  void Attach(const mcap::Attachment& a) {
    for (const mcap::Attachment& b : attachments_) {
      if (a.name == b.name && a.media_type == b.media_type && a.data == b.data) return;
    }
    attachments_.push_back(a);
    w_->WriteAttachment(a);
  }
  void Note(const mcap::Metadata& m) {
    for (const mcap::Metadata& n : metadata_) {
      if (n == m) return;
    }
    metadata_.push_back(m);
    w_->WriteMetadata(m);
  }

  void Close() { w_->Close(); }
  std::uint64_t messages() const { return messages_; }
  std::size_t channels() const { return w_->channels().size(); }

 private:
  std::unique_ptr<mcap::McapWriter> w_;
  std::map<std::pair<std::size_t, std::uint16_t>, std::uint16_t> by_input_;
  std::map<std::tuple<std::string, std::string, std::uint16_t, mcap::KeyValueMap>, std::uint16_t>
      by_content_;
  std::vector<mcap::Attachment> attachments_;
  std::vector<mcap::Metadata> metadata_;
  std::uint64_t messages_ = 0;
};

const mcap::Schema* SchemaOf(mcap::McapReader& r, const mcap::Channel& c) {
  auto it = r.schemas().find(c.schema_id);
  return it == r.schemas().end() ? nullptr : &it->second;
}

// Copies the attachments and metadata records of `r` into `out`.
void CopyRecords(mcap::McapReader& r, Output& out) {
  for (const mcap::Attachment& a : r.ReadAttachments()) out.Attach(a);
  for (const mcap::Metadata& m : r.Info().metadata) out.Note(m);
}

// 0 when the scan of `file` reached its end; a cut-short file warns (0),
// a corrupt one is an error (1).
int ScanCode(const mcap::ScanStatus& st, const std::string& file) {
  if (st.complete()) return cli::kOk;
  if (st.end == mcap::ScanStatus::End::kTruncated) {
    Err("warning: " + file + " is cut short: " + st.reason +
        " (every message of its complete chunks was copied)");
    return cli::kOk;
  }
  Err("error: " + file + " is corrupt: " + st.reason + " (the messages before it were copied)");
  return cli::kFailure;
}

// A usage error unless `out` is a new path, distinct from every input.
bool OutputIsNew(const std::vector<std::string>& in, const std::string& out) {
  std::error_code ec;
  for (const std::string& f : in) {
    if (std::filesystem::equivalent(f, out, ec)) {
      Err("error: the output " + out + " is the input " + f + " (give another -o)");
      return false;
    }
  }
  return true;
}

// Opens every input; nullopt (after naming it) when one is not a readable
// MCAP file.
std::optional<std::vector<mcap::McapReader>> OpenAll(const std::vector<std::string>& in) {
  std::vector<mcap::McapReader> rs;
  rs.reserve(in.size());
  for (const std::string& f : in) {
    try {
      rs.push_back(mcap::McapReader::Open(f));
    } catch (const mcap::McapError& e) {
      Err("error: " + f + ": " + e.what());
      return std::nullopt;
    }
  }
  return rs;
}

// ---- filter

// Whether a message of a kept topic lies in the ranges of `o`.
bool InRanges(const mcap::MessageView& v, const FilterOptions& o, std::uint64_t& no_step) {
  const mcap::Timestamp t = v.message.log_time;
  if ((o.start_time && t < *o.start_time) || (o.end_time && t >= *o.end_time)) return false;
  if (!o.start_step && !o.end_step) return true;
  if (o.with_world_spec && v.channel->topic == "iac/world_spec") return true;
  const std::optional<std::uint64_t> step = RecordedStep(v);
  if (!step) {
    ++no_step;
    return false;
  }
  return (!o.start_step || *step >= *o.start_step) && (!o.end_step || *step <= *o.end_step);
}

// 2 with a message when the options ask for nothing that can hold.
int CheckFilterOptions(const FilterOptions& o) {
  if (o.start_step && o.end_step && *o.start_step > *o.end_step) {
    Err("error: --start-step " + std::to_string(*o.start_step) + " is after --end-step " +
        std::to_string(*o.end_step));
    return cli::kUsage;
  }
  if (o.start_time && o.end_time && *o.start_time >= *o.end_time) {
    Err("error: --start-time must be before --end-time (the range is [start, end))");
    return cli::kUsage;
  }
  return cli::kOk;
}

// 2 when an include pattern matches no topic of `r`, naming its topics.
int CheckTopicsOf(mcap::McapReader& r, const Filter& f, const std::string& file) {
  std::vector<std::string> topics;
  for (const auto& [id, c] : r.channels()) topics.push_back(c.topic);
  const std::optional<std::string> p = f.Unmatched(topics);
  if (!p) return cli::kOk;
  std::string list;
  for (const std::string& t : topics) list += (list.empty() ? "" : ", ") + t;
  Err("error: " + file + " has no topic matching '" + *p +
      "' (its topics: " + (list.empty() ? "none" : list) + ")");
  return cli::kUsage;
}

int Filter1(mcap::McapReader& r, const std::string& in, const std::string& out_path,
            const FilterOptions& o, std::ostream& report) {
  Output out(out_path);
  for (const auto& [id, c] : r.channels()) {
    if (o.topics.Keeps(c.topic)) out.Channel(0, c, SchemaOf(r, c));
  }
  CopyRecords(r, out);
  std::uint64_t read = 0, no_step = 0;
  const mcap::ScanStatus st = r.ForEachMessage([&](const mcap::MessageView& v) {
    ++read;
    if (o.topics.Keeps(v.channel->topic) && InRanges(v, o, no_step)) {
      out.Write(out.Channel(0, *v.channel, v.schema), v.message);
    }
    return true;
  });
  out.Close();
  if (no_step) {
    Err("warning: " + std::to_string(no_step) +
        " messages of the chosen topics have no step (not a stack sample, or undecodable): left "
        "out by the step range");
  }
  report << out_path << "  " << out.messages() << " of " << read << " messages, " << out.channels()
         << " channels\n";
  return ScanCode(st, in);
}

// ---- merge

// "iac_msgs::Transition, 2345 bytes of omgidl", or "no schema".
std::string Describe(const mcap::Schema* s) {
  if (!s) return "no schema";
  return s->name + ", " + std::to_string(s->data.size()) + " bytes of " + s->encoding;
}

// The first pair of channels of one topic whose schemas differ, as a
// message naming both files; empty when there is none.
std::string SchemaConflict(std::vector<mcap::McapReader>& rs, const std::vector<std::string>& in) {
  std::map<std::string, std::pair<std::size_t, const mcap::Schema*>> first;  // by topic
  for (std::size_t i = 0; i < rs.size(); ++i) {
    for (const auto& [id, c] : rs[i].channels()) {
      const mcap::Schema* s = SchemaOf(rs[i], c);
      auto [it, added] = first.try_emplace(c.topic, i, s);
      if (added) continue;
      const mcap::Schema* t = it->second.second;
      const bool same = (!s && !t) || (s && t && s->name == t->name && s->encoding == t->encoding &&
                                       s->data == t->data);
      if (!same) {
        return "topic " + c.topic + " has different schemas in " + in[it->second.first] + " (" +
               Describe(t) + ") and " + in[i] + " (" + Describe(s) +
               "): recordings of different types are not merged";
      }
    }
  }
  return {};
}

// Adds every channel of every input (identical ones once); warns for a
// topic that ends up on several channels (same schema, other metadata).
void AddChannels(std::vector<mcap::McapReader>& rs, Output& out) {
  std::map<std::string, std::set<std::uint16_t>> of_topic;
  for (std::size_t i = 0; i < rs.size(); ++i) {
    for (const auto& [id, c] : rs[i].channels()) {
      of_topic[c.topic].insert(out.Channel(i, c, SchemaOf(rs[i], c)));
    }
  }
  for (const auto& [topic, ids] : of_topic) {
    if (ids.size() > 1) {
      Err("warning: topic " + topic + " is on " + std::to_string(ids.size()) +
          " channels: the inputs give it different metadata (QoS), kept apart");
    }
  }
}

// Copies the messages of every cursor in log-time order (ties: the lower
// input index first). Returns each input's scan status.
std::vector<mcap::ScanStatus> MergeMessages(std::vector<mcap::MessageCursor>& cs, Output& out) {
  std::vector<bool> live(cs.size());
  for (std::size_t i = 0; i < cs.size(); ++i) live[i] = cs[i].Next();
  for (;;) {
    std::optional<std::size_t> best;
    for (std::size_t i = 0; i < cs.size(); ++i) {
      if (live[i] &&
          (!best || cs[i].message().message.log_time < cs[*best].message().message.log_time)) {
        best = i;
      }
    }
    if (!best) break;
    const mcap::MessageView& v = cs[*best].message();
    out.Write(out.Channel(*best, *v.channel, v.schema), v.message);
    live[*best] = cs[*best].Next();
  }
  std::vector<mcap::ScanStatus> st;
  for (const mcap::MessageCursor& c : cs) st.push_back(c.status());
  return st;
}

}  // namespace

int FilterRecording(const std::string& in, const std::string& out, const FilterOptions& o,
                    std::ostream& report) {
  if (const int code = CheckFilterOptions(o)) return code;
  if (!OutputIsNew({in}, out)) return cli::kUsage;
  auto rs = OpenAll({in});
  if (!rs) return cli::kUsage;
  if (const int code = CheckTopicsOf(rs->front(), o.topics, in)) return code;
  try {
    return Filter1(rs->front(), in, out, o, report);
  } catch (const mcap::McapError& e) {
    Err("error: cannot write " + out + ": " + e.what());
    return cli::kFailure;
  }
}

int MergeRecordings(const std::vector<std::string>& in, const std::string& out,
                    std::ostream& report) {
  if (!OutputIsNew(in, out)) return cli::kUsage;
  auto rs = OpenAll(in);
  if (!rs) return cli::kUsage;
  if (const std::string conflict = SchemaConflict(*rs, in); !conflict.empty()) {
    Err("error: " + conflict);
    return cli::kUsage;
  }
  try {
    Output o(out);
    AddChannels(*rs, o);
    for (mcap::McapReader& r : *rs) CopyRecords(r, o);
    std::vector<mcap::MessageCursor> cs;
    for (mcap::McapReader& r : *rs) cs.push_back(r.Messages());
    const std::vector<mcap::ScanStatus> st = MergeMessages(cs, o);
    o.Close();
    report << out << "  " << o.messages() << " messages from " << in.size() << " recordings, "
           << o.channels() << " channels\n";
    int code = cli::kOk;
    for (std::size_t i = 0; i < in.size(); ++i) code = std::max(code, ScanCode(st[i], in[i]));
    return code;
  } catch (const mcap::McapError& e) {
    Err("error: cannot write " + out + ": " + e.what());
    return cli::kFailure;
  }
}

}  // namespace iac::tools
