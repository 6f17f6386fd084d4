#include "common/snapshot/writer.h"

#include <chrono>

namespace iac::snapshot {

Writer::Writer(std::filesystem::path dir, std::size_t keep,
               std::function<void(const Result&)> report, std::uintmax_t margin)
    : dir_(std::move(dir)),
      keep_(keep),
      margin_(margin),
      report_(std::move(report)),
      thread_([this] { Loop(); }) {}

Writer::~Writer() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

bool Writer::Submit(PredictorSnapshot s) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (busy_) return false;
    next_ = std::move(s);
    busy_ = true;
  }
  cv_.notify_all();
  return true;
}

bool Writer::Busy() const {
  std::lock_guard<std::mutex> lock(mu_);
  return busy_;
}

void Writer::Wait() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [&] { return !busy_; });
}

void Writer::Loop() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    cv_.wait(lock, [&] { return stop_ || next_.has_value(); });
    if (!next_) return;  // stopped, nothing left to write
    const PredictorSnapshot s = std::move(*next_);
    next_.reset();
    lock.unlock();
    const Result r = Write(s);
    report_(r);
    lock.lock();
    busy_ = false;
    cv_.notify_all();
  }
}

void Writer::CheckRoom(const std::filesystem::path& path, std::size_t bytes) const {
  if (margin_ == 0) return;
  std::error_code ec;
  const std::filesystem::space_info space = std::filesystem::space(dir_, ec);
  if (ec) return;  // the write says what is wrong
  if (space.available < bytes + margin_) {
    throw SnapshotError("not writing " + path.string() + ": it needs " + std::to_string(bytes) +
                        " bytes and " + dir_.string() + " has " + std::to_string(space.available) +
                        " free, less than that plus the " + std::to_string(margin_ >> 20) +
                        " MiB left for the recording");
  }
}

Writer::Result Writer::Write(const PredictorSnapshot& s) const {
  const auto t0 = std::chrono::steady_clock::now();
  Result r;
  r.step = s.shard.step;
  r.path = FileOf(dir_, r.step);
  try {
    const std::string bytes = Encode(s);
    r.bytes = bytes.size();
    CheckRoom(r.path, bytes.size());
    WriteAtomically(r.path, bytes);
    Prune(dir_, keep_);
  } catch (const SnapshotError& e) {
    r.error = e.what();
  } catch (const std::bad_alloc&) {
    r.error = "out of memory encoding " + r.path.string();
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace iac::snapshot
