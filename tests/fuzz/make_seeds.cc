// fuzz_seeds OUT: writes the generated part of the fuzz targets' seed
// corpus (docs/fuzzing.md) into OUT/samples and OUT/mcap:
//   samples/<type>[-<variant>]: for fuzz_samples, the type's index in
//     TopicTable() as the first byte, then a real sample of the type as DDS
//     serializes it (Cyclone's CDR writer, XCDR2, the encapsulation header
//     first), little- and big-endian;
//   mcap/<variant>.mcap: for fuzz_mcap, small recordings written by the
//     project's McapWriter as the recorder writes them (schemas with the IDL,
//     channels with the QoS metadata, the config attachment, the
//     iac.recorder metadata), in its layouts: zstd chunks, plain chunks, no
//     chunks, no summary, no CRCs.
// Exit 0 on success, 1 if a file cannot be written, 2 on a usage error.
#include <dds/ddsi/ddsi_cdrstream.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "common/dds/convert.h"
#include "common/dds/raw.h"
#include "common/dds/recording_idl.h"
#include "common/mcap/conventions.h"
#include "common/mcap/writer.h"
#include "common/worlds/playground.h"
#include "common/worlds/toy_room.h"

namespace {

using namespace iac;
namespace fs = std::filesystem;
using dds::TopicId;

constexpr const char* kRun = "seed-run";

// A sample's bytes as DDS carries them: the D_CDR2 encapsulation header
// (0x0009 little-endian, 0x0008 big-endian), then XCDR2.
std::vector<std::uint8_t> Serialize(const dds_topic_descriptor_t* desc, const void* sample,
                                    bool little) {
  std::vector<std::uint8_t> out{0x00, static_cast<std::uint8_t>(little ? 0x09 : 0x08), 0, 0};
  dds_ostream_t os;
  dds_ostream_init(&os, 0, 2);
  if (little) {
    dds_stream_writeLE(reinterpret_cast<dds_ostreamLE_t*>(&os), static_cast<const char*>(sample),
                       desc->m_ops);
  } else {
    dds_stream_writeBE(reinterpret_cast<dds_ostreamBE_t*>(&os), static_cast<const char*>(sample),
                       desc->m_ops);
  }
  out.insert(out.end(), os.m_buffer, os.m_buffer + os.m_index);
  dds_ostream_fini(&os);
  return out;
}

// One real sample of each type, with the storage its views point into.
struct Samples {
  WorldSpec toy = ToyRoom().spec();
  WorldSpec play = Playground().spec();
  dds::WorldSpecSample toy_spec{toy, kRun, 5000};
  dds::WorldSpecSample play_spec{play, kRun, 0};
  std::vector<float> sensors = std::vector<float>(toy.sensor_dim(), 0.25f);
  std::vector<float> action = std::vector<float>(toy.motor_dim(), 0.5f);
  std::vector<float> sm = std::vector<float>(toy.sm_dim(), 0.5f);
  std::vector<std::uint64_t> visits{3, 1, 4};
  std::string run = kRun;
  std::string service = "predictor", message = "waiting for the world spec", peer = "world_bridge";
  // (topic, variant name, sample)
  std::vector<std::pair<TopicId, std::pair<std::string, const void*>>> all;

  iac_msgs_SensorState sensor{};
  iac_msgs_MotorCommand command{};
  iac_msgs_Transition transition{};
  iac_msgs_PredictionError error{};
  iac_msgs_RegionSplit split{};
  iac_msgs_RegionStats stats{};
  iac_msgs_LearningProgress progress{};
  iac_msgs_ServiceStatus status{};
  iac_msgs_PredictorMembership membership{};

