// `iac-tool doctor FILE` (docs/tools.md, docs/mcap.md "What doctor checks"):
// a recording walked record by record, as `mcap doctor` does, and what can
// be recovered from a damaged one. It reuses the reader's own checks
// (McapReader::Check: every CRC, decompression, message indexes, the
// summary and footer against the data section, statistics) and adds the
// order of log times per channel and the steps a stack recording holds.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/mcap/reader.h"

namespace iac::tools {

struct Diagnosis {
  enum class Verdict {
    kHealthy,    // read to its end, every check passed
    kTruncated,  // cut short (a killed recorder, a full disk): readable up to the cut
    kCorrupt,    // an invalid record, or parts that disagree
  };
  Verdict verdict = Verdict::kHealthy;
  std::uint64_t file_size = 0;
  mcap::Header header;
  mcap::ScanStatus scan;        // how the data section ends
  std::string summary_problem;  // why the summary is not used ("" if it is)
  // What a reader gets: the chunks that end before the scan stopped, and
  // their messages (with those of unchunked Message records).
  std::uint64_t chunks = 0;
  std::uint64_t messages = 0;
  std::uint64_t readable_end = 0;  // the file offset after the last record read whole
  // The steps of iac/transition read (0 when the file has none).
  std::uint64_t steps = 0;
  std::optional<std::uint64_t> first_step, last_step;
  std::vector<std::string> problems;  // one sentence each
};

// Walks the file `r` reads. Never throws for what the file holds.
Diagnosis Diagnose(mcap::McapReader& r);

// The text `doctor` prints, and its --json object.
std::string FormatDiagnosis(const std::string& file, const Diagnosis& d);
nlohmann::json DiagnosisJson(const std::string& file, const Diagnosis& d);

// 0 healthy, 1 damaged (cut short or corrupt: what is recoverable is said),
// 2 not an MCAP file or not readable (docs/cli.md).
int Doctor(const std::string& file, bool json, std::ostream& out);

}  // namespace iac::tools
