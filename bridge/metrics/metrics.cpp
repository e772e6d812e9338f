#include "bridge/metrics/metrics.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "sim/core/error.h"

namespace navbridge::bridge {
namespace {

void checkPath(const NavGraph& graph, const std::vector<int>& path, const char* what) {
  NAVBRIDGE_CHECK(!path.empty(), std::string(what) + " must not be empty");
  for (int v : path) {
    NAVBRIDGE_CHECK(v >= 0 && v < graph.size(),
                    std::string(what) + " holds node " + std::to_string(v) + ", graph " +
                        graph.scanId() + " has " + std::to_string(graph.size()) + " nodes");
  }
}

// d(a, b) always reads the row of the first argument, so every metric uses the same floating-point
// value for a pair as a per-source Dijkstra would (d(a, b) and d(b, a) may differ in the last bit).
inline double dist(const NavGraph& graph, int a, int b) {
  return a == b ? 0.0 : graph.distancesFrom(a)[b];
}

double pathLengthUnchecked(const NavGraph& graph, const std::vector<int>& path) {
  double total = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) {
    if (path[k] != path[k - 1]) total += dist(graph, path[k - 1], path[k]);
  }
  return total;
}

double dtwUnchecked(const NavGraph& graph, const std::vector<int>& prediction,
                    const std::vector<int>& reference) {
  // Rolling row of the DP table: row[j] holds D(i, j) once row i is done. D(i, 0) = inf for
  // i >= 1, D(0, 0) = 0, D(0, j) = inf for j >= 1.
  const std::size_t m = reference.size();
  std::vector<double> row(m + 1, kInfDistance);
  row[0] = 0.0;
  for (int p : prediction) {
    const double* from_p = graph.distancesFrom(p);
    double diag = row[0];  // D(i-1, 0)
    row[0] = kInfDistance;
    for (std::size_t j = 1; j <= m; ++j) {
      const int r = reference[j - 1];
      const double cost = p == r ? 0.0 : from_p[r];
      const double up = row[j];  // D(i-1, j)
      row[j] = cost + std::min({up, row[j - 1], diag});
      diag = up;
    }
  }
  return row[m];
}

double ndtwUnchecked(const NavGraph& graph, const std::vector<int>& prediction,
                     const std::vector<int>& reference, double success_distance_m) {
  return std::exp(-dtwUnchecked(graph, prediction, reference) /
                  (static_cast<double>(reference.size()) * success_distance_m));
}

// num / den for den = max(..., num): 1 when den == num, which also settles 0/0 (an agent that
// never moves on a start == goal episode) and inf/inf (a reference that crosses components).
inline double ratioOrOne(double num, double den) { return den == num ? 1.0 : num / den; }

double clsUnchecked(const NavGraph& graph, const std::vector<int>& prediction,
                    const std::vector<int>& reference, double success_distance_m) {
  double coverage = 0.0;
  for (int r : reference) {
    const double* from_r = graph.distancesFrom(r);
    double nearest = kInfDistance;
    for (int p : prediction) nearest = std::min(nearest, p == r ? 0.0 : from_r[p]);
    coverage += std::exp(-nearest / success_distance_m);
  }
  const double pc = coverage / static_cast<double>(reference.size());
  if (pc == 0.0) return 0.0;  // CLS = PC * LS with LS in [0, 1]; avoids 0 * inf below.
  const double epl = pc * pathLengthUnchecked(graph, reference);
  const double pl = pathLengthUnchecked(graph, prediction);
  double ls = 0.0;
  if (epl == pl) {
    ls = 1.0;  // 0 == 0 (upstream NaN) or inf == inf
  } else if (std::isinf(epl)) {
    ls = 0.5;  // the limit of EPL / (EPL + |EPL - PL|) for finite PL
  } else {
    ls = epl / (epl + std::abs(epl - pl));
  }
  return pc * ls;
}

}  // namespace

std::vector<int> collapseRepeats(const std::vector<int>& path) {
  std::vector<int> out;
  out.reserve(path.size());
  for (int v : path) {
    if (out.empty() || out.back() != v) out.push_back(v);
  }
  return out;
}

double pathLength(const NavGraph& graph, const std::vector<int>& path) {
  for (int v : path) NAVBRIDGE_CHECK(v >= 0 && v < graph.size(), "path node out of range");
  return pathLengthUnchecked(graph, path);
}

double dtw(const NavGraph& graph, const std::vector<int>& prediction,
           const std::vector<int>& reference) {
  checkPath(graph, prediction, "prediction");
  checkPath(graph, reference, "reference");
  return dtwUnchecked(graph, prediction, reference);
}

double ndtw(const NavGraph& graph, const std::vector<int>& prediction,
            const std::vector<int>& reference, double success_distance_m) {
  checkPath(graph, prediction, "prediction");
  checkPath(graph, reference, "reference");
  return ndtwUnchecked(graph, prediction, reference, success_distance_m);
}

double cls(const NavGraph& graph, const std::vector<int>& prediction,
           const std::vector<int>& reference, double success_distance_m) {
  checkPath(graph, prediction, "prediction");
  checkPath(graph, reference, "reference");
  return clsUnchecked(graph, prediction, reference, success_distance_m);
}

EpisodeMetrics scoreEpisode(const NavGraph& graph, const std::vector<int>& reference,
                            const std::vector<int>& prediction, const MetricOptions& options) {
  checkPath(graph, reference, "reference");
  checkPath(graph, prediction, "prediction");
  const double d_th = options.success_distance_m;
  const int goal = reference.back();

  EpisodeMetrics out;
  out.trajectory_length = pathLengthUnchecked(graph, prediction);
  out.navigation_error = dist(graph, prediction.back(), goal);
  out.oracle_error = kInfDistance;
  for (int p : prediction) out.oracle_error = std::min(out.oracle_error, dist(graph, p, goal));
  out.success = out.navigation_error < d_th ? 1.0 : 0.0;
  out.oracle_success = out.oracle_error < d_th ? 1.0 : 0.0;

  if (out.success > 0.0) {
    const double tl = out.trajectory_length;
    const double shortest = dist(graph, reference.front(), goal);
    const double ref_length = pathLengthUnchecked(graph, reference);
    out.spl = ratioOrOne(shortest, std::max(tl, shortest));
    out.spl_ref_length = ratioOrOne(ref_length, std::max({tl, ref_length, 0.01}));
  }

  if (options.collapse_repeats) {
    const std::vector<int> collapsed = collapseRepeats(prediction);
    out.ndtw = ndtwUnchecked(graph, collapsed, reference, d_th);
    out.cls = clsUnchecked(graph, collapsed, reference, d_th);
    out.steps = static_cast<int>(collapsed.size()) - 1;
  } else {
    out.ndtw = ndtwUnchecked(graph, prediction, reference, d_th);
    out.cls = clsUnchecked(graph, prediction, reference, d_th);
    out.steps = static_cast<int>(prediction.size()) - 1;
  }
  out.sdtw = out.success * out.ndtw;
  return out;
}

}  // namespace navbridge::bridge
