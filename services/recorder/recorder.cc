#include "services/recorder/recorder.h"

#include <fnmatch.h>
#include <spdlog/spdlog.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <tuple>

#include "common/dds/convert.h"
#include "common/dds/json.h"
#include "common/dds/recording_idl.h"
#include "common/mcap/conventions.h"
#include "common/mcap/io.h"
#include "services/ddsperf.h"

namespace iac::svc {

namespace {
// How long a service may send no status before it counts as gone.
// How long the topics must be quiet, once the stack is done, before the
// recorder is done too (the last samples may trail the last status).
constexpr auto kQuiet = std::chrono::milliseconds(300);

// ddsperf's data topic (cyclonedds-tools), for deploy/bench-recorder.
const char* const kDdsperfIdl =
    "struct KeyedSeq {\n  unsigned long seq;\n  unsigned long keyval;\n  sequence<octet> "
    "baggage;\n};\n"
    "#pragma keylist KeyedSeq keyval\n";

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

bool Matches(const std::vector<std::string>& patterns, const std::string& name) {
  for (const std::string& p : patterns) {
    if (fnmatch(p.c_str(), name.c_str(), 0) == 0) return true;
  }
  return false;
}

}  // namespace

// The sequence every writer of a topic follows (docs/mcap.md, "Missed samples").
enum class SeqRule { kNone, kStep, kHeartbeat, kStepGroups, kDdsperf };

namespace {
// True for the topics the predictor writes.
bool Predictors(dds::TopicId id) {
  return id == dds::TopicId::kPredictionError || id == dds::TopicId::kRegionStats ||
         id == dds::TopicId::kRegionSplit || id == dds::TopicId::kRegionHandover ||
         id == dds::TopicId::kPredictorMembership;
}

SeqRule SeqRuleOf(dds::TopicId id) {
  switch (id) {
    case dds::TopicId::kSensorState:
    case dds::TopicId::kMotorCommand:
    case dds::TopicId::kTransition:
    case dds::TopicId::kPredictionError:
      return SeqRule::kStep;
    case dds::TopicId::kRegionStats:
    case dds::TopicId::kLearningProgress:
      return SeqRule::kStepGroups;
    case dds::TopicId::kServiceStatus:
      return SeqRule::kHeartbeat;
    default:
      return SeqRule::kNone;
  }
}
}  // namespace

struct Recorder::Topic {
  dds::RawTopic raw;
  std::string idl;
  dds::Qos qos;
  SeqRule rule = SeqRule::kNone;
  std::unique_ptr<dds::RawTopicEntity> entity;
  std::unique_ptr<dds::RawReader> reader;
  bool record = true;  // false: read for the stack's state only (ServiceStatus)
};

std::string RecordingFileName(const std::string& out, bool split, std::uint64_t n) {
  if (!split) return out;
  const std::filesystem::path p(out);
  return (p.parent_path() / (p.stem().string() + "_" + std::to_string(n) + p.extension().string()))
      .string();
}

std::string FreeRecordingPath(const std::string& out, bool split) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path p(out);
  std::string candidate = out;
  for (int n = 1; fs::exists(RecordingFileName(candidate, split, 0), ec); ++n) {
    candidate =
        (p.parent_path() / (p.stem().string() + "." + std::to_string(n) + p.extension().string()))
            .string();
  }
  return candidate;
}

void ValidateRecorderOptions(const RecorderOptions& ro) {
  if (ro.compression != "zstd" && ro.compression != "none") {
    throw ConfigError("--compression", "must be zstd or none, got '" + ro.compression + "'");
  }
  if (ro.chunk_kib == 0) throw ConfigError("--chunk-kib", "must be at least 1");
  if (!(ro.queue_mib > 0)) throw ConfigError("--queue-mib", "must be positive");
  if (!(ro.split_mib >= 0) || !(ro.split_seconds >= 0)) {
    throw ConfigError("--split-mib/--split-seconds", "must be at least 0");
  }
}

