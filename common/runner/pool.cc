#include "common/runner/pool.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <thread>

namespace iac {
namespace {

// Prints progress lines until `done` reaches `runs`: one every period, and
// one at the end (then a newline on a terminal).
void ShowProgress(const ProgressStyle& style, std::uint32_t runs, std::uint64_t total_steps,
                  const std::atomic<std::uint32_t>& done, const std::atomic<std::uint64_t>& steps) {
  const bool tty = isatty(STDERR_FILENO) != 0;
  const auto t0 = std::chrono::steady_clock::now();
  const auto period = tty ? std::chrono::milliseconds(250) : style.pipe_period;
  auto last = t0;
  bool finished = false;
  while (!finished) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    finished = done.load() >= runs;
    const auto now = std::chrono::steady_clock::now();
    if (!finished && now - last < period) continue;
    last = now;
    const double secs = std::chrono::duration<double>(now - t0).count();
    std::fputs(ProgressLine(style, tty, done.load(), runs, steps.load(), total_steps, secs).c_str(),
               stderr);
  }
  if (tty) std::fputc('\n', stderr);
}

}  // namespace

std::string ProgressLine(const ProgressStyle& style, bool tty, std::uint32_t runs_done,
                         std::uint32_t runs, std::uint64_t steps_done, std::uint64_t total_steps,
                         double seconds) {
  char percent[32] = "";
  if (style.percent) {
    std::snprintf(percent, sizeof percent, " (%.0f%%)",
                  total_steps
                      ? 100.0 * static_cast<double>(steps_done) / static_cast<double>(total_steps)
                      : 100.0);
  }
  char line[256];
  std::snprintf(line, sizeof line, "%s[%s] runs %u/%u  steps %llu/%llu%s  %.0f steps/s%s",
                tty ? "\r" : "", style.tag.c_str(), runs_done, runs,
                static_cast<unsigned long long>(steps_done),
                static_cast<unsigned long long>(total_steps), percent,
                seconds > 0 ? static_cast<double>(steps_done) / seconds : 0.0, tty ? "" : "\n");
  return line;
}

std::vector<std::string> RunJobs(std::uint32_t count, unsigned threads, std::uint64_t total_steps,
                                 const BatchJob& job, const ProgressStyle* style) {
  std::vector<std::string> errors(count);
  std::atomic<std::uint32_t> next{0}, done{0};
  std::atomic<std::uint64_t> steps{0};
  auto worker = [&] {
    for (std::uint32_t i; (i = next.fetch_add(1)) < count;) {
      try {
        job(i, steps);
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
      done.fetch_add(1);
    }
  };
  std::vector<std::thread> pool;
  const unsigned n = std::max(1u, std::min<unsigned>(threads, count));
  for (unsigned t = 0; t < n; ++t) pool.emplace_back(worker);
  if (style) ShowProgress(*style, count, total_steps, done, steps);
  for (auto& th : pool) th.join();
  return errors;
}

void ThrowIfAnyFailed(const std::vector<std::string>& errors, std::uint64_t first_seed) {
  for (std::size_t i = 0; i < errors.size(); ++i) {
    if (!errors[i].empty()) {
      throw std::runtime_error("run with seed " + std::to_string(first_seed + i) +
                               " failed: " + errors[i]);
    }
  }
}

}  // namespace iac
