// Writes a predictor's snapshots off its step loop (docs/distribution.md,
// "Snapshots"): the loop copies its state (Shard::Save, a copy of the rows)
// and hands it over; a thread of the writer encodes it, writes it
// atomically into the directory, keeps the newest files and reports.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "common/snapshot/snapshot.h"

namespace iac::snapshot {

class Writer {
 public:
  // What became of one snapshot: written (error empty), or not, why (the
  // file and the cause), the previous files kept.
  struct Result {
    std::uint64_t step = 0;
    std::filesystem::path path;
    std::size_t bytes = 0;
    double seconds = 0;  // encoding and writing
    std::string error;
  };
  // Free bytes a write leaves on the directory's file system, at least:
  // the recording's reserve for its close on a full disk (docs/deploy.md,
  // "A full disk") is not for snapshots.
  static constexpr std::uintmax_t kDefaultMargin = std::uintmax_t{4} << 20;
  // `report` is called on the writer's thread, once for each snapshot.
  Writer(std::filesystem::path dir, std::size_t keep, std::function<void(const Result&)> report,
         std::uintmax_t margin = kDefaultMargin);
  // Finishes the write under way, if any.
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Hands `s` over and returns at once; false (and `s` dropped) while the
  // previous one is still being written: the caller tries again later.
  bool Submit(PredictorSnapshot s);
  bool Busy() const;
  // Blocks until nothing is being written.
  void Wait();
  const std::filesystem::path& dir() const { return dir_; }

 private:
  void Loop();
  Result Write(const PredictorSnapshot& s) const;
  // Throws SnapshotError when writing `bytes` would leave less than the
  // margin free.
  void CheckRoom(const std::filesystem::path& path, std::size_t bytes) const;

  std::filesystem::path dir_;
  std::size_t keep_;
  std::uintmax_t margin_;
  std::function<void(const Result&)> report_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::optional<PredictorSnapshot> next_;  // handed over, not written yet
  bool busy_ = false;
  bool stop_ = false;
  std::thread thread_;  // last: started once the rest is set
};

}  // namespace iac::snapshot
