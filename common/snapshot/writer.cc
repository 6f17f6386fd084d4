#include "common/snapshot/writer.h"

#include <chrono>

namespace iac::snapshot {

Writer::Writer(std::filesystem::path dir, std::size_t keep,
               std::function<void(const Result&)> report)
    : dir_(std::move(dir)), keep_(keep), report_(std::move(report)), thread_([this] { Loop(); }) {}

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

Writer::Result Writer::Write(const PredictorSnapshot& s) const {
  const auto t0 = std::chrono::steady_clock::now();
  Result r;
  r.step = s.shard.step;
  r.path = FileOf(dir_, r.step);
  try {
    const std::string bytes = Encode(s);
    r.bytes = bytes.size();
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
