#include "services/tools/doctor.h"

#include <cstdio>
#include <map>
#include <ostream>
#include <set>
#include <sstream>

#include "common/cli/cli.h"
#include "common/dds/raw.h"
#include "idl/iac.h"

namespace iac::tools {

namespace {

// At most this many sentences about messages out of time order.
constexpr std::uint64_t kOrderProblems = 5;

// Counts the messages, checks that each channel's log times never go back,
// and collects the steps of iac/transition.
class MessageWalk {
 public:
  explicit MessageWalk(Diagnosis& d) : d_(d) {}

  bool Add(const mcap::MessageView& v) {
    ++d_.messages;
    const mcap::Message& m = v.message;
    auto [it, first] = last_time_.try_emplace(m.channel_id, m.log_time);
    if (!first && m.log_time < it->second) {
      if (++out_of_order_ <= kOrderProblems) {
        d_.problems.push_back("channel " + std::to_string(m.channel_id) + " (" + v.channel->topic +
                              "): the message of sequence " + std::to_string(m.sequence) +
                              " has log_time " + std::to_string(m.log_time) + ", before " +
                              std::to_string(it->second) + " of the one before it");
      }
    } else {
      it->second = m.log_time;
    }
    if (v.channel->topic == "iac/transition") AddTransition(v);
    return true;
  }

  void Finish() {
    if (out_of_order_ > kOrderProblems) {
      d_.problems.push_back(std::to_string(out_of_order_) +
                            " messages in all have a log_time before the one before them");
    }
    if (undecodable_ > 0) {
      d_.problems.push_back(std::to_string(undecodable_) +
                            " iac/transition messages do not decode as iac_msgs::Transition");
    }
    d_.steps = steps_.size();
    if (!steps_.empty()) {
      d_.first_step = *steps_.begin();
      d_.last_step = *steps_.rbegin();
    }
  }

 private:
  void AddTransition(const mcap::MessageView& v) {
    try {
      dds::DecodedSample s(&iac_msgs_Transition_desc, v.message.data);
      steps_.insert(s.as<iac_msgs_Transition>().step);
    } catch (const dds::CdrError&) {
      ++undecodable_;
    }
  }

