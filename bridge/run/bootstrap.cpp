#include "bridge/run/bootstrap.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "sim/core/rng.h"

namespace navbridge::bridge {

std::vector<std::vector<std::size_t>> bootstrapDraws(std::size_t n, int resamples,
                                                     std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::vector<std::size_t>> draws(static_cast<std::size_t>(std::max(0, resamples)));
  for (auto& d : draws) {
    d.resize(n);
    for (auto& i : d) i = random::uniformIndex(rng, n);
  }
  return draws;
}

BootstrapInterval percentileInterval95(std::vector<double> values, double fallback) {
  values.erase(
      std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
      values.end());
  if (values.empty()) return {fallback, fallback};
  std::sort(values.begin(), values.end());
  const auto q = [&](double p) {
    const double pos = p * static_cast<double>(values.size() - 1);
    const std::size_t i = static_cast<std::size_t>(std::floor(pos));
    const std::size_t j = std::min(i + 1, values.size() - 1);
    return values[i] + (values[j] - values[i]) * (pos - static_cast<double>(i));
  };
  return {q(0.025), q(0.975)};
}

}  // namespace navbridge::bridge
