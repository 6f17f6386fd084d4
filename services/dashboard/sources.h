// Where the board's samples come from (docs/dashboard.md): the live run's
// DDS topics, or a recording. Both decode the serialized samples with the
// project's CDR code (common/dds/raw.h) and hand them to the board under
// its lock.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <string>

#include "common/dds/topics.h"
#include "services/dashboard/board.h"

namespace iac::dashboard {

// The board and the lock that guards it (the HTTP threads read it).
struct SharedBoard {
  explicit SharedBoard(BoardOptions o, std::optional<Experiment> config)
      : board(std::move(o), std::move(config)) {}
  std::mutex mu;
  Board board;
};

// Decodes one sample of topic `id` and hands it to `board`; false if the
// bytes do not decode. Topics the board does not show are ignored.
bool Dispatch(Board& board, dds::TopicId id, std::span<const std::uint8_t> bytes, double now_s);

struct RecordingSummary {
  std::uint64_t messages = 0, undecodable = 0;
  double end_s = 0;  // the last message's log time, in seconds
  bool complete = true;
  std::string problem;  // a cut-short or corrupt file: why
};
// Reads every message of `file` into `board` (in file order). Throws
// mcap::McapError when the file is not MCAP.
RecordingSummary ReadRecording(const std::string& file, SharedBoard& shared);

// The experiment recorded in `file` (its experiment.json attachment), if any.
std::optional<Experiment> RecordingConfig(const std::string& file);

struct LiveOptions {
  std::uint32_t domain = 0;
  std::string dds_config;  // default: the repository's loopback XML
};
// Points Cyclone at the Cyclone XML (default: the loopback one); throws
// std::runtime_error naming a missing file. Before RunLive.
void UseDdsConfig(const LiveOptions& o);
// Reads the run's topics (readers no writer waits for, so the dashboard is
// never part of the run) into `board` until `stop` is set; throws on a DDS
// failure.
void RunLive(const LiveOptions& o, SharedBoard& shared, const std::atomic<bool>& stop);

// Seconds on the steady clock: the `now_s` of live samples and states.
double NowSeconds();

}  // namespace iac::dashboard