bool SplitDue(const RecorderOptions& ro, std::uint64_t file_messages,
              std::optional<std::uint64_t> mcap_bytes, double file_age_seconds) {
  if (file_messages == 0) return false;
  return (ro.split_mib > 0 && mcap_bytes &&
          static_cast<double>(*mcap_bytes) >= ro.split_mib * 1048576.0) ||
         (ro.split_seconds > 0 && file_age_seconds >= ro.split_seconds);
}

Recorder::Recorder(const dds::ServiceOptions& opts, const Experiment& config,
                   const RecorderOptions& ro)
    : Service(dds::Role::kRecorder, opts, config), ro_(ro) {
  const bool split = ro_.split_mib > 0 || ro_.split_seconds > 0;
  if (!ro_.out.empty()) {
    const std::string free = FreeRecordingPath(ro_.out, split);
    if (free != ro_.out) {
      spdlog::warn("{} exists: recording into {} instead, and leaving it as it is",
                   RecordingFileName(ro_.out, split, 0), RecordingFileName(free, split, 0));
      ro_.out = free;
    }
  }
  jsonl_ = std::filesystem::path(ro_.out).extension() == ".jsonl";
  ValidateRecorderOptions(ro_);
  for (auto& t : TopicsOfTheRun(ro_.ddsperf, opts_.predictors > 1)) Subscribe(std::move(t));
  if (std::none_of(topics_.begin(), topics_.end(), [](const auto& t) { return t->record; })) {
    throw ConfigError("--include/--exclude", "no topic left to record");
  }
  topic_counts_.assign(topics_.size(), 0);
  HoldReserve();
  for (const auto& t : topics_) {
    if (t->record) counts_.gaps_by_topic[t->raw.name] = 0;
  }
  OpenFile();
  last_sample_ = stats_at_ = std::chrono::steady_clock::now();
  std::string names;
  for (const auto& t : topics_) {
    if (t->record) names += (names.empty() ? "" : ", ") + t->raw.name;
  }
  spdlog::info(
      "recording {} topic(s) into {} ({}): {}",
      std::count_if(topics_.begin(), topics_.end(), [](const auto& t) { return t->record; }),
      RecordingFileName(ro_.out, ro_.split_mib > 0 || ro_.split_seconds > 0, 0),
      jsonl_ ? "JSON lines" : "MCAP, " + ro_.compression, names);
  writer_thread_ = std::thread([this] { WriterLoop(); });
}

std::vector<std::unique_ptr<Recorder::Topic>> Recorder::TopicsOfTheRun(bool ddsperf, bool sharded) {
  std::vector<std::unique_ptr<Topic>> all;
  for (const dds::RawTopic& rt : dds::StackRawTopics()) {
    auto t = std::make_unique<Topic>();
    t->raw = rt;
    t->idl = dds::StackRecordingIdl();
    t->qos = dds::TopicQos(*rt.id);
    t->rule = SeqRuleOf(*rt.id);
    // N predictor instances each publish their regions' steps only, so no
    // writer follows the step sequence (docs/distribution.md).
    if (sharded && Predictors(*rt.id)) {
      t->rule = SeqRule::kNone;
    }
    all.push_back(std::move(t));
  }
  if (ddsperf) {
    auto t = std::make_unique<Topic>();
    t->raw = {"DDSPerfRDataKS", "KeyedSeq", &KeyedSeq_desc, std::nullopt};
    t->idl = kDdsperfIdl;
    t->qos.Reliable().KeepAll().Volatile();
    t->rule = SeqRule::kDdsperf;
    all.push_back(std::move(t));
  }
  return all;
}