  Diagnosis& d_;
  std::map<std::uint16_t, mcap::Timestamp> last_time_;
  std::set<std::uint64_t> steps_;
  std::uint64_t out_of_order_ = 0, undecodable_ = 0;
};

// The chunks that end before `end` (the scan's stop): those a reader gets.
std::uint64_t ChunksBefore(mcap::McapReader& r, std::uint64_t end) {
  std::uint64_t n = 0;
  for (const mcap::ChunkIndex& c : r.chunk_indexes()) {
    if (c.chunk_start_offset + c.chunk_length <= end) ++n;
  }
  return n;
}

Diagnosis::Verdict VerdictOf(const Diagnosis& d) {
  if (d.scan.end == mcap::ScanStatus::End::kCorrupt) return Diagnosis::Verdict::kCorrupt;
  if (d.scan.end == mcap::ScanStatus::End::kTruncated) return Diagnosis::Verdict::kTruncated;
  return d.problems.empty() ? Diagnosis::Verdict::kHealthy : Diagnosis::Verdict::kCorrupt;
}

const char* VerdictName(Diagnosis::Verdict v) {
  switch (v) {
    case Diagnosis::Verdict::kHealthy:
      return "healthy";
    case Diagnosis::Verdict::kTruncated:
      return "truncated";
    case Diagnosis::Verdict::kCorrupt:
      return "corrupt";
  }
  return "?";
}

std::string StepsText(const Diagnosis& d) {
  if (d.steps == 0) return "no iac/transition step";
  std::string s = std::to_string(d.steps) + " steps of iac/transition (" +
                  std::to_string(*d.first_step) + ".." + std::to_string(*d.last_step);
  if (*d.last_step - *d.first_step + 1 != d.steps) {
    s += ", " + std::to_string(*d.last_step - *d.first_step + 1 - d.steps) + " missing between";
  }
  return s + ")";
}

// The closing sentence: what the file is and what a reader gets from it.
std::string VerdictText(const Diagnosis& d) {
  switch (d.verdict) {
    case Diagnosis::Verdict::kHealthy:
      return "healthy";
    case Diagnosis::Verdict::kTruncated:
      return "damaged: cut short at byte " + std::to_string(d.readable_end) + " of " +
             std::to_string(d.file_size) + " (" + std::to_string(d.file_size - d.readable_end) +
             " bytes lost); readable up to its last complete chunk: " + std::to_string(d.chunks) +
             " chunks, " + std::to_string(d.messages) + " messages, " + StepsText(d);
    case Diagnosis::Verdict::kCorrupt:
      return "damaged: corrupt; " +
             (d.scan.complete()
                  ? std::string("every message reads, but its parts disagree (problems above)")
                  : "readable up to byte " + std::to_string(d.readable_end) + ": " +
                        std::to_string(d.chunks) + " chunks, " + std::to_string(d.messages) +
                        " messages, " + StepsText(d));
  }
  return "";
}

}  // namespace

Diagnosis Diagnose(mcap::McapReader& r) {
  Diagnosis d;
  d.file_size = r.file_size();
  d.header = r.header();
  d.summary_problem = r.has_summary() ? "" : r.summary_problem();
  try {
    d.problems = r.Check();
  } catch (const mcap::McapError& e) {
    d.problems.push_back(std::string("the check stopped: ") + e.what());
  }
  MessageWalk walk(d);
  d.scan = r.ForEachMessage([&](const mcap::MessageView& v) { return walk.Add(v); });
  walk.Finish();
  d.readable_end = d.scan.complete() ? d.file_size : d.scan.offset;
  d.chunks = ChunksBefore(r, d.readable_end);
  d.verdict = VerdictOf(d);
  return d;
}

std::string FormatDiagnosis(const std::string& file, const Diagnosis& d) {
  std::ostringstream o;
  o << "file       " << file << " (" << d.file_size << " bytes)\n"
    << "header     profile '" << d.header.profile << "', library '" << d.header.library << "'\n"
    << "data       " << d.scan.ToString() << "\n"
    << "summary    " << (d.summary_problem.empty() ? "used" : "not used: " + d.summary_problem)
    << "\n"
    << "read       " << d.chunks << " chunks, " << d.messages << " messages, " << StepsText(d)
    << "\n";
  o << "problems   " << d.problems.size() << "\n";
  for (const std::string& p : d.problems) o << "  - " << p << "\n";
  o << "verdict    " << VerdictText(d) << "\n";
  return o.str();
}

nlohmann::json DiagnosisJson(const std::string& file, const Diagnosis& d) {
  nlohmann::json j = {{"file", file},
                      {"bytes", d.file_size},
                      {"verdict", VerdictName(d.verdict)},
                      {"scan", d.scan.ToString()},
                      {"summary_used", d.summary_problem.empty()},
                      {"summary_problem", d.summary_problem},
                      {"chunks", d.chunks},
                      {"messages", d.messages},
                      {"readable_end", d.readable_end},
                      {"steps", d.steps},
                      {"first_step", nullptr},
                      {"last_step", nullptr},
                      {"problems", d.problems},
                      {"text", VerdictText(d)}};
  if (d.first_step) j["first_step"] = *d.first_step;
  if (d.last_step) j["last_step"] = *d.last_step;
  return j;
}

int Doctor(const std::string& file, bool json, std::ostream& out) {
  Diagnosis d;
  try {
    mcap::McapReader r = mcap::McapReader::Open(file);
    d = Diagnose(r);
  } catch (const mcap::McapError& e) {
    std::fprintf(stderr, "iac-tool: error: %s: %s\n", file.c_str(), e.what());
    return cli::kUsage;
  }
  if (json) {
    out << DiagnosisJson(file, d).dump(2) << "\n";
  } else {
    out << FormatDiagnosis(file, d);
  }
  if (d.verdict == Diagnosis::Verdict::kHealthy) return cli::kOk;
  std::fprintf(stderr, "iac-tool: error: %s is %s\n", file.c_str(), VerdictText(d).c_str());
  return cli::kFailure;
}

}  // namespace iac::tools
