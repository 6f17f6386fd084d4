// The recorder (docs/mcap.md, "The recorder"): subscribes to every
// topic of the run (or those its include/exclude patterns keep) and writes
// each sample's serialized bytes, as DDS carried them, into MCAP files
// (message encoding `cdr`, the IDL as an `omgidl` schema, one channel per
// topic with its QoS in the channel metadata); or, for an --out ending in
// .jsonl, one JSON line per sample (the first recorder's format, which the
// integration tests read).
//
// It never slows the publishers: the service's thread only takes the bytes
// (dds_takecdr) and queues them; a writer thread of its own encodes and
// writes. The queue is bounded in bytes; what does not fit is dropped and
// counted, never waited for. Every sample missed is counted: drops, Cyclone's
// lost and rejected counts, and gaps in each writer's own sequence (the step
// of the stream topics, the heartbeat of ServiceStatus, the step groups of
// the state topics, ddsperf's seq). It stops once every other role of the
// stack reports done and the topics have been quiet for a moment, or on
// SIGINT/SIGTERM.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/raw.h"
#include "common/dds/service.h"
#include "common/dds/stack_end.h"
#include "common/mcap/writer.h"
#include "services/recorder/space_reserve.h"

namespace iac::svc {

struct RecorderOptions {
  std::string out = "recording.mcap";  // .jsonl: JSON lines
  std::vector<std::string> include;    // glob patterns of topic names (none: all)
  std::vector<std::string> exclude;
  std::string compression = "zstd";  // zstd | none
  int zstd_level = 1;
  std::uint64_t chunk_kib = 1024;
  double split_mib = 0;      // start a new file once this many MiB are written (0: never)
  double split_seconds = 0;  // ... or once a file is this old (0: never)
  double queue_mib = 512;    // bytes waiting for the writer thread, at most
  bool best_effort = false;  // subscribe best effort (never holds back a reliable writer's acks)
  bool ddsperf = false;      // also record ddsperf's data topic (DDSPerfRDataKS, the bench)
  double flush_seconds = 1;  // the most a SIGKILL loses while messages keep coming
  double stats_seconds = 0;  // log the receive rate this often (0: never)
  // Disk space held back (in the recording's folder) and freed when a write
  // fails, so that the failure and the last lines still reach the log on a
  // full disk (docs/deploy.md, "A full disk"); 0: none.
  std::uint64_t reserve_kib = 256;
};

// What the recorder counted (also written as the `iac.recorder` Metadata).
struct RecorderCounts {
  std::uint64_t samples = 0;        // written
  std::uint64_t missed = 0;         // all of the below
  std::uint64_t sequence_gaps = 0;  // samples missing in writers' sequences
  std::uint64_t queue_dropped = 0;  // the queue was full
  std::uint64_t dds_lost = 0;       // Cyclone's sample lost + rejected
  std::map<std::string, std::uint64_t> gaps_by_topic;
  std::uint64_t files = 0;
  std::uint64_t foreign = 0;  // refused: writers not of the run (never missed)
};

class Recorder final : public dds::Service {
 public:
  // Throws std::runtime_error if the output cannot be written, ConfigError
  // for bad options.
  Recorder(const dds::ServiceOptions& opts, const Experiment& config, const RecorderOptions& ro);
  ~Recorder() override;

  RecorderCounts counts() const;

 protected:
  void Poll() override;

 private:
  struct Topic;
  struct Item {
    std::uint32_t topic, writer;
    std::uint32_t offset, size;
    std::int64_t recv_ns, source_ns;
  };
  struct Batch {
    std::vector<std::uint8_t> bytes;
    std::vector<Item> items;
    std::vector<std::pair<std::uint32_t, std::pair<std::string, std::string>>> new_writers;
  };
  struct SeqState {
    bool init = false;
    std::uint64_t next = 0;  // next expected value, or the current step (groups)
    std::uint32_t got = 0, want = 0;
  };

  // The topics a recorder can read: the stack's, and ddsperf's if asked.
  static std::vector<std::unique_ptr<Topic>> TopicsOfTheRun(bool ddsperf, bool sharded);
  // Keeps the topic if --include/--exclude record it (ServiceStatus is kept
  // anyway) and creates its reader on the waitset.
  void Subscribe(std::unique_ptr<Topic> t);

  // Receive thread.
  // Takes every sample of topic `ti` into `b` (if recorded) and notes the
  // services' states; true if it took a data sample (not ServiceStatus).
  bool TakeTopic(std::uint32_t ti, Batch& b);
  // The recorder's id of a DDS writer; a new one is added to b.new_writers.
  std::uint32_t WriterId(const Topic& t, dds_instance_handle_t publication, Batch& b);
  // Notes the role and state of a service of this run.
  void NoteServiceStatus(const Topic& t, std::span<const std::uint8_t> bytes);
  // Queues the batch for the writer thread, or drops (and counts) its
  // samples when the queue is full; the new writers' ids are queued anyway.
  void Enqueue(Batch&& b);
  // Logs the receive rate once every --stats-seconds.
  void LogRate(std::chrono::steady_clock::time_point now);
  bool StackDone() const;