  Samples();
};

Samples::Samples() {
  sensor = {dds::Str(run), 7, dds::FloatSeq(sensors), 11, dds::U64Seq(visits)};
  command = {dds::Str(run), 7, dds::FloatSeq(action), true, 2, 0.125, 0, 12, dds::U64Seq(visits)};
  transition = {dds::Str(run), 7, dds::FloatSeq(sm), dds::FloatSeq(sensors)};
  error = {dds::Str(run), 7, 2, 0.5, 0.01, 0.4, true};
  split = dds::ToSample(SplitEvent{7, 2, 3, 4, 1, 0.5, 120, 130}, run);
  stats = {2, dds::Str(run), 7, 250, dds::FloatSeq(sensors), 3};
  progress = {2, dds::Str(run), 7, 0.02, 0.3, 25, 0.31, 2, true, 3};
  status = {dds::Str(service),
            iac_msgs_PREDICTOR,
            dds::Str(run),
            7,
            iac_msgs_WAITING,
            12,
            40,
            41,
            1,
            0,
            1234,
            dds::Str(message),
            dds::Str(peer),
            3};
  membership = {dds::Str(run), 2, 4, 1, 3, 3, 7, 0};
  all = {{TopicId::kWorldSpec, {"toy", &toy_spec.get()}},
         {TopicId::kWorldSpec, {"playground", &play_spec.get()}},
         {TopicId::kSensorState, {"", &sensor}},
         {TopicId::kMotorCommand, {"", &command}},
         {TopicId::kTransition, {"", &transition}},
         {TopicId::kPredictionError, {"", &error}},
         {TopicId::kRegionSplit, {"", &split}},
         {TopicId::kRegionStats, {"", &stats}},
         {TopicId::kLearningProgress, {"", &progress}},
         {TopicId::kServiceStatus, {"", &status}},
         {TopicId::kPredictorMembership, {"", &membership}}};
}

const dds::RawTopic& TopicOf(TopicId id) {
  return dds::StackRawTopics()[static_cast<std::size_t>(id)];
}

void WriteFile(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

// samples/<type>[-<variant>]-<le|be>: the topic's index, then the bytes.
void WriteSamples(const Samples& s, const fs::path& dir) {
  fs::create_directories(dir);
  for (const auto& [id, named] : s.all) {
    const dds::RawTopic& t = TopicOf(id);
    for (const bool little : {true, false}) {
      std::vector<std::uint8_t> bytes{static_cast<std::uint8_t>(id)};
      const std::vector<std::uint8_t> cdr = Serialize(t.desc, named.second, little);
      bytes.insert(bytes.end(), cdr.begin(), cdr.end());
      std::string name = t.type_name.substr(t.type_name.rfind(':') + 1);
      if (!named.first.empty()) name += "-" + named.first;
      WriteFile(dir / (name + (little ? "-le" : "-be")), bytes);
    }
  }
}

// A recording of every sample of `s` (twice, a step apart), as the recorder
// writes one; `full_idl`: the schemas carry the whole IDL as recorded
// (StackRecordingIdl, with its DHEADER members),
// else only the type's name (smaller seeds).
void WriteRecording(const Samples& s, const fs::path& path, mcap::WriterOptions wo, bool full_idl) {
  mcap::McapWriter w(std::make_unique<mcap::FileSink>(path), wo);
  std::vector<std::uint16_t> channel(dds::kTopicCount, 0);
  for (const auto& [id, named] : s.all) {
    const dds::RawTopic& t = TopicOf(id);
    const auto i = static_cast<std::size_t>(id);
    if (channel[i]) continue;
    const std::string idl = full_idl ? dds::StackRecordingIdl() : "module iac_msgs {};";
    const std::uint16_t schema =
        w.AddSchema(t.type_name, std::string(mcap::kSchemaEncodingOmgIdl), idl);
    mcap::KeyValueMap meta{{std::string(mcap::channel_key::kTypeName), t.type_name},
                           {std::string(mcap::channel_key::kPartition), ""}};
    for (const auto& [k, v] : dds::DescribeQos(dds::TopicQos(id))) meta[k] = v;
    channel[i] = w.AddChannel(schema, t.name, std::string(mcap::kMessageEncodingCdr), meta);
  }
  mcap::Attachment a{1000, 1000, "experiment.json", "application/json", {}};
  const std::string cfg = "{\"steps\": 20, \"seed\": 1}";
  a.data.assign(cfg.begin(), cfg.end());
  w.WriteAttachment(a);
  std::uint32_t seq = 0;
  for (int round = 0; round < 2; ++round) {
    for (const auto& [id, named] : s.all) {
      const std::vector<std::uint8_t> bytes = Serialize(TopicOf(id).desc, named.second, true);
      const auto t = static_cast<mcap::Timestamp>(2000 + 10 * seq);
      w.Write(mcap::Message{channel[static_cast<std::size_t>(id)], ++seq, t, t - 1, bytes});
    }
    if (round == 0) w.Flush();
  }
  w.WriteMetadata(mcap::Metadata{"iac.recorder", {{"run_id", kRun}, {"missed_samples", "0"}}});
  w.Close();
}

// mcap/*.mcap in the writer's layouts.
void WriteRecordings(const Samples& s, const fs::path& dir) {
  fs::create_directories(dir);
  mcap::WriterOptions wo;
  wo.library = "iac-recorder";
  wo.flush_period = {};
  wo.sync_on_close = false;
  WriteRecording(s, dir / "recorder-zstd.mcap", wo, true);
  mcap::WriterOptions plain = wo;
  plain.compression = mcap::Compression::kNone;
  WriteRecording(s, dir / "chunks-plain.mcap", plain, false);
  plain.chunk_size = 256;
  WriteRecording(s, dir / "small-chunks.mcap", plain, false);
  mcap::WriterOptions flat = plain;
  flat.chunked = false;
  WriteRecording(s, dir / "unchunked.mcap", flat, false);
  mcap::WriterOptions bare = wo;
  bare.summary = false;
  bare.crcs = false;
  WriteRecording(s, dir / "no-summary.mcap", bare, false);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 || std::string(argv[1]).rfind('-', 0) == 0) {
    const bool help =
        argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h");
    std::fprintf(help ? stdout : stderr, "usage: fuzz_seeds OUT_DIR\n");
    return help ? 0 : 2;
  }
  try {
    const Samples s;
    WriteSamples(s, fs::path(argv[1]) / "samples");
    WriteRecordings(s, fs::path(argv[1]) / "mcap");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_seeds: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
