#pragma once

// The fixture house (tests/common/scene_fixtures.h houseScene) with a navigation graph, for the
// bridge's tests: n0 in the left room, n1 through the doorway at x = 4 in the right room, n2
// further right, n3 in the top-right room behind the wall at y = 3.5 (its doorway is at
// x 5.5-6.4, so n1 -> n3 needs a detour).

#include <algorithm>
#include <memory>

#include "bridge/episode/runner.h"
#include "bridge/graph/nav_graph.h"
#include "sim/collision.h"
#include "sim/physics.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/scene_fixtures.h"

namespace navbridge::testing {

struct HouseWorld {
  sim::Scene scene = houseScene();
  sim::CollisionWorld collision{scene};
  sim::PhysicsScene physics{scene};
  std::unique_ptr<bridge::NavGraph> graph =
      makeGraph("house", {{3.0, 3.0, 1.5}, {5.0, 3.0, 1.5}, {7.0, 2.5, 1.5}, {6.0, 4.8, 1.5}},
                {{0, 1}, {1, 2}, {1, 3}, {2, 3}});

  /// The world with a cylinder body of `radius` and `height` (step 0.1 m, camera at 1.25 m or
  /// the body's top).
  bridge::EmbodiedWorld world(double radius = 0.1, double height = 1.5) const {
    bridge::EmbodiedWorld w;
    w.name = "house";
    w.graph = graph.get();
    w.collision = &collision;
    w.physics = &physics;
    w.body.name = "test";
    w.body.radius_m = radius;
    w.body.height_m = height;
    w.body.max_step_height_m = 0.1;
    w.body.camera_height_m = std::min(1.25, height);
    return w;
  }
};

}  // namespace navbridge::testing