void Recorder::Subscribe(std::unique_ptr<Topic> t) {
  t->record = (ro_.include.empty() || Matches(ro_.include, t->raw.name)) &&
              !Matches(ro_.exclude, t->raw.name);
  // ServiceStatus is read even when not recorded: it says when the stack is done.
  if (!t->record && t->raw.id != dds::TopicId::kServiceStatus) return;
  if (ro_.best_effort) t->qos.BestEffort();
  dds::Qos rq = t->qos;
  rq.UserData(dds::ReaderTag(role_, run_id_));
  // The topic with the topic's own QoS (that of every other participant).
  t->entity = std::make_unique<dds::RawTopicEntity>(participant_, t->raw,
                                                    t->raw.id ? dds::TopicQos(*t->raw.id) : t->qos);
  t->reader = std::make_unique<dds::RawReader>(participant_, *t->entity, rq);
  waitset_.Attach(t->reader->condition(), 1);
  topics_.push_back(std::move(t));
}

Recorder::~Recorder() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (writer_thread_.joinable()) writer_thread_.join();
  const RecorderCounts c = counts();
  std::string per;
  for (std::size_t i = 0; i < topics_.size(); ++i) {
    if (topics_[i]->record)
      per +=
          (per.empty() ? "" : ", ") + topics_[i]->raw.name + " " + std::to_string(topic_counts_[i]);
  }
  spdlog::info("recorded {} samples in {} file(s): {}", c.samples, c.files, per);
  spdlog::info("missed samples: {} (sequence gaps {}, queue full {}, lost in DDS {})", c.missed,
               c.sequence_gaps, c.queue_dropped, c.dds_lost);
  if (c.foreign > 0) {
    spdlog::warn("refused {} samples of writers not of the run (not recorded, not missed)",
                 c.foreign);
  }
}

RecorderCounts Recorder::counts() const {
  std::lock_guard<std::mutex> lock(counts_mu_);
  RecorderCounts c = counts_;
  c.queue_dropped = dropped_.load();
  c.dds_lost = dds_lost_.load();
  c.missed = c.sequence_gaps + c.queue_dropped + c.dds_lost;
  c.foreign = pins_.foreign();
  return c;
}

bool Recorder::StackDone() const {
  // A role is done once an instance of it is done and every other one is
  // done too or gone (a predictor replica that died, docs/distribution.md).
  return end_.Done(stack(), std::chrono::steady_clock::now(), dds::Role::kRecorder);
}

void Recorder::Poll() {
  if (failed_.load()) {
    std::lock_guard<std::mutex> lock(mu_);
    throw std::runtime_error(failure_);
  }
  Batch b;
  bool data = false;
  for (std::uint32_t ti = 0; ti < topics_.size(); ++ti) data = TakeTopic(ti, b) || data;
  if (!b.items.empty()) Enqueue(std::move(b));
  // Cyclone's own counts of samples lost or rejected on the way.
  std::uint64_t lost = 0;
  for (const auto& t : topics_) lost += t->reader->LostOrRejected();
  dds_lost_.store(lost);

  const auto now = std::chrono::steady_clock::now();
  if (data) last_sample_ = now;
  if (ro_.stats_seconds > 0) LogRate(now);
  if (state() == dds::State::kReady && sensor_states_ > 0) SetState(dds::State::kRunning);
  if (state() == dds::State::kRunning && StackDone() && now - last_sample_ >= kQuiet) {
    std::unique_lock<std::mutex> lock(mu_);
    // Done once everything taken is on disk (the writer thread drains the queue).
    if (queue_.empty()) {
      lock.unlock();
      SetState(dds::State::kDone);
    }
  }
}

