// The seeded generator behind every random draw (docs/algorithm.md: the same
// seed and config give the same run, bit for bit). Uniform draws are computed from the
// raw 64-bit output, not through std:: distributions, whose algorithms are
// implementation-defined; so a run is the same on every standard library.
// It counts its raw 64-bit draws, so that a process that died can bring a
// generator back to where it was: Rng(seed, stream), then Discard(draws)
// (the distributed selector resumes so, docs/architecture.md).
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <string>

namespace iac {

class Rng {
  __extension__ typedef unsigned __int128 U128;

 public:
  // Seeds the generator from `seed` and a `stream` number, so that the world
  // and the agent draw from independent, reproducible streams.
  explicit Rng(std::uint64_t seed = 0, std::uint64_t stream = 0) : engine_(Mix(seed, stream)) {}

  // Uniform in [0, 1), 53 random bits.
  double Uniform() {
    // Through int64 so that the conversion is one instruction.
    return static_cast<double>(static_cast<std::int64_t>(Next() >> 11)) * 0x1.0p-53;
  }
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Two independent uniforms in [0, 1) with 32 random bits each, from one
  // 64-bit draw: enough for float32 actions, at half the cost.
  void UniformPair(double& a, double& b) {
    const std::uint64_t x = Next();
    a = static_cast<double>(static_cast<std::int64_t>(x >> 32)) * 0x1.0p-32;
    b = static_cast<double>(static_cast<std::int64_t>(x & 0xFFFFFFFFull)) * 0x1.0p-32;
  }
  // Uniform integer in [0, n), n > 0 (Lemire's unbiased multiply-shift).
  std::uint64_t Below(std::uint64_t n) {
    for (;;) {
      const U128 m = static_cast<U128>(Next()) * n;
      const auto low = static_cast<std::uint64_t>(m);
      if (low >= n || low >= (0 - n) % n) {
        return static_cast<std::uint64_t>(m >> 64);
      }
    }
  }
  // True with probability p.
  bool Bernoulli(double p) { return Uniform() < p; }
  // Standard normal by the Box-Muller transform (one value per call).
  double Normal() {
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

  // The raw 64-bit draws made since construction (Discard counts too).
  std::uint64_t draws() const { return draws_; }
  // Skips `n` raw draws: afterwards the generator is where it would be had it
  // made them (O(n), a few ns a draw).
  void Discard(std::uint64_t n) {
    engine_.discard(n);
    draws_ += n;
  }

  // The generator's full state as text, and back (for learner snapshots).
  // The draw count is not part of the state: Restore leaves it unchanged.
  std::string Save() const;
  // Throws std::invalid_argument if `state` is not a saved generator state.
  void Restore(const std::string& state);

  bool operator==(const Rng& other) const { return engine_ == other.engine_; }

 private:
  std::uint64_t Next() {
    ++draws_;
    return engine_();
  }
  static std::uint64_t Mix(std::uint64_t seed, std::uint64_t stream) {
    // SplitMix64 finaliser over the pair, so nearby seeds give unrelated
    // streams.
    std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + stream + 0x632BE59BD9B4E019ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  std::mt19937_64 engine_;
  std::uint64_t draws_ = 0;
};

}  // namespace iac
