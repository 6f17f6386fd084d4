// iac-recorder: writes every sample of every topic as JSON lines.
#include "common/dds/service.h"
#include "services/recorder/recorder.h"

int main(int argc, char** argv) {
  std::string out = "recording.jsonl";
  return iac::dds::ServiceMain(
      argc, argv, "recorder",
      "iac-recorder: subscribes to every topic of the run and writes each sample it\n"
      "receives as one JSON line (topic, seq, recv_ns, source_ns, writer, sample) to --out;\n"
      "stops once every other service of --stack reports done, or on SIGINT/SIGTERM.",
      [&](CLI::App& app) {
        app.add_option("-o,--out", out, "the JSON-lines file to write")->capture_default_str();
      },
      [&](const iac::dds::ServiceOptions& o, const iac::Experiment& e) {
        return std::make_unique<iac::svc::Recorder>(o, e, out);
      });
}