bool Recorder::TakeTopic(std::uint32_t ti, Batch& b) {
  Topic& t = *topics_[ti];
  const bool status = t.raw.id == dds::TopicId::kServiceStatus;
  bool data = false;
  // Every sample of one take was received by then: one clock reading a take.
  const std::int64_t recv = NowNs();
  t.reader->TakeAll([&](std::span<const std::uint8_t> bytes, const dds_sample_info_t& info) {
    // Samples of writers not of the run are neither recorded nor sequence
    // checked: they are counted as foreign (ddsperf's topic is not pinned).
    if (t.raw.id && !FromRun(*t.reader, info, *t.raw.id)) return;
    const std::uint32_t writer = WriterId(t, info.publication_handle, b);
    if (t.record) {
      b.items.push_back({ti, writer, static_cast<std::uint32_t>(b.bytes.size()),
                         static_cast<std::uint32_t>(bytes.size()), recv, info.source_timestamp});
      b.bytes.insert(b.bytes.end(), bytes.begin(), bytes.end());
    }
    if (status) {
      NoteServiceStatus(t, bytes);
    } else {
      data = true;
      ++sensor_states_;
    }
  });
  return data;
}

std::uint32_t Recorder::WriterId(const Topic& t, dds_instance_handle_t publication, Batch& b) {
  auto w = writer_ids_.find(publication);
  if (w == writer_ids_.end()) {
    const std::uint32_t id = next_writer_++;
    w = writer_ids_.emplace(publication, id).first;
    b.new_writers.push_back(
        {id, {t.reader->WriterParticipant(publication), t.reader->WriterGuid(publication)}});
  }
  return w->second;
}

void Recorder::NoteServiceStatus(const Topic&, std::span<const std::uint8_t> bytes) {
  end_.Note(bytes, run_id_, std::chrono::steady_clock::now());
}

void Recorder::Enqueue(Batch&& b) {
  const std::size_t n = b.items.size();
  received_ += n;
  CountReceived(n);
  const std::size_t size = b.bytes.size() + n * sizeof(Item);
  bool dropped = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (queued_bytes_ + size > static_cast<std::size_t>(ro_.queue_mib * 1048576.0) &&
        !queue_.empty()) {
      dropped = true;
      // The writers' ids must still reach the writer thread.
      Batch ids;
      ids.new_writers = std::move(b.new_writers);
      queue_.push_back(std::move(ids));
    } else {
      queued_bytes_ += size;
      queue_.push_back(std::move(b));
    }
  }
  if (dropped) {
    const std::uint64_t total = dropped_.fetch_add(n) + n;
    spdlog::warn("the write queue is full ({} MiB): {} samples dropped ({} so far)", ro_.queue_mib,
                 n, total);
  }
  cv_.notify_one();
}

void Recorder::LogRate(std::chrono::steady_clock::time_point now) {
  const double dt = std::chrono::duration<double>(now - stats_at_).count();
  if (dt < ro_.stats_seconds) return;
  if (received_ > stats_received_) {
    std::size_t queued = 0;
    {
      std::lock_guard<std::mutex> lock(mu_);
      queued = queued_bytes_;
    }
    spdlog::info("rate: {} samples in {:.3f} s = {:.0f} samples/s (queued {} KiB)",
                 received_ - stats_received_, dt,
                 static_cast<double>(received_ - stats_received_) / dt, queued / 1024);
  }
  stats_at_ = now;
  stats_received_ = received_;
}

void Recorder::CloseAtLastFlush(const std::string& file, const std::string& failure) {
  std::string why;
  for (const bool with_metadata : {true, false}) {
    try {
      if (mcap_->failed()) mcap_->RewindToLastFlush();
      const std::uint64_t kept = mcap_->statistics().message_count;
      if (with_metadata) {
        WriteRecorderMetadata(
            {{"failure", failure}, {"unwritten", std::to_string(file_messages_ - kept)}});
      }
      mcap_->Close();
      mcap_.reset();
      spdlog::error(
          "{} closed at its last flush, complete with its summary{}: {} messages kept of the {} "
          "handed to its writer",
          file, with_metadata ? "" : " (without the iac.recorder metadata)", kept, file_messages_);
      return;
    } catch (const std::exception& e) {
      why = e.what();
    }
  }
  try {  // what the attempts wrote goes: the file ends at its last flush
    if (mcap_->failed()) mcap_->RewindToLastFlush();
  } catch (const std::exception&) {
    // Then it ends inside the record being written; the reader stops before it.
  }
  mcap_->Abandon();
  mcap_.reset();
  spdlog::error(
      "{} could not be closed ({}): {} messages were handed to its writer; it reads back up to "
      "its last complete chunk (iac-tool doctor {} says what it holds)",
      file, why, file_messages_, file);
}

