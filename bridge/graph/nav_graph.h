#pragma once

// Matterport3D navigation graphs (spec/VLN-FORMATS.md §1).
//
// A NavGraph is one scan's `<scan>_connectivity.json`: its viewpoint records exactly as read
// (so they can be written back unchanged) plus the navigation adjacency and shortest paths.
//
// Frames and units: positions are in the scan's world frame W, z up, metres. A viewpoint's
// position p_WC is its camera centre (the pose translation); the floor point below it is
// p_WC - (0, 0, height).
//
// Adjacency (both MatterSim's simulator and the R2R evaluator): i and j are adjacent iff
// unobstructed[i][j] and both are included. Edge weights are 3-D euclidean distances between
// camera centres. Distances are Dijkstra shortest paths over those weights; unreachable pairs
// have distance +infinity.
//
// Thread safety: a NavGraph is immutable after construction except for its shortest-path cache,
// which is filled once, on first use, under std::call_once; all const methods may be called
// concurrently.

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

namespace navbridge::bridge {

constexpr double kInfDistance = std::numeric_limits<double>::infinity();

/// One record of a connectivity file, with every field kept for a faithful round trip.
struct ViewpointRecord {
  std::string image_id;            ///< 32 lowercase hex characters in Matterport3D.
  std::array<double, 16> pose{};   ///< 4x4 row-major skybox-to-world matrix.
  bool included = true;            ///< false: not part of the simulator's graph.
  std::vector<bool> visible;       ///< line of sight to each record of the file.
  std::vector<bool> unobstructed;  ///< navigable transition to each record of the file.
  double height = 0.0;             ///< camera height above the floor, m.
};

/// A contiguous list of node indices (a view into a NavGraph's adjacency storage).
struct IndexRange {
  const int* first = nullptr;
  const int* last = nullptr;
  const int* begin() const { return first; }
  const int* end() const { return last; }
  std::size_t size() const { return static_cast<std::size_t>(last - first); }
  bool empty() const { return first == last; }
  int operator[](std::size_t i) const { return first[i]; }
};

class NavGraph {
 public:
  /// Builds a graph from records. Validates the records (array lengths, finite poses, unique
  /// ids, affine pose) and throws InputError naming `source` and the field otherwise.
  NavGraph(std::string scan_id, std::vector<ViewpointRecord> records, std::string source);

  NavGraph(const NavGraph&) = delete;
  NavGraph& operator=(const NavGraph&) = delete;
  NavGraph(NavGraph&&) = delete;
  NavGraph& operator=(NavGraph&&) = delete;

  const std::string& scanId() const { return scan_id_; }
  /// The file (or other source) the graph came from, for messages.
  const std::string& source() const { return source_; }

  /// Number of records (included or not). Node indices are record indices, 0..size()-1.
  int size() const { return static_cast<int>(records_.size()); }
  const std::vector<ViewpointRecord>& records() const { return records_; }
  const ViewpointRecord& record(int ix) const { return records_[static_cast<std::size_t>(ix)]; }
  const std::string& viewpointId(int ix) const { return record(ix).image_id; }
  bool included(int ix) const { return record(ix).included; }
  int includedCount() const { return included_count_; }

  /// Index of a viewpoint id, or nullopt.
  std::optional<int> find(std::string_view viewpoint_id) const;

  /// Camera centre of node ix in W (double precision).
  const Eigen::Vector3d& position(int ix) const { return positions_[static_cast<std::size_t>(ix)]; }
  /// Camera centre as MatterSim holds it (parsed as float32).
  const Eigen::Vector3f& positionF(int ix) const {
    return positions_f_[static_cast<std::size_t>(ix)];
  }
  /// The floor point below the camera: position - (0, 0, height).
  Eigen::Vector3d floorPoint(int ix) const;

  /// Navigable neighbours of ix in JSON index order (both ends included). Empty for an
  /// excluded node.
  IndexRange neighbours(int ix) const;
  /// Whether a and b are adjacent.
  bool adjacent(int a, int b) const;
  /// Number of undirected edges.
  int edgeCount() const { return edge_count_; }
  /// Euclidean length of the segment between two camera centres.
  double straightDistance(int a, int b) const { return (position(a) - position(b)).norm(); }

  /// Heading (MatterSim convention: from +y, clockwise, in [0, 2*pi)) of the horizontal
  /// direction from node `from` to node `to`; 0 when they share x and y (near-duplicate
  /// panoramas exist in the real graphs, so no division by zero).
  double headingBetween(int from, int to) const;
  /// Elevation of `to` seen from `from`'s camera, in [-pi/2, pi/2]; 0 for coincident nodes.
  double elevationBetween(int from, int to) const;

  /// Shortest-path distance in metres; +infinity when unreachable; 0 for a == b.
  double distance(int a, int b) const;
  /// Shortest path from a to b, both included; empty when unreachable.
  std::vector<int> shortestPath(int a, int b) const;
  /// The row of distances from `a` to every node (size()).
  const double* distancesFrom(int a) const;

 private:
  struct ShortestPaths {
    std::vector<double> dist;  // size n*n, row-major by source
    std::vector<int> pred;     // size n*n: predecessor of target on a shortest path, -1 if none
  };
  const ShortestPaths& paths() const;

  std::string scan_id_;
  std::string source_;
  std::vector<ViewpointRecord> records_;
  std::vector<Eigen::Vector3d> positions_;
  std::vector<Eigen::Vector3f> positions_f_;
  std::unordered_map<std::string, int> index_;
  std::vector<int> adj_offsets_;  // CSR, size n+1
  std::vector<int> adj_;
  int edge_count_ = 0;
  int included_count_ = 0;

  mutable std::once_flag paths_once_;
  mutable std::unique_ptr<ShortestPaths> paths_;
};

/// Parses one connectivity file's text. `source` names it in errors (usually the file name).
std::vector<ViewpointRecord> parseConnectivity(const std::string& text, const std::string& source);

/// Reads `<scan>_connectivity.json`. The scan id is taken from the file name.
std::unique_ptr<NavGraph> loadConnectivityFile(const std::string& path);

/// Serialises records in the connectivity format (one JSON array, one object per record, the
/// six fields in the original order). Numbers are written in their shortest round-trip form, so
/// parse → write → parse is exact.
std::string writeConnectivity(const std::vector<ViewpointRecord>& records);

/// All scans of a connectivity directory (the folder with `scans.txt` and the JSON files).
class NavGraphSet {
 public:
  /// Loads every scan listed in `dir/scans.txt` (or, if `scans` is non-empty, just those), in
  /// parallel on up to `threads` threads (0: hardware concurrency). Throws InputError.
  static NavGraphSet load(const std::string& dir, const std::vector<std::string>& scans = {},
                          unsigned threads = 0);

  /// Takes ownership of already built graphs (tests, generated worlds).
  void add(std::unique_ptr<NavGraph> graph);

  /// The scan, or throws InputError("unknown scan") naming the directory.
  const NavGraph& scan(std::string_view scan_id) const;
  const NavGraph* find(std::string_view scan_id) const;
  /// Scan ids in load order.
  const std::vector<std::string>& scanIds() const { return order_; }
  std::size_t size() const { return order_.size(); }
  const std::string& directory() const { return dir_; }

 private:
  std::string dir_;
  std::vector<std::string> order_;
  std::unordered_map<std::string, std::unique_ptr<NavGraph>> graphs_;
};

}  // namespace navbridge::bridge
