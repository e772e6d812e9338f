#include "sim/core/rng.h"

#include <cmath>

#include "sim/core/error.h"

namespace navbridge {

std::uint64_t mixSeed(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

std::uint64_t deriveSeed(std::uint64_t parent, std::uint64_t tag) {
  return mixSeed(parent ^ mixSeed(tag + 1));
}

std::uint64_t combineSeed(std::uint64_t seed, std::uint64_t value) {
  std::uint64_t x = seed ^ (value + 0x9E3779B97F4A7C15ull + (seed << 6) + (seed >> 2));
  x ^= x >> 31;
  x *= 0xBF58476D1CE4E5B9ull;
  x ^= x >> 27;
  return x;
}

std::uint64_t textSeed(std::uint64_t run_seed, const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  std::uint64_t z = h ^ (run_seed + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2));
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

Rng::Rng(std::uint64_t seed) : seed_(seed), engine_(mixSeed(seed)) {}

Rng Rng::fork(std::uint64_t tag) const { return Rng(deriveSeed(seed_, tag)); }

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

double Rng::uniform01() { return random::fraction53(engine_); }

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

namespace random {
namespace {

// The full 128-bit product a * b as (high, low) words, from 32-bit halves.
std::pair<std::uint64_t, std::uint64_t> multiply(std::uint64_t a, std::uint64_t b) {
  const std::uint64_t a_lo = a & 0xffffffffu, a_hi = a >> 32;
  const std::uint64_t b_lo = b & 0xffffffffu, b_hi = b >> 32;
  const std::uint64_t ll = a_lo * b_lo, lh = a_lo * b_hi, hl = a_hi * b_lo, hh = a_hi * b_hi;
  const std::uint64_t middle = (ll >> 32) + (lh & 0xffffffffu) + (hl & 0xffffffffu);
  const std::uint64_t low = (middle << 32) | (ll & 0xffffffffu);
  const std::uint64_t high = hh + (lh >> 32) + (hl >> 32) + (middle >> 32);
  return {high, low};
}

}  // namespace

double fraction53(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

double canonical(std::mt19937_64& g) {
  // The 64-bit output rounded to a double, scaled by 2^-64; rounding can reach 1.
  const double x = static_cast<double>(g()) * 0x1.0p-64;
  return x >= 1.0 ? std::nextafter(1.0, 0.0) : x;
}

double uniformReal(std::mt19937_64& g, double lo, double hi) {
  return canonical(g) * (hi - lo) + lo;
}

std::uint64_t uniformIndex(std::mt19937_64& g, std::uint64_t n) {
  NAVBRIDGE_CHECK(n > 0, "random::uniformIndex: empty range");
  std::pair<std::uint64_t, std::uint64_t> product = multiply(g(), n);  // (high, low)
  if (product.second < n) {
    const std::uint64_t threshold = (0 - n) % n;  // 2^64 mod n
    while (product.second < threshold) product = multiply(g(), n);
  }
  return product.first;
}

double Normal::operator()(std::mt19937_64& g) {
  if (has_saved_) {
    has_saved_ = false;
    return saved_;
  }
  double x = 0.0, y = 0.0, r2 = 0.0;
  do {
    x = 2.0 * canonical(g) - 1.0;
    y = 2.0 * canonical(g) - 1.0;
    r2 = x * x + y * y;
  } while (r2 > 1.0 || r2 == 0.0);
  const double scale = std::sqrt(-2.0 * std::log(r2) / r2);
  saved_ = x * scale;
  has_saved_ = true;
  return y * scale;
}

std::pair<std::uint64_t, std::uint64_t> twoIndices(std::mt19937_64& g, std::uint64_t b0,
                                                   std::uint64_t b1) {
  const std::uint64_t x = uniformIndex(g, b0 * b1);
  return {x / b1, x % b1};
}

}  // namespace random
}  // namespace navbridge
