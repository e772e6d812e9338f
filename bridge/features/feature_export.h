#pragma once

// Feature export (`navbridge features`, docs/features.md): the 36-view features of every node of
// a world, rendered and encoded by the same ViewObserver the built-in agents observe with, so an
// agent that reads a feature file sees exactly what it would see rendered at that camera.
//
// Frames and units: cameras are in the scan's world frame W (z up, metres). The views are the
// panorama's (sim/render/render.h): view index = 12 * elevation level + heading step, elevations
// -30, 0, +30 degrees, headings 0..330 degrees from +y clockwise, world-fixed (view 0 faces
// heading 0 whatever the node), as in Matterport3D's precomputed features.
//
// Thread safety: exportWorldFeatures makes one renderer and extractor per thread; the world is
// read only.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bridge/episode/observations.h"
#include "bridge/graph/nav_graph.h"
#include "bridge/world/world.h"

namespace navbridge::bridge {

/// Where a node's views are rendered from.
enum class FeatureCamera {
  kNode,  ///< the graph's camera centre (NavGraph::position), as Matterport3D's panoramas.
  kBody,  ///< a body standing on the node: camera_height_m above its floor point.
};

/// "node" or "body".
const char* featureCameraName(FeatureCamera at);
/// Parses "node" or "body"; InputError naming `source` otherwise.
FeatureCamera parseFeatureCamera(const std::string& text, const std::string& source);

struct FeatureExportConfig {
  ObservationConfig observation;  ///< renderer settings and extractor (builtin | semantic | ...).
  FeatureCamera at = FeatureCamera::kNode;
  double camera_height_m = 1.25;  ///< with kBody: the body's camera above the floor point.
  unsigned threads = 1;           ///< 0: one per core. The values do not depend on it.
};

/// The camera centre node `ix` is rendered from, in W.
Eigen::Vector3d featureCameraPoint(const NavGraph& graph, int ix,
                                   const FeatureExportConfig& config);

/// The features of one node: kPanoramaViews rows of `size` floats, row k = view index k.
struct NodeFeatures {
  std::string scan;
  std::string viewpoint;
  std::vector<float> values;  ///< 36 * size floats, row-major.
};

/// Renders the 36 views of every node of `world` (every record of its graph, in index order,
/// included or not: Matterport3D's feature files hold every panorama) and encodes them with
/// `config.observation.features`. `done(n)` is called (from any thread, serialised) after each
/// node with the number finished so far. InputError when the world has no mesh or the extractor
/// spec is bad.
std::vector<NodeFeatures> exportWorldFeatures(const World& world, const FeatureExportConfig& config,
                                              const std::function<void(std::size_t)>& done = {});

}  // namespace navbridge::bridge
