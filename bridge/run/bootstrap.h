#pragma once

// The percentile bootstrap that every interval of navbridge comes from: the robustness table's
// (episodes resampled with all their seeds, bridge/run/robustness.h) and the comparison of two
// runs' (paths resampled with all their episodes, bridge/run/comparison.h). Deterministic: the
// draws come from a generator seeded by the caller.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace navbridge::bridge {

/// `resamples` draws (none when it is <= 0), each of `n` indices in [0, n) taken with
/// replacement, from one std::mt19937_64 seeded with `seed`, in order: the same arguments give
/// the same draws. A caller resamples whatever its units are (episodes, paths) with them, and
/// shares one set of draws between its metrics.
std::vector<std::vector<std::size_t>> bootstrapDraws(std::size_t n, int resamples,
                                                     std::uint64_t seed);

/// The 95 % percentile interval of a statistic's values over the draws (linear interpolation
/// between order statistics); the non-finite values are left out, and with none left the
/// interval is [fallback, fallback].
struct BootstrapInterval {
  double lo = 0.0;
  double hi = 0.0;
};
BootstrapInterval percentileInterval95(std::vector<double> values, double fallback);

}  // namespace navbridge::bridge
