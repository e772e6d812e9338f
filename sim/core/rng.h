#pragma once

// The random number generator of the world generator and the trajectory sampler.
//
// Rng wraps std::mt19937_64, whose output sequence the C++ standard fixes, and draws every
// derived quantity (integers in a range, reals, shuffles) with its own arithmetic, so that a
// seed gives bit-identical worlds and episodes on every platform and standard library
// (std::uniform_*_distribution and std::shuffle are implementation-defined).
//
// Streams: fork(tag) gives an independent generator for one part of the work (floor plan,
// furnishing, graph, ids, episodes), seeded from this generator's seed and the tag only, so
// that adding draws to one part does not change the others.
//
// Not thread-safe; one Rng per thread of work.

#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace navbridge::bridge::worldgen {

/// SplitMix64 finaliser: a bijective 64-bit mix, used to derive seeds.
std::uint64_t mixSeed(std::uint64_t x);

class Rng {
 public:
  explicit Rng(std::uint64_t seed);

  /// The seed this generator was built from.
  std::uint64_t seed() const { return seed_; }
  /// An independent generator for stream `tag` (see the file comment).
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

}  // namespace navbridge::bridge::worldgen