void Recorder::KeepRoomForTheSummary() {
  if (!mcap_ || !reserve_ || !reserve_->held()) return;
  const std::uint64_t want = ro_.reserve_kib * 1024 + 200 * mcap_->chunk_indexes().size();
  if (want <= reserve_->bytes()) return;
  if (!reserve_->GrowTo(want + 64 * 1024) && !reserve_warned_) {
    reserve_warned_ = true;
    spdlog::warn(
        "cannot grow the disk space held back for the summary to {} KiB: the disk is "
        "nearly full",
        (want + 64 * 1024) / 1024);
  }
}

void Recorder::HoldReserve() {
  const std::filesystem::path dir = std::filesystem::path(ro_.out).parent_path();
  reserve_.emplace(dir, ro_.reserve_kib * 1024);
  if (ro_.reserve_kib > 0 && !reserve_->held()) {
    spdlog::warn(
        "no disk space held back for the logs ({}): on a full disk they may lose their "
        "last lines",
        reserve_->problem());
  }
}

void Recorder::OpenFile() {
  const bool split = ro_.split_mib > 0 || ro_.split_seconds > 0;
  const std::string path = RecordingFileName(ro_.out, split, file_index_);
  if (jsonl_) {
    jsonl_file_ = std::fopen(path.c_str(), "wx");  // never over an existing file
    if (!jsonl_file_) throw std::runtime_error("cannot write the recording '" + path + "'");
    jsonl_buf_.resize(1 << 20);
    std::setvbuf(jsonl_file_, jsonl_buf_.data(), _IOFBF, jsonl_buf_.size());
  } else {
    OpenMcap(path);
  }
  file_opened_ = last_flush_ = std::chrono::steady_clock::now();
  file_messages_ = 0;
  std::lock_guard<std::mutex> lock(counts_mu_);
  counts_.files = file_index_ + 1;
}

void Recorder::OpenMcap(const std::string& path) {
  mcap::WriterOptions wo;
  wo.compression = ro_.compression == "zstd" ? mcap::Compression::kZstd : mcap::Compression::kNone;
  wo.zstd_level = ro_.zstd_level;
  wo.chunk_size = ro_.chunk_kib * 1024;
  wo.flush_period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(ro_.flush_seconds));
  wo.library = "iac-recorder";
  try {
    mcap_ = std::make_unique<mcap::McapWriter>(
        std::make_unique<mcap::FileSink>(path, mcap::FileSink::Existing::kRefuse), wo);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot write the recording '" + path + "': " + e.what());
  }
  channel_of_.assign(topics_.size(), 0);
  for (std::size_t i = 0; i < topics_.size(); ++i) {
    const Topic& t = *topics_[i];
    if (!t.record) continue;
    const std::uint16_t schema =
        mcap_->AddSchema(t.raw.type_name, std::string(mcap::kSchemaEncodingOmgIdl), t.idl);
    mcap::KeyValueMap meta;
    meta[std::string(mcap::channel_key::kTypeName)] = t.raw.type_name;
    meta[std::string(mcap::channel_key::kPartition)] = "";
    for (const auto& [k, v] : dds::DescribeQos(t.qos)) meta[k] = v;
    channel_of_[i] =
        mcap_->AddChannel(schema, t.raw.name, std::string(mcap::kMessageEncodingCdr), meta);
  }
  const std::string cfg = ToJson(config_);
  mcap::Attachment a;
  a.log_time = a.create_time = static_cast<mcap::Timestamp>(NowNs());
  a.name = "experiment.json";
  a.media_type = "application/json";
  a.data.assign(cfg.begin(), cfg.end());
  mcap_->WriteAttachment(a);
}

