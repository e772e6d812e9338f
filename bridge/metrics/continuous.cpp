#include "bridge/metrics/continuous.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace navbridge::bridge {

double polyLength(const std::vector<Eigen::Vector3d>& p) {
  double len = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) len += (p[i] - p[i - 1]).norm();
  return len;
}

std::vector<Eigen::Vector3d> resample(const std::vector<Eigen::Vector3d>& p, double spacing) {
  std::vector<Eigen::Vector3d> out;
  if (p.empty()) return out;
  out.push_back(p.front());
  double carry = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) {
    const Eigen::Vector3d a = p[i - 1];
    const Eigen::Vector3d d = p[i] - a;
    const double len = d.norm();
    double s = spacing - carry;
    while (s <= len) {
      out.push_back(a + d * (s / len));
      s += spacing;
    }
    carry = len - (s - spacing);
  }
  if ((out.back() - p.back()).norm() > 1e-9) out.push_back(p.back());
  return out;
}

double euclideanNdtw(const std::vector<Eigen::Vector3d>& q, const std::vector<Eigen::Vector3d>& r,
                     double d_th) {
  const std::size_t n = q.size();
  const std::size_t m = r.size();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> prev(m + 1, inf), cur(m + 1, inf);
  prev[0] = 0.0;
  for (std::size_t i = 1; i <= n; ++i) {
    cur[0] = inf;
    for (std::size_t j = 1; j <= m; ++j) {
      const double c = (q[i - 1] - r[j - 1]).norm();
      cur[j] = c + std::min({prev[j], cur[j - 1], prev[j - 1]});
    }
    std::swap(prev, cur);
  }
  return std::exp(-prev[m] / (static_cast<double>(m) * d_th));
}

}  // namespace navbridge::bridge