  // Writer thread.
  void WriterLoop();
  // Waits up to 100 ms for batches; takes them all and whether to stop.
  std::deque<Batch> TakeWork(bool& stop);
  // Writes the batches and takes their bytes off the queue's count.
  void ProcessWork(const std::deque<Batch>& work);
  void Process(const Batch& b);
  // Checks each writer's sequence over the batch (sorted by value).
  void CheckSequences(const Batch& b);
  void WriteJsonLine(const Item& it, std::span<const std::uint8_t> bytes, std::uint64_t seq);
  void WriteMcapMessage(const Item& it, std::span<const std::uint8_t> bytes, std::uint64_t seq);
  // Hands what the file holds to the OS once every --flush-seconds (JSON
  // lines: every 100 ms).
  void FlushIfDue(std::chrono::steady_clock::time_point now);
  // The launcher's progress line, at most every 2 s.
  void LogProgress(std::chrono::steady_clock::time_point now);
  // The bytes of the open MCAP file, written and pending (nullopt: JSON lines).
  std::optional<std::uint64_t> McapBytes() const;
  bool ExtractSequence(const Topic& t, std::span<const std::uint8_t> bytes, std::uint64_t& value,
                       std::uint32_t& group) const;
  void CheckSequence(const Topic& t, std::uint32_t topic_index, std::uint32_t writer,
                     std::uint64_t value, std::uint32_t group);
  void OpenFile();
  // Creates the MCAP writer with a schema and channel per recorded topic
  // and the experiment.json attachment.
  void OpenMcap(const std::string& path);
  void CloseFile();
  // Holds --reserve-kib in the recording's folder (a warning if it cannot).
  void HoldReserve();
  // Grows the reserve with the summary the open file will need: 200 bytes
  // more for each chunk (a Chunk Index with the message index offsets of
  // ten channels takes some 190).
  void KeepRoomForTheSummary();
  // Writes the iac.recorder Metadata record (the counts, and `extra`).
  void WriteRecorderMetadata(const mcap::KeyValueMap& extra);
  // The writer thread's end after a failed write: frees the reserve, logs
  // what failed, then closes what it can.
  void OnWriteFailure(const std::exception& e);
  // Cuts the MCAP file back to its last flush and ends it there with its
  // summary (and the iac.recorder metadata with the failure, if there is
  // room for it); if even that fails, leaves it ending at its last flush,
  // readable up to its last complete chunk. Logs which.
  void CloseAtLastFlush(const std::string& file, const std::string& failure);

  RecorderOptions ro_;
  bool jsonl_;
  std::vector<std::unique_ptr<Topic>> topics_;
  std::map<dds_instance_handle_t, std::uint32_t> writer_ids_;  // receive thread
  std::uint32_t next_writer_ = 0;
  dds::StackEnd end_{std::chrono::seconds(2)};  // the services' heartbeats
  std::chrono::steady_clock::time_point last_sample_;
  std::uint64_t sensor_states_ = 0;  // data samples (all but ServiceStatus)
  std::uint64_t received_ = 0;
  std::chrono::steady_clock::time_point stats_at_;
  std::uint64_t stats_received_ = 0;

  // Between the threads.
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Batch> queue_;
  std::size_t queued_bytes_ = 0;
  bool stopping_ = false;
  std::string failure_;
  std::atomic<bool> failed_{false};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> dds_lost_{0};

  // Writer thread only.
  std::vector<std::pair<std::string, std::string>> writers_;  // id -> (participant, endpoint)
  std::map<std::pair<std::uint32_t, std::uint32_t>, SeqState> seq_;
  std::unique_ptr<mcap::McapWriter> mcap_;
  std::optional<SpaceReserve> reserve_;  // writer thread (after the constructor)
  bool reserve_warned_ = false;
  std::FILE* jsonl_file_ = nullptr;
  std::vector<char> jsonl_buf_;
  std::vector<std::uint16_t> channel_of_;  // topic index -> channel id in the open file
  std::vector<std::uint64_t> topic_counts_;
  std::uint64_t file_index_ = 0;
  std::uint64_t file_messages_ = 0;  // messages in the open file
  std::int64_t last_transition_ = -1, logged_transition_ = -1;
  std::chrono::steady_clock::time_point last_progress_log_{};
  std::chrono::steady_clock::time_point file_opened_, last_flush_;
  mutable std::mutex counts_mu_;
  RecorderCounts counts_;

  std::thread writer_thread_;
};

// Throws ConfigError, naming the flag, for options a recorder cannot use.
void ValidateRecorderOptions(const RecorderOptions& ro);

// Whether the open file is to be closed and the next one started: it holds
// messages, and it has reached --split-mib (MCAP only: `mcap_bytes` is what
// its writer has written and holds, nullopt for JSON lines) or is
// --split-seconds old.
bool SplitDue(const RecorderOptions& ro, std::uint64_t file_messages,
              std::optional<std::uint64_t> mcap_bytes, double file_age_seconds);

// The file names a split recording takes: `out` itself without splitting,
// else <stem>_<n><ext> (n from 0).
std::string RecordingFileName(const std::string& out, bool split, std::uint64_t n);
// `out`, or, when the recording it names exists (its first file when split),
// the first of STEM.1.EXT, STEM.2.EXT, ... that does not: a restarted
// recorder writes a new file and never truncates one (docs/mcap.md).
std::string FreeRecordingPath(const std::string& out, bool split);

}  // namespace iac::svc
