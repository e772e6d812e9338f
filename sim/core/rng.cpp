#include "sim/core/rng.h"

#include "sim/core/error.h"

namespace navbridge::bridge::worldgen {

std::uint64_t mixSeed(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

Rng::Rng(std::uint64_t seed) : seed_(seed), engine_(mixSeed(seed)) {}

Rng Rng::fork(std::uint64_t tag) const { return Rng(mixSeed(seed_ ^ mixSeed(tag + 1))); }

std::int64_t Rng::uniformInt(std::int64_t lo, std::int64_t hi) {
  NAVBRIDGE_CHECK(lo <= hi, "Rng::uniformInt: empty range");
  const std::uint64_t span = static_cast<std::uint64_t>(hi) - static_cast<std::uint64_t>(lo);
  if (span == ~0ULL) return static_cast<std::int64_t>(next());
  const std::uint64_t n = span + 1;
  // Reject the top partial block of 2^64 values so that every residue is equally likely.
  const std::uint64_t rem = (~0ULL % n + 1) % n;  // 2^64 mod n
  std::uint64_t x = next();
  while (x > ~0ULL - rem) x = next();
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(lo) + x % n);
}

std::size_t Rng::index(std::size_t n) {
  NAVBRIDGE_CHECK(n > 0, "Rng::index: empty range");
  return static_cast<std::size_t>(uniformInt(0, static_cast<std::int64_t>(n) - 1));
}

double Rng::uniform01() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

std::string Rng::hex32() {
  static const char kDigits[] = "0123456789abcdef";
  std::string out(32, '0');
  for (int half = 0; half < 2; ++half) {
    std::uint64_t x = next();
    for (int k = 0; k < 16; ++k) {
      out[static_cast<std::size_t>(half * 16 + k)] = kDigits[x & 0xF];
      x >>= 4;
    }
  }
  return out;
}

}  // namespace navbridge::bridge::worldgen