void Recorder::CloseFile() {
  if (jsonl_) {
    if (jsonl_file_) {
      const bool bad = std::fclose(jsonl_file_) != 0;
      jsonl_file_ = nullptr;
      if (bad) throw std::runtime_error("cannot write the recording '" + ro_.out + "'");
    }
    return;
  }
  if (!mcap_) return;
  WriteRecorderMetadata({});
  mcap_->Close();
  mcap_.reset();
}

void Recorder::WriteRecorderMetadata(const mcap::KeyValueMap& extra) {
  const RecorderCounts c = counts();
  mcap::Metadata m;
  m.name = "iac.recorder";
  m.metadata["run_id"] = run_id_;
  m.metadata["samples"] = std::to_string(c.samples);
  m.metadata["missed_samples"] = std::to_string(c.missed);
  m.metadata["sequence_gaps"] = std::to_string(c.sequence_gaps);
  m.metadata["queue_dropped"] = std::to_string(c.queue_dropped);
  m.metadata["dds_lost"] = std::to_string(c.dds_lost);
  m.metadata["foreign_samples"] = std::to_string(c.foreign);
  m.metadata["file_index"] = std::to_string(file_index_);
  for (const auto& [topic, n] : c.gaps_by_topic) m.metadata["gaps." + topic] = std::to_string(n);
  for (const auto& [k, v] : extra) m.metadata[k] = v;
  mcap_->WriteMetadata(m);
}

bool Recorder::ExtractSequence(const Topic& t, std::span<const std::uint8_t> bytes,
                               std::uint64_t& value, std::uint32_t& group) const {
  if (t.rule == SeqRule::kNone) return false;
  group = 1;
  try {
    dds::DecodedSample s(t.raw.desc, bytes);
    switch (t.rule) {
      case SeqRule::kStep:
        value = t.raw.id == dds::TopicId::kTransition     ? s.as<iac_msgs_Transition>().step
                : t.raw.id == dds::TopicId::kMotorCommand ? s.as<iac_msgs_MotorCommand>().step
                : t.raw.id == dds::TopicId::kSensorState  ? s.as<iac_msgs_SensorState>().step
                                                          : s.as<iac_msgs_PredictionError>().step;
        break;
      case SeqRule::kHeartbeat:
        value = s.as<iac_msgs_ServiceStatus>().heartbeat;
        break;
      case SeqRule::kStepGroups:
        if (t.raw.id == dds::TopicId::kLearningProgress) {
          value = s.as<iac_msgs_LearningProgress>().step;
          group = s.as<iac_msgs_LearningProgress>().step_samples;
        } else {
          value = s.as<iac_msgs_RegionStats>().step;
          group = s.as<iac_msgs_RegionStats>().step_samples;
        }
        group = std::max<std::uint32_t>(group, 1);
        break;
      case SeqRule::kDdsperf:
        value = s.as<KeyedSeq>().seq;
        break;
      case SeqRule::kNone:
        return false;
    }
  } catch (const dds::CdrError&) {
    return false;  // recorded as it came; nothing to check
  }
  return true;
}

void Recorder::CheckSequence(const Topic& t, std::uint32_t ti, std::uint32_t writer,
                             std::uint64_t value, std::uint32_t group) {
  SeqState& st = seq_[{ti, writer}];
  std::uint64_t missed = 0;
  if (t.rule == SeqRule::kStepGroups) {
    if (!st.init) {
      st = {true, value, 1, group};
    } else if (value == st.next) {
      ++st.got;
    } else if (value > st.next) {
      if (st.got < st.want) missed += st.want - st.got;
      missed += value - st.next - 1;  // each skipped step had one sample at least
      st.next = value;
      st.got = 1;
      st.want = group;
    }
  } else {
    if (!st.init) {
      st.init = true;
      st.next = value + 1;
    } else if (value >= st.next) {
      missed = value - st.next;
      st.next = value + 1;
    }  // an older value (a restarted writer's resend): nothing missed
  }
  if (missed) {
    std::lock_guard<std::mutex> lock(counts_mu_);
    counts_.sequence_gaps += missed;
    counts_.gaps_by_topic[t.raw.name] += missed;
    if (counts_.sequence_gaps <= 20 * missed) {
      spdlog::warn("{}: {} sample(s) missing from writer {} before {} {}", t.raw.name, missed,
                   writers_[writer].second, t.rule == SeqRule::kHeartbeat ? "heartbeat" : "value",
                   value);
    }
  }
}

