// iac-recorder: writes every sample of every topic into MCAP (docs/mcap.md).
#include "common/dds/service.h"
#include "services/recorder/recorder.h"

int main(int argc, char** argv) {
  iac::svc::RecorderOptions ro;
  return iac::dds::ServiceMain(
      argc, argv, "recorder",
      "iac-recorder: subscribes to every topic of the run and writes each sample's\n"
      "serialized bytes into an MCAP file (docs/mcap.md); an --out ending in .jsonl\n"
      "writes JSON lines instead. Stops once every other service of --stack reports\n"
      "done, or on SIGINT/SIGTERM; counts and reports every sample it missed.",
      [&](CLI::App& app) {
        app.add_option("-o,--out", ro.out, "the file to write (.mcap, or .jsonl for JSON lines)")
            ->capture_default_str();
        app.add_option("--include", ro.include,
                       "record only topics matching these globs (repeatable)");
        app.add_option("--exclude", ro.exclude,
                       "do not record topics matching these globs (repeatable)");
        app.add_option("--compression", ro.compression, "chunk compression: zstd or none")
            ->capture_default_str();
        app.add_option("--zstd-level", ro.zstd_level, "zstd level")->capture_default_str();
        app.add_option("--chunk-kib", ro.chunk_kib, "uncompressed KiB at which a chunk closes")
            ->capture_default_str();
        app.add_option("--split-mib", ro.split_mib,
                       "start a new file after this many MiB (0: never)")
            ->capture_default_str();
        app.add_option("--split-seconds", ro.split_seconds,
                       "start a new file after this many seconds (0: never)")
            ->capture_default_str();
        app.add_option("--queue-mib", ro.queue_mib,
                       "bytes waiting for the writer thread at most; beyond, samples are dropped "
                       "and counted")
            ->capture_default_str();
        app.add_option("--flush-seconds", ro.flush_seconds,
                       "close the open chunk at least this often (what SIGKILL can lose)")
            ->capture_default_str();
        app.add_option("--stats-seconds", ro.stats_seconds,
                       "log the receive rate this often (0: never)")
            ->capture_default_str();
        app.add_option("--reserve-kib", ro.reserve_kib,
                       "disk space held back and freed when a write fails, so that the logs "
                       "survive a full disk (0: none)")
            ->capture_default_str();
        app.add_flag("--best-effort", ro.best_effort,
                     "subscribe best effort: never holds a reliable writer back, may miss (and "
                     "count) samples");
        app.add_flag("--ddsperf", ro.ddsperf,
                     "also record ddsperf's data topic DDSPerfRDataKS (bench)");
      },
      [&](const iac::dds::ServiceOptions& o, const iac::Experiment& e) {
        return std::make_unique<iac::svc::Recorder>(o, e, ro);
      });
}
