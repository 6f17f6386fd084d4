// Runs the jobs of a batch on a pool of threads, with an optional progress
// line on stderr. Shared by the runner's batches (iac-run) and the
// experiments' batches (iac-experiment).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace iac {

// What the progress line of a batch looks like.
struct ProgressStyle {
  std::string tag;       // printed as "[tag] runs ..."
  bool percent = false;  // show the share of steps done
  // Between two lines when stderr is not a terminal (on a terminal the line
  // is rewritten in place every 250 ms).
  std::chrono::milliseconds pipe_period{2000};
};

// The progress line of a batch: "[tag] runs D/N  steps d/total (p%)  r steps/s"
// (the percentage only when style.percent). `tty` selects a line rewritten in
// place ("\r" first, no newline) over a line per call.
std::string ProgressLine(const ProgressStyle& style, bool tty, std::uint32_t runs_done,
                         std::uint32_t runs, std::uint64_t steps_done, std::uint64_t total_steps,
                         double seconds);

// One job of a batch: `index` in [0, count); it adds the steps it has done to
// `steps` as it goes (for the progress line).
using BatchJob = std::function<void(std::uint32_t index, std::atomic<std::uint64_t>& steps)>;

// Calls job(i) once for every i in [0, count), on min(threads, count) threads
// (at least one). While they run, prints progress lines on stderr when
// `style` is not null: one every period, and one when the last job is done.
// Returns, per index, the what() of the exception the job threw, or an empty
// string when it returned.
std::vector<std::string> RunJobs(std::uint32_t count, unsigned threads, std::uint64_t total_steps,
                                 const BatchJob& job, const ProgressStyle* style);

// Throws std::runtime_error "run with seed S failed: what" for the first
// non-empty entry of `errors` (from RunJobs), S = first_seed + its index;
// returns when every entry is empty.
void ThrowIfAnyFailed(const std::vector<std::string>& errors, std::uint64_t first_seed);

}  // namespace iac