void Recorder::Process(const Batch& b) {
  for (const auto& [id, guids] : b.new_writers) {
    if (writers_.size() <= id) writers_.resize(id + 1);
    writers_[id] = guids;
  }
  CheckSequences(b);
  std::uint64_t written = 0;
  for (const Item& it : b.items) {
    const std::span<const std::uint8_t> bytes(b.bytes.data() + it.offset, it.size);
    const std::uint64_t seq = topic_counts_[it.topic]++;
    if (jsonl_) {
      WriteJsonLine(it, bytes, seq);
    } else {
      WriteMcapMessage(it, bytes, seq);
    }
    ++written;
    ++file_messages_;  // each one as it goes: a failed write's log counts them exactly
  }
  std::lock_guard<std::mutex> lock(counts_mu_);
  counts_.samples += written;
}

void Recorder::CheckSequences(const Batch& b) {
  // Each writer's sequence. A take returns a keyed topic's samples instance
  // by instance, not in the order they were written; but everything a writer
  // sent before a take is in it (reliable, in order), so sorting one take's
  // values restores each writer's order.
  struct Seq {
    std::uint32_t topic, writer;
    std::uint64_t value;
    std::uint32_t group;
    bool operator<(const Seq& o) const {
      return std::tie(topic, writer, value) < std::tie(o.topic, o.writer, o.value);
    }
  };
  std::vector<Seq> seqs;
  for (const Item& it : b.items) {
    Seq q{it.topic, it.writer, 0, 1};
    if (ExtractSequence(*topics_[it.topic],
                        std::span<const std::uint8_t>(b.bytes.data() + it.offset, it.size), q.value,
                        q.group)) {
      seqs.push_back(q);
    }
  }
  std::stable_sort(seqs.begin(), seqs.end());
  for (const Seq& q : seqs) {
    CheckSequence(*topics_[q.topic], q.topic, q.writer, q.value, q.group);
    if (topics_[q.topic]->raw.id == dds::TopicId::kTransition) {
      last_transition_ = std::max(last_transition_, static_cast<std::int64_t>(q.value));
    }
  }
}

void Recorder::WriteJsonLine(const Item& it, std::span<const std::uint8_t> bytes,
                             std::uint64_t seq) {
  const Topic& t = *topics_[it.topic];
  nlohmann::json sample = nullptr;
  try {
    dds::DecodedSample s(t.raw.desc, bytes);
    if (t.raw.id) sample = dds::SampleJson(*t.raw.id, s.get());
  } catch (const dds::CdrError& e) {
    sample = {{"error", e.what()}};
  }
  nlohmann::json line = {{"topic", t.raw.name},
                         {"seq", seq},
                         {"recv_ns", it.recv_ns},
                         {"source_ns", it.source_ns},
                         {"writer", writers_[it.writer].first},
                         {"sample", std::move(sample)}};
  const std::string text = line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::fwrite(text.data(), 1, text.size(), jsonl_file_);
  std::fputc('\n', jsonl_file_);
}

void Recorder::WriteMcapMessage(const Item& it, std::span<const std::uint8_t> bytes,
                                std::uint64_t seq) {
  mcap::Message m;
  m.channel_id = channel_of_[it.topic];
  m.sequence = static_cast<std::uint32_t>(seq + 1);
  m.log_time = static_cast<mcap::Timestamp>(it.recv_ns);
  m.publish_time = static_cast<mcap::Timestamp>(std::max<std::int64_t>(it.source_ns, 0));
  m.data = bytes;
  mcap_->Write(m);
}

