#pragma once

// Metrics of continuous paths (polylines of points in W, metres), for the continuous half of an
// episode's metrics (bridge/episode/runner.h): length, even resampling, and nDTW with
// Euclidean matching costs (Ilharco et al. 2019, with the graph's geodesic replaced by the
// straight-line distance; docs/eval.md, "continuous").

#include <vector>

#include <Eigen/Core>

namespace navbridge::bridge {

/// Sum of the segment lengths, m (0 for fewer than two points).
double polyLength(const std::vector<Eigen::Vector3d>& path_W);

/// Points every `spacing_m` along the polyline, the first and the last point included (the last
/// also when it is closer than spacing_m to the one before). `spacing_m` > 0.
std::vector<Eigen::Vector3d> resample(const std::vector<Eigen::Vector3d>& path_W, double spacing_m);

/// nDTW = exp(-DTW(query, reference) / (|reference| * d_th_m)), DTW with Euclidean costs.
/// Both paths non-empty.
double euclideanNdtw(const std::vector<Eigen::Vector3d>& query_W,
                     const std::vector<Eigen::Vector3d>& reference_W, double d_th_m);

}  // namespace navbridge::bridge
