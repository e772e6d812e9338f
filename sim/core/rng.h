#pragma once

// The one random module: seed derivation, the world generator's Rng, and the portable draws
// every other recorded result uses (noise, start poses, agents, training, bootstrap).
//
// Every draw is computed here from a std::mt19937_64, whose output sequence the C++ standard
// fixes, so a seed gives the same result with every standard library (the std:: distributions
// and std::shuffle are implementation-defined; no recorded result uses them). The free
// functions in `random` follow libstdc++'s algorithms (GCC 11 and later) step for step, so
// results recorded before they existed are unchanged. Not thread-safe: one generator per
// thread of work. docs/architecture.md lists the streams and their seeds.

#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace navbridge {

/// SplitMix64 finaliser: a bijective 64-bit mix.
std::uint64_t mixSeed(std::uint64_t x);

/// The seed of stream `tag` of a generator seeded `parent`: mixSeed(parent ^ mixSeed(tag + 1)).
std::uint64_t deriveSeed(std::uint64_t parent, std::uint64_t tag);

/// A seed from a seed and a value (boost's hash_combine, then half a SplitMix64 round); the
/// training schedule's per-stage, per-step and per-iteration streams.
std::uint64_t combineSeed(std::uint64_t seed, std::uint64_t value);

/// A seed from a run seed and a text (FNV-1a of the text, combined, then SplitMix64); the
/// per-episode seed of a run, keyed by instr_id.
std::uint64_t textSeed(std::uint64_t run_seed, const std::string& text);

/// The world generator's and trajectory sampler's generator: a mt19937_64 seeded with
/// mixSeed(seed), with independent streams by tag (fork), and its own draws.
class Rng {
 public:
  explicit Rng(std::uint64_t seed);

  /// The seed this generator was built from.
  std::uint64_t seed() const { return seed_; }
  /// An independent generator for stream `tag`, seeded deriveSeed(seed(), tag): adding draws
  /// to one stream does not change the others.
  Rng fork(std::uint64_t tag) const;

  /// The next raw 64-bit output.
  std::uint64_t next() { return engine_(); }
  /// Uniform integer in [lo, hi], both included (lo <= hi), without modulo bias.
  std::int64_t uniformInt(std::int64_t lo, std::int64_t hi);
  /// Uniform index in [0, n) (n > 0).
  std::size_t index(std::size_t n);
  /// Uniform real in [0, 1) with 53 random bits.
  double uniform01();
  /// Uniform real in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }
  /// true with probability p.
  bool chance(double p) { return uniform01() < p; }
  /// 32 lowercase hex characters (a Matterport3D-style viewpoint id).
  std::string hex32();

  /// Fisher-Yates shuffle with this generator.
  template <typename T>
  void shuffle(std::vector<T>& v) {
    for (std::size_t i = v.size(); i > 1; --i) {
      const std::size_t j = index(i);
      std::swap(v[i - 1], v[j]);
    }
  }
  /// A uniformly chosen element (v non-empty).
  template <typename T>
  const T& pick(const std::vector<T>& v) {
    return v[index(v.size())];
  }

 private:
  std::uint64_t seed_;
  std::mt19937_64 engine_;
};

/// Portable draws on a std::mt19937_64 (see the file comment).
namespace random {

/// Uniform real in [0, 1) from the top 53 bits of the next output (the planner's samples and
/// Rng::uniform01).
double fraction53(std::mt19937_64& g);

/// Uniform real in [0, 1): the next output times 2^-64 (at most the largest double below 1).
double canonical(std::mt19937_64& g);

/// Uniform real in [lo, hi): canonical(g) * (hi - lo) + lo.
double uniformReal(std::mt19937_64& g, double lo, double hi);

/// Uniform integer in [0, n) for n >= 1, without bias (Lemire's multiply-and-reject).
std::uint64_t uniformIndex(std::mt19937_64& g, std::uint64_t n);

/// Standard normal draws (Marsaglia's polar method): each pair of accepted uniforms gives two
/// values, the second kept for the next call. One Normal per stream of draws.
class Normal {
 public:
  double operator()(std::mt19937_64& g);

 private:
  double saved_ = 0.0;
  bool has_saved_ = false;
};

/// Uniform shuffle of `v` (Fisher-Yates, two swap positions from one draw while the squared
/// range fits in 64 bits).
template <typename T>
void shuffle(std::vector<T>& v, std::mt19937_64& g);

/// The swap positions of one step of shuffle: (x / b1, x % b1) for x uniform in [0, b0 * b1).
std::pair<std::uint64_t, std::uint64_t> twoIndices(std::mt19937_64& g, std::uint64_t b0,
                                                   std::uint64_t b1);

template <typename T>
void shuffle(std::vector<T>& v, std::mt19937_64& g) {
  const std::uint64_t n = v.size();
  if (n == 0) return;
  auto swapAt = [&v](std::uint64_t a, std::uint64_t b) {
    using std::swap;
    swap(v[static_cast<std::size_t>(a)], v[static_cast<std::size_t>(b)]);
  };
  if (~0ULL / n >= n) {
    std::uint64_t i = 1;
    if (n % 2 == 0) {
      swapAt(i, uniformIndex(g, 2));
      ++i;
    }
    while (i != n) {
      const std::uint64_t range = i + 1;
      const auto [first, second] = twoIndices(g, range, range + 1);
      swapAt(i++, first);
      swapAt(i++, second);
    }
    return;
  }
  for (std::uint64_t i = 1; i != n; ++i) swapAt(i, uniformIndex(g, i + 1));
}

}  // namespace random

}  // namespace navbridge