void Recorder::WriterLoop() {
  try {
    for (;;) {
      bool stop = false;
      const std::deque<Batch> work = TakeWork(stop);
      ProcessWork(work);
      const auto now = std::chrono::steady_clock::now();
      FlushIfDue(now);
      KeepRoomForTheSummary();
      LogProgress(now);
      if (!stop && SplitDue(ro_, file_messages_, McapBytes(),
                            std::chrono::duration<double>(now - file_opened_).count())) {
        CloseFile();
        ++file_index_;
        OpenFile();
        spdlog::info("split: now writing {}", RecordingFileName(ro_.out, true, file_index_));
      }
      if (stop && work.empty()) {
        std::lock_guard<std::mutex> lock(mu_);
        if (queue_.empty()) break;
      }
    }
    CloseFile();
  } catch (const std::exception& e) {
    OnWriteFailure(e);
  }
}

void Recorder::OnWriteFailure(const std::exception& e) {
  // First make room for the log lines (on a full disk they would be lost).
  const std::uint64_t freed = reserve_ ? reserve_->Release() : 0;
  const bool split = ro_.split_mib > 0 || ro_.split_seconds > 0;
  const std::string file = RecordingFileName(ro_.out, split, file_index_);
  const std::string failure = std::string("the recording failed: ") + e.what();
  spdlog::error("{}{}", failure,
                freed ? " (" + std::to_string(freed / 1024) + " KiB of reserve freed)" : "");
  if (!jsonl_ && mcap_) CloseAtLastFlush(file, failure);
  std::lock_guard<std::mutex> lock(mu_);
  failure_ = failure;
  failed_.store(true);
}

std::deque<Recorder::Batch> Recorder::TakeWork(bool& stop) {
  std::deque<Batch> work;
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait_for(lock, std::chrono::milliseconds(100), [&] { return !queue_.empty() || stopping_; });
  work.swap(queue_);
  stop = stopping_;
  return work;
}

void Recorder::ProcessWork(const std::deque<Batch>& work) {
  std::size_t done_bytes = 0;
  for (const Batch& b : work) {
    Process(b);
    done_bytes += b.bytes.size() + b.items.size() * sizeof(Item);
  }
  std::lock_guard<std::mutex> lock(mu_);
  queued_bytes_ -= std::min(queued_bytes_, done_bytes);
}

void Recorder::FlushIfDue(std::chrono::steady_clock::time_point now) {
  const auto flush_period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(ro_.flush_seconds));
  // An idle recorder still puts what it holds on disk.
  if (now - last_flush_ < (jsonl_ ? std::chrono::milliseconds(100) : flush_period)) return;
  if (jsonl_) {
    if (std::fflush(jsonl_file_) != 0) {
      const int err = errno;
      throw std::runtime_error(
          "cannot write " + ro_.out + ": " + std::strerror(err) +
          (err == ENOSPC || err == EDQUOT ? " (" + mcap::FreeSpaceOf(ro_.out) + ")" : ""));
    }
  } else if (mcap_->pending_chunk_bytes() > 0) {
    mcap_->Flush();
  }
  last_flush_ = now;
}

void Recorder::LogProgress(std::chrono::steady_clock::time_point now) {
  // A line the launcher follows (deploy/iac-stack: the run's progress).
  if (last_transition_ > logged_transition_ &&
      now - last_progress_log_ >= std::chrono::seconds(2)) {
    spdlog::info("progress: recorded transitions up to step {}", last_transition_);
    logged_transition_ = last_transition_;
    last_progress_log_ = now;
  }
}

std::optional<std::uint64_t> Recorder::McapBytes() const {
  if (jsonl_ || !mcap_) return std::nullopt;
  return mcap_->bytes_written() + mcap_->pending_chunk_bytes();
}

}  // namespace iac::svc
