#include "bridge/graph/graph_sim.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "tests/common/graph_fixtures.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

using navbridge::testing::makeGraph;
using navbridge::testing::makeGrid4x3;
using navbridge::testing::vpId;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// ---------------------------------------------------------------------------------------------
// Fixtures and helpers

// Node 0 at the origin looking along +y (heading 0). Around it, at 1.5 m camera height:
//   1: 2 m straight ahead, 1 m higher (rel_elevation atan(1/2) = 26.57 deg);
//   2: 2 m straight behind;
//   3: (1, 3): 18.43 deg to the right;
//   4: (-0.5, 3): 9.46 deg to the left;
//   5: (2, 0): 90 deg to the right (+x).
// Node 6 is excluded; node 7 is isolated.
std::unique_ptr<NavGraph> makeStar(const std::string& scan = "star") {
  return makeGraph(scan,
                   {{0, 0, 1.5},
                    {0, 2, 2.5},
                    {0, -2, 1.5},
                    {1, 3, 1.5},
                    {-0.5, 3, 1.5},
                    {2, 0, 1.5},
                    {5, 5, 1.5},
                    {9, 9, 1.5}},
                   {{0, 1}, {0, 2}, {0, 3}, {0, 4}, {0, 5}, {0, 6}, {1, 3}, {2, 5}}, {6});
}

// Neighbours of node 0 at horizontal angles (degrees, clockwise from +y) `angles_deg`, 3 m away.
std::unique_ptr<NavGraph> makeFan(const std::string& scan, const std::vector<double>& angles_deg) {
  std::vector<Eigen::Vector3d> p{{0, 0, 1.5}};
  std::vector<std::pair<int, int>> e;
  for (double a : angles_deg) {
    p.emplace_back(3.0 * std::sin(degToRad(a)), 3.0 * std::cos(degToRad(a)), 1.5);
    e.emplace_back(0, static_cast<int>(p.size()) - 1);
  }
  return makeGraph(scan, p, e);
}

// A seeded random graph: n nodes in a 20 m box over two floors, edges between nodes closer than
// 4 m (kept with probability 0.7), and every 7th node excluded.
std::unique_ptr<NavGraph> makeRandomGraph(const std::string& scan, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> xy(0.0, 20.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(xy(rng), xy(rng), u(rng) < 0.5 ? 1.5 : 4.5);
  std::vector<std::pair<int, int>> e;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if ((p[i] - p[j]).norm() < 4.0 && u(rng) < 0.7) e.emplace_back(i, j);
    }
  }
  std::vector<int> excluded;
  for (int i = 3; i < n; i += 7) excluded.push_back(i);
  return makeGraph(scan, p, e, excluded);
}

NavGraphSet setOf(std::vector<std::unique_ptr<NavGraph>> graphs) {
  NavGraphSet set;
  for (auto& g : graphs) set.add(std::move(g));
  return set;
}

NavGraphSet oneGraph(std::unique_ptr<NavGraph> g) {
  std::vector<std::unique_ptr<NavGraph>> v;
  v.push_back(std::move(g));
  return setOf(std::move(v));
}

const NavGraphSet& realGraphs() {
  static const NavGraphSet set = NavGraphSet::load(navbridge::testing::mp3dConnectivityDir());
  return set;
}

std::vector<int> ixs(const SimState& s) {
  std::vector<int> out;
  for (const ViewPoint& v : s.navigableLocations) out.push_back(v.ix);
  return out;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

// Angular difference in degrees, for comparing headings where 0 and 360 are the same.
double headingErrorDeg(double actual_rad, double expected_deg) {
  return std::abs(radToDeg(wrapPi(actual_rad - degToRad(expected_deg))));
}

double key(const ViewPoint& v) {
  return std::sqrt(v.rel_heading * v.rel_heading + v.rel_elevation * v.rel_elevation);
}

// Checks every invariant of a state (spec §2.3-2.6) and returns the largest deviation of the
// §2.4 consistency rule seen, in metres.
double checkState(const NavGraph& g, const SimState& s, const GraphSimConfig& cfg) {
  double worst = 0.0;
  const std::string where = g.scanId() + " " + s.location.viewpointId() + " heading " +
                            std::to_string(s.heading) + " elevation " + std::to_string(s.elevation);
  SCOPED_TRACE(where);
  EXPECT_EQ(s.scanId, g.scanId());
  const int c = s.location.ix;
  EXPECT_TRUE(g.included(c));
  EXPECT_EQ(s.location.viewpointId(), g.viewpointId(c));
  EXPECT_EQ(s.location.x, static_cast<double>(g.positionF(c).x()));
  EXPECT_EQ(s.location.y, static_cast<double>(g.positionF(c).y()));
  EXPECT_EQ(s.location.z, static_cast<double>(g.positionF(c).z()));
  EXPECT_EQ(s.location.rel_heading, 0.0);
  EXPECT_EQ(s.location.rel_elevation, 0.0);
  EXPECT_EQ(s.location.rel_distance, 0.0);
  EXPECT_GE(s.heading, 0.0);
  EXPECT_LT(s.heading, kTwoPi);
  if (cfg.discretized_views) {
    const double steps = s.heading / degToRad(30.0);
    EXPECT_NEAR(steps, std::round(steps), 1e-9);
    const int level = s.elevation < -0.1 ? 0 : s.elevation > 0.1 ? 2 : 1;
    EXPECT_NEAR(s.elevation, degToRad(30.0) * (level - 1), 1e-12);
    EXPECT_EQ(s.viewIndex, 12 * level + static_cast<int>(std::lround(steps)) % 12);
  } else {
    EXPECT_GE(s.elevation, cfg.min_elevation_rad);
    EXPECT_LE(s.elevation, cfg.max_elevation_rad);
    EXPECT_EQ(s.viewIndex, 0);
  }

  const auto& nav = s.navigableLocations;
  if (nav.empty()) {
    ADD_FAILURE() << "empty navigableLocations";
    return worst;
  }
  EXPECT_EQ(nav[0].ix, c);
  EXPECT_EQ(nav[0].rel_heading, 0.0);
  EXPECT_EQ(nav[0].rel_elevation, 0.0);
  EXPECT_EQ(nav[0].rel_distance, 0.0);
  const double half_hfov = cfg.vfov_rad * cfg.camera_width_px / cfg.camera_height_px / 2.0;
  std::set<int> seen;
  for (std::size_t k = 1; k < nav.size(); ++k) {
    const ViewPoint& v = nav[k];
    EXPECT_TRUE(g.adjacent(c, v.ix)) << v.ix;
    EXPECT_TRUE(seen.insert(v.ix).second) << "duplicate " << v.ix;
    EXPECT_EQ(v.viewpointId(), g.viewpointId(v.ix));
    EXPECT_TRUE(std::isfinite(v.rel_heading) && std::isfinite(v.rel_elevation) &&
                std::isfinite(v.rel_distance));
    // MatterSim's float atan2: a float32 value, in [-pi, pi] rounded to float (float(pi) is
    // 8.7e-8 above pi).
    EXPECT_EQ(static_cast<double>(static_cast<float>(v.rel_heading)), v.rel_heading);
    EXPECT_LE(std::abs(v.rel_heading), static_cast<double>(static_cast<float>(kPi)));
    EXPECT_LE(key(nav[k - 1]), key(v)) << "not sorted at " << k;
    if (cfg.restricted_navigation) {
      EXPECT_LE(std::abs(v.rel_heading), half_hfov + 1e-5);
    }
    // §2.4: target = current + d (sin h cos e, cos h cos e, sin e).
    const double h = s.heading + v.rel_heading;
    const double e = s.elevation + v.rel_elevation;
    const Eigen::Vector3d predicted =
        Eigen::Vector3d(s.location.x, s.location.y, s.location.z) +
        v.rel_distance *
            Eigen::Vector3d(std::sin(h) * std::cos(e), std::cos(h) * std::cos(e), std::sin(e));
    const double dev = (predicted - Eigen::Vector3d(v.x, v.y, v.z)).norm();
    EXPECT_LT(dev, 1e-5 + 1e-6 * v.rel_distance) << "candidate " << v.ix;
    worst = std::max(worst, dev);
    EXPECT_NEAR(v.rel_distance, (g.position(v.ix) - g.position(c)).norm(), 1e-5);
  }
  if (!cfg.restricted_navigation) {
    EXPECT_EQ(nav.size(), g.neighbours(c).size() + 1);
  }
  return worst;
}

void expectSameState(const SimState& a, const SimState& b) {
  EXPECT_EQ(a.scanId, b.scanId);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.heading, b.heading);
  EXPECT_EQ(a.elevation, b.elevation);
  EXPECT_EQ(a.viewIndex, b.viewIndex);
  EXPECT_EQ(a.location.ix, b.location.ix);
  ASSERT_EQ(a.navigableLocations.size(), b.navigableLocations.size());
  for (std::size_t k = 0; k < a.navigableLocations.size(); ++k) {
    const ViewPoint& u = a.navigableLocations[k];
    const ViewPoint& v = b.navigableLocations[k];
    EXPECT_EQ(u.viewpointId(), v.viewpointId());
    EXPECT_EQ(u.ix, v.ix);
    EXPECT_EQ(u.x, v.x);
    EXPECT_EQ(u.y, v.y);
    EXPECT_EQ(u.z, v.z);
    EXPECT_EQ(u.rel_heading, v.rel_heading);
    EXPECT_EQ(u.rel_elevation, v.rel_elevation);
    EXPECT_EQ(u.rel_distance, v.rel_distance);
  }
}

// The nine (heading, elevation) deltas of MatterSim's "Discrete Motion" / "Continuous Motion"
// unit tests, in degrees (spec §2.5).
const std::vector<std::pair<double, double>> kMotionDeltasDeg = {
    {-20, 0},  {-360, -36}, {371, -30},  {89, -10},  {90, 0},
    {-90, 90}, {-180, 5},   {-180, -10}, {-180, -40}};

// ---------------------------------------------------------------------------------------------
// Heading / elevation update (§2.5)

TEST(GraphSim, DiscreteMotionWorkedSequence) {
  const auto graphs = oneGraph(makeStar());
  GraphSimConfig cfg;
  cfg.discretized_views = true;
  GraphSim sim(graphs, cfg);
  sim.newEpisode({"star"}, {vpId(0)}, {degToRad(10)}, {degToRad(10)});
  const std::vector<double> headings = {0, 330, 300, 330, 0, 30, 0, 330, 300, 270};
  const std::vector<double> elevations = {0, 0, -30, -30, -30, -30, 0, 30, 0, -30};
  const std::vector<int> views = {12, 23, 10, 11, 0, 1, 12, 35, 22, 9};
  const SimState& s = sim.getState()[0];
  for (std::size_t t = 0; t < headings.size(); ++t) {
    SCOPED_TRACE("state " + std::to_string(t));
    if (t > 0) {
      const auto [dh, de] = kMotionDeltasDeg[t - 1];
      sim.makeAction({0}, {degToRad(dh)}, {degToRad(de)});
    }
    EXPECT_LT(headingErrorDeg(s.heading, headings[t]), 1e-9);
    EXPECT_NEAR(radToDeg(s.elevation), elevations[t], 1e-9);
    EXPECT_EQ(s.viewIndex, views[t]);
    EXPECT_EQ(s.step, static_cast<int>(t));
  }
}

// The free function behind GraphSim's candidates, as the embodied MatterSim calls it: from the
// node's own camera it gives GraphSim's list; candidate_of names each entry's neighbour; from
// another camera the angles are measured from there.
TEST(PopulateNavigable, FromTheNodesCameraIsGraphSimsListAndNamesEachNeighbour) {
  const auto graphs = oneGraph(makeStar());
  const NavGraph& g = graphs.scan("star");
  GraphSimConfig cfg;
  GraphSim sim(graphs, cfg);
  sim.newEpisode({"star"}, {vpId(0)}, {degToRad(10)}, {0.0});
  const SimState& teleport = sim.getState()[0];
  SimState state = teleport;
  std::vector<double> keys;
  std::vector<int> candidate_of;
  populateNavigable(cfg, g, g.positionF(0), state, keys, &candidate_of);
  ASSERT_EQ(state.navigableLocations.size(), teleport.navigableLocations.size());
  ASSERT_EQ(candidate_of.size(), state.navigableLocations.size());
  EXPECT_EQ(candidate_of[0], -1);
  for (std::size_t k = 0; k < state.navigableLocations.size(); ++k) {
    const ViewPoint& a = state.navigableLocations[k];
    const ViewPoint& b = teleport.navigableLocations[k];
    EXPECT_EQ(a.ix, b.ix);
    EXPECT_EQ(a.rel_heading, b.rel_heading);
    EXPECT_EQ(a.rel_elevation, b.rel_elevation);
    EXPECT_EQ(a.rel_distance, b.rel_distance);
    if (k > 0) {
      EXPECT_EQ(g.neighbours(0)[static_cast<std::size_t>(candidate_of[k])], a.ix);
    }
  }
  // A camera 1 m lower sees node 5 (level, 2 m to the right) 26.57 degrees up.
  populateNavigable(cfg, g, g.positionF(0) - Eigen::Vector3f(0, 0, 1), state, keys, &candidate_of);
  for (const ViewPoint& v : state.navigableLocations) {
    if (v.ix == 5) {
      EXPECT_NEAR(radToDeg(v.rel_elevation), 26.565, 1e-3);
    }
  }
}

TEST(SetViewAngles, WrapsSnapsAndClampsAsMatterSim) {
  GraphSimConfig cfg;
  SimState s;
  setViewAngles(cfg, s, -kPi / 2.0, 2.0);
  EXPECT_NEAR(s.heading, 1.5 * kPi, 1e-12);
  EXPECT_EQ(s.elevation, cfg.max_elevation_rad);
  cfg.discretized_views = true;
  setViewAngles(cfg, s, degToRad(44.0), degToRad(20.0));
  EXPECT_NEAR(radToDeg(s.heading), 30.0, 1e-9);
  EXPECT_NEAR(radToDeg(s.elevation), 30.0, 1e-9);
  EXPECT_EQ(s.viewIndex, 25);
}

TEST(GraphSim, ContinuousMotionWorkedSequence) {
  const auto graphs = oneGraph(makeStar());
  GraphSim sim(graphs);
  ASSERT_TRUE(sim.setElevationLimits(degToRad(-40), degToRad(50)));
  sim.newEpisode({"star"}, {vpId(0)}, {degToRad(10)}, {degToRad(10)});
  const std::vector<double> headings = {10, 350, 350, 1, 90, 180, 90, 270, 90, 270};
  const std::vector<double> elevations = {10, 10, -26, -40, -40, -40, 50, 50, 40, 0};
  const SimState& s = sim.getState()[0];
  for (std::size_t t = 0; t < headings.size(); ++t) {
    SCOPED_TRACE("state " + std::to_string(t));
    if (t > 0) {
      const auto [dh, de] = kMotionDeltasDeg[t - 1];
      sim.makeAction({0}, {degToRad(dh)}, {degToRad(de)});
    }
    EXPECT_LT(headingErrorDeg(s.heading, headings[t]), 1e-9);
    EXPECT_NEAR(radToDeg(s.elevation), elevations[t], 1e-9);
    EXPECT_EQ(s.viewIndex, 0);
    EXPECT_GE(s.heading, 0.0);
    EXPECT_LT(s.heading, kTwoPi);
  }
}

TEST(GraphSim, DiscretizedElevationSaturatesAndIgnoresLimits) {
  const auto graphs = oneGraph(makeStar());
  GraphSimConfig cfg;
  cfg.discretized_views = true;
  ASSERT_TRUE(cfg.setElevationLimits(-0.1, 0.1));
  GraphSim sim(graphs, cfg);
  sim.newEpisode({"star"}, {vpId(0)}, {0.0}, {0.0});
  sim.makeAction({0}, {0.0}, {1e-9});  // a tiny delta still counts as +30 degrees
  EXPECT_NEAR(sim.getState()[0].elevation, degToRad(30), 1e-12);
  sim.makeAction({0}, {0.0}, {2.0});
  EXPECT_NEAR(sim.getState()[0].elevation, degToRad(30), 1e-12);
  EXPECT_EQ(sim.getState()[0].viewIndex, 24);
  sim.makeAction({0}, {-5.0}, {0.0});  // heading -30 degrees
  EXPECT_LT(headingErrorDeg(sim.getState()[0].heading, 330), 1e-9);
  EXPECT_EQ(sim.getState()[0].viewIndex, 35);
}

TEST(GraphSim, DiscretizedHeadingRoundsAndWrapsToStepZero) {
  const auto graphs = oneGraph(makeStar());
  GraphSimConfig cfg;
  cfg.discretized_views = true;
  GraphSim sim(graphs, cfg);
  const SimState& s = sim.getState()[0];
  // (heading deg, elevation deg) -> (snapped heading deg, viewIndex). Headings of 345 deg and more
  // round to step 12, which is step 0; 15.000001 rounds up.
  const std::vector<std::tuple<double, double, double, int>> cases = {
      {350, 0, 0, 12},    {-5, 0, 0, 12},     {346, -20, 0, 0},     {15.000001, 20, 30, 25},
      {44, 14.9, 30, 13}, {725, -15.1, 0, 0}, {190, 15.1, 180, 30}, {-190, 0, 180, 18}};
  for (const auto& [h, e, want_h, want_view] : cases) {
    sim.newEpisode({"star"}, {vpId(0)}, {degToRad(h)}, {degToRad(e)});
    EXPECT_LT(headingErrorDeg(s.heading, want_h), 1e-9) << h;
    EXPECT_LT(s.heading, kTwoPi) << h;
    EXPECT_EQ(s.viewIndex, want_view) << h << " " << e;
  }
}

// The panoramic sweep of HAMT's make_candidate (§2.8), with the defaults and the R2R camera.
TEST(GraphSim, ThirtySixViewSweep) {
  const auto graphs = oneGraph(makeStar());
  for (const bool r2r : {false, true}) {
    SCOPED_TRACE(r2r ? "R2R camera" : "default camera");
    GraphSimConfig cfg;
    cfg.discretized_views = true;
    if (r2r) {
      cfg.camera_width_px = 640;
      cfg.camera_height_px = 480;
      cfg.vfov_rad = degToRad(60);
    }
    GraphSim sim(graphs, cfg);
    sim.newEpisode({"star"}, {vpId(0)}, {0.0}, {degToRad(-30)});
    const SimState& s = sim.getState()[0];
    EXPECT_EQ(s.viewIndex, 0);
    for (int ix = 1; ix < 36; ++ix) {
      if (ix % 12 == 0) {
        sim.makeAction({0}, {1.0}, {1.0});
      } else {
        sim.makeAction({0}, {1.0}, {0.0});
      }
      ASSERT_EQ(s.viewIndex, ix);
      EXPECT_LT(headingErrorDeg(s.heading, 30.0 * (ix % 12)), 1e-9);
      EXPECT_NEAR(radToDeg(s.elevation), 30.0 * (ix / 12 - 1), 1e-9);
      EXPECT_EQ(s.location.ix, 0);
      checkState(*graphs.find("star"), s, cfg);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// navigableLocations (§2.6)

TEST(GraphSim, NavigableLocationsRestrictedOrderAndSigns) {
  const auto graphs = oneGraph(makeStar());
  GraphSim sim(graphs);
  sim.newEpisode({"star"}, {vpId(0)}, {0.0}, {0.0});
  const SimState& s = sim.getState()[0];
  // Behind (2) and 90 degrees right (5) are outside the 61-degree horizontal FOV. In front:
  // 4 (9.46 deg left), 3 (18.4 deg right), 1 (straight ahead but 26.6 deg up).
  EXPECT_THAT(ixs(s), ElementsAre(0, 4, 3, 1));
  const auto& nav = s.navigableLocations;
  EXPECT_EQ(nav[0].viewpointId(), vpId(0));
  EXPECT_NEAR(nav[1].rel_heading, -std::atan(0.5 / 3.0), 1e-6);
  EXPECT_NEAR(nav[2].rel_heading, std::atan(1.0 / 3.0), 1e-6);  // right is positive
  EXPECT_NEAR(nav[3].rel_heading, 0.0, 1e-6);
  EXPECT_NEAR(nav[3].rel_elevation, std::atan(0.5), 1e-6);
  EXPECT_NEAR(nav[3].rel_distance, std::sqrt(5.0), 1e-6);
  EXPECT_NEAR(nav[2].rel_distance, std::sqrt(10.0), 1e-6);
  EXPECT_EQ(nav[3].x, 0.0);
  EXPECT_EQ(nav[3].y, 2.0);
  EXPECT_EQ(nav[3].z, 2.5);
  checkState(*graphs.find("star"), s, sim.config());

  // Looking up at node 1 makes it the closest to the image centre: the elevation term counts.
  sim.newEpisode({"star"}, {vpId(0)}, {0.0}, {std::atan(0.5)});
  EXPECT_THAT(ixs(s), ElementsAre(0, 1, 4, 3));
  EXPECT_NEAR(s.navigableLocations[1].rel_elevation, 0.0, 1e-6);
  EXPECT_NEAR(s.navigableLocations[2].rel_elevation, -std::atan(0.5), 1e-6);

  // Turned towards +x, only node 5 is in view, straight ahead.
  sim.newEpisode({"star"}, {vpId(0)}, {kPi / 2}, {0.0});
  EXPECT_THAT(ixs(s), ElementsAre(0, 5));
  EXPECT_NEAR(s.navigableLocations[1].rel_heading, 0.0, 1e-6);
}

TEST(GraphSim, UnrestrictedNavigationOffersEveryNeighbour) {
  const auto graphs = oneGraph(makeStar());
  GraphSimConfig cfg;
  cfg.restricted_navigation = false;
  GraphSim sim(graphs, cfg);
  sim.newEpisode({"star"}, {vpId(0)}, {0.0}, {0.0});
  const SimState& s = sim.getState()[0];
  // The excluded node 6 is never offered; behind (2) comes last with |rel_heading| = pi.
  EXPECT_THAT(ixs(s), ElementsAre(0, 4, 3, 1, 5, 2));
  EXPECT_NEAR(s.navigableLocations[4].rel_heading, kPi / 2, 1e-6);  // +x is to the right
  EXPECT_NEAR(std::abs(s.navigableLocations[5].rel_heading), kPi, 1e-6);
  checkState(*graphs.find("star"), s, cfg);
  // An isolated node offers only itself.
  sim.newEpisode({"star"}, {vpId(7)}, {0.0}, {0.0});
  EXPECT_THAT(ixs(s), ElementsAre(7));
}

TEST(GraphSim, FieldOfViewThresholdUsesVfovTimesAspect) {
  // Default camera: half angle 0.8 * 320 / 240 / 2 = 0.5333 rad = 30.56 deg.
  // R2R camera (640x480, 60 deg): half angle 40 deg.
  const auto graphs = oneGraph(makeFan("fan", {30.0, -30.3, 31.0, -35.0, 39.5, -40.5}));
  GraphSim sim(graphs);
  sim.newEpisode({"fan"}, {vpId(0)}, {0.0}, {0.0});
  EXPECT_THAT(ixs(sim.getState()[0]), ElementsAre(0, 1, 2));
  GraphSimConfig r2r;
  r2r.camera_width_px = 640;
  r2r.camera_height_px = 480;
  r2r.vfov_rad = degToRad(60);
  r2r.discretized_views = true;
  GraphSim sim2(graphs, r2r);
  sim2.newEpisode({"fan"}, {vpId(0)}, {0.0}, {0.0});
  EXPECT_THAT(ixs(sim2.getState()[0]), ElementsAre(0, 1, 2, 3, 4, 5));
  // The camera settings apply from the next call, as in MatterSim.
  sim.setCameraResolution(640, 480);
  sim.setCameraVFOV(degToRad(60));
  sim.makeAction({0}, {0.0}, {0.0});
  EXPECT_THAT(ixs(sim.getState()[0]), ElementsAre(0, 1, 2, 3, 4, 5));
}

TEST(GraphSim, TiesKeepConnectivityFileOrder) {
  // Node 2 is straight ahead; 1 and 3 are mirror images at +-20 deg and 4 sits exactly where 1
  // is, so 1, 3 and 4 have bitwise equal keys. Ties keep the connectivity-file order (which is
  // also what libstdc++'s std::sort, an insertion sort at this size, does for MatterSim).
  const auto graphs = oneGraph(makeFan("tie", {20.0, 0.0, -20.0, 20.0}));
  GraphSim sim(graphs);
  sim.newEpisode({"tie"}, {vpId(0)}, {0.0}, {0.0});
  const SimState& s = sim.getState()[0];
  EXPECT_THAT(ixs(s), ElementsAre(0, 2, 1, 3, 4));
  EXPECT_EQ(key(s.navigableLocations[2]), key(s.navigableLocations[3]));
  EXPECT_EQ(key(s.navigableLocations[2]), key(s.navigableLocations[4]));
  EXPECT_GT(s.navigableLocations[2].rel_heading, 0.0);
  EXPECT_LT(s.navigableLocations[3].rel_heading, 0.0);
}

TEST(GraphSim, MoveKeepsHeadingAndCountsSteps) {
  const auto graphs = oneGraph(makeStar());
  GraphSim sim(graphs);
  sim.newEpisode({"star"}, {vpId(0)}, {0.0}, {0.0});
  const SimState& s = sim.getState()[0];
  ASSERT_THAT(ixs(s), ElementsAre(0, 4, 3, 1));
  sim.makeAction({0}, {0.0}, {0.0});  // stay
  EXPECT_EQ(s.location.ix, 0);
  EXPECT_EQ(s.step, 1);
  sim.makeAction({2}, {0.0}, {0.0});  // to node 3
  EXPECT_EQ(s.location.ix, 3);
  EXPECT_EQ(s.location.viewpointId(), vpId(3));
  EXPECT_EQ(s.location.rel_heading, 0.0);
  EXPECT_EQ(s.location.rel_elevation, 0.0);
  EXPECT_EQ(s.location.rel_distance, 0.0);
  EXPECT_EQ(s.step, 2);
  EXPECT_EQ(s.heading, 0.0);
  EXPECT_EQ(s.location.x, 1.0);
  EXPECT_EQ(s.location.y, 3.0);
  // From node 3 looking along +y, its neighbours 0 and 1 are behind.
  EXPECT_THAT(ixs(s), ElementsAre(3));
  // Move and turn in one action: the turn applies after the move.
  // Turning round (heading pi, facing -y): node 0 is 18.4 deg to the right (towards -x); node 1
  // is 45 deg off, outside the field of view.
  sim.makeAction({0}, {kPi}, {0.0});
  EXPECT_THAT(ixs(s), ElementsAre(3, 0));
  EXPECT_NEAR(s.navigableLocations[1].rel_heading, std::atan(1.0 / 3.0), 1e-6);
  EXPECT_EQ(s.step, 3);
}

TEST(GraphSim, NearZeroAndVerticalEdgesGiveNoNaN) {
  // 1 is 0.17 mm away (as in real graphs), 2 straight above 0, 3 a tenth of a millimetre away.
  const auto graphs = oneGraph(makeGraph(
      "tiny", {{0, 0, 1.5}, {0.00017, 0, 1.5}, {0, 0, 3.0}, {0, 0.0001, 1.50005}, {0, 2, 1.5}},
      {{0, 1}, {0, 2}, {0, 3}, {0, 4}, {1, 2}, {1, 4}}));
  const NavGraph& g = *graphs.find("tiny");
  for (const bool restricted : {true, false}) {
    GraphSimConfig cfg;
    cfg.restricted_navigation = restricted;
    GraphSim sim(graphs, cfg);
    for (int start : {0, 1, 2}) {
      for (int k = 0; k < 24; ++k) {
        const double heading = degToRad(15.0 * k);
        sim.newEpisode({"tiny"}, {vpId(start)}, {heading}, {0.3});
        const SimState& s = sim.getState()[0];
        checkState(g, s, cfg);
        // Node 2 is exactly above node 0: a zero horizontal offset is never in the field of
        // view (MatterSim's NaN cosine fails its test), but is offered without restriction.
        const std::vector<int> got = ixs(s);
        const int other = start == 0 ? 2 : start == 2 ? 0 : -1;
        if (other >= 0) {
          const bool offered = std::find(got.begin(), got.end(), other) != got.end();
          EXPECT_EQ(offered, !restricted) << "start " << start << " heading " << k * 15;
        }
      }
    }
    // Facing +x, the 0.17 mm neighbour is straight ahead and reachable.
    sim.newEpisode({"tiny"}, {vpId(0)}, {kPi / 2}, {0.0});
    const SimState& s = sim.getState()[0];
    int k1 = -1;
    for (std::size_t k = 0; k < s.navigableLocations.size(); ++k) {
      if (s.navigableLocations[k].ix == 1) k1 = static_cast<int>(k);
    }
    ASSERT_GE(k1, 1);
    EXPECT_NEAR(s.navigableLocations[static_cast<std::size_t>(k1)].rel_distance, 0.00017, 1e-6);
    sim.makeAction({k1}, {0.0}, {0.0});
    EXPECT_EQ(s.location.ix, 1);
    checkState(g, s, cfg);
    if (!restricted) {
      // Straight up: rel_elevation pi/2, a finite rel_heading.
      sim.newEpisode({"tiny"}, {vpId(0)}, {0.0}, {0.0});
      bool found = false;
      for (const ViewPoint& v : sim.getState()[0].navigableLocations) {
        if (v.ix != 2) continue;
        found = true;
        EXPECT_NEAR(v.rel_elevation, kPi / 2, 1e-12);
        EXPECT_TRUE(std::isfinite(v.rel_heading));
      }
      EXPECT_TRUE(found);
    }
  }
}

TEST(GraphSim, ConsistencyRuleOnFixtures) {
  const auto graphs = oneGraph(makeRandomGraph("rand", 80, 7));
  const NavGraph& g = *graphs.find("rand");
  for (const bool restricted : {true, false}) {
    GraphSimConfig cfg;
    cfg.restricted_navigation = restricted;
    GraphSim sim(graphs, cfg);
    for (int ix = 0; ix < g.size(); ++ix) {
      if (!g.included(ix)) continue;
      for (double h : {0.0, 1.1, 2.5, 3.9, 5.6}) {
        for (double e : {-0.6, 0.0, 0.5}) {
          sim.newEpisode({"rand"}, {vpId(ix)}, {h}, {e});
          checkState(g, sim.getState()[0], cfg);
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Errors

TEST(GraphSim, ErrorMessages) {
  auto graphs = oneGraph(makeStar());
  GraphSimConfig cfg;
  cfg.batch_size = 2;
  GraphSim sim(graphs, cfg);
  const std::string v0 = vpId(0);
  EXPECT_EQ(errorOf([&] {
              sim.makeAction({0, 0}, {0, 0}, {0, 0});
            }),
            "makeAction: newEpisode must be called before makeAction");
  EXPECT_EQ(errorOf([&] {
              sim.newEpisode({"star"}, {v0, v0}, {0, 0}, {0, 0});
            }),
            "newEpisode: scanIds: expected 2 entries (one per agent, the batch size), got 1");
  EXPECT_THAT(errorOf([&] {
                sim.newEpisode({"star", "star"}, {v0, v0}, {0}, {0, 0});
              }),
              HasSubstr("newEpisode: headings: expected 2 entries"));
  EXPECT_THAT(errorOf([&] {
                sim.newEpisode({"star", "nope"}, {v0, v0}, {0, 0}, {0, 0});
              }),
              HasSubstr("newEpisode: scanIds[1]: unknown scan \"nope\""));
  EXPECT_EQ(errorOf([&] {
              sim.newEpisode({"star", "star"}, {v0, "abc"}, {0, 0}, {0, 0});
            }),
            "newEpisode: viewpointIds[1]: Could not find viewpointId: abc, is viewpoint id "
            "valid? (scan star)");
  EXPECT_EQ(errorOf([&] {
              sim.newEpisode({"star", "star"}, {vpId(6), v0}, {0, 0}, {0, 0});
            }),
            "newEpisode: viewpointIds[0]: ViewpointId: " + vpId(6) +
                ", is excluded from the connectivity graph (scan star)");
  EXPECT_EQ(errorOf([&] {
              sim.newEpisode({"star", "star"}, {v0, v0}, {0, std::nan("")}, {0, 0});
            }),
            "newEpisode: headings[1]: expected a finite angle in radians, got nan");
  EXPECT_THAT(errorOf([&] {
                sim.newEpisode({"star", "star"}, {v0, v0}, {0, 0}, {0, HUGE_VAL});
              }),
              HasSubstr("newEpisode: elevations[1]: expected a finite angle in radians, got inf"));
  EXPECT_THAT(errorOf([&] { sim.newRandomEpisode({"star"}); }),
              HasSubstr("newRandomEpisode: scanIds: expected 2 entries"));
  EXPECT_THAT(errorOf([&] {
                sim.newRandomEpisode({"star", "x"});
              }),
              HasSubstr("newRandomEpisode: scanIds[1]: unknown scan \"x\""));

  sim.newEpisode({"star", "star"}, {v0, vpId(7)}, {0, 0}, {0, 0});
  ASSERT_EQ(sim.getState()[0].navigableLocations.size(), 4u);
  ASSERT_EQ(sim.getState()[1].navigableLocations.size(), 1u);
  EXPECT_EQ(errorOf([&] {
              sim.makeAction({3, 1}, {0, 0}, {0, 0});
            }),
            "makeAction: indices[1]: Invalid action index: 1 in environment 1 of 2; it has 1 "
            "navigable locations (0 = stay)");
  EXPECT_THAT(errorOf([&] {
                sim.makeAction({-1, 0}, {0, 0}, {0, 0});
              }),
              HasSubstr("makeAction: indices[0]: Invalid action index: -1"));
  EXPECT_THAT(errorOf([&] {
                sim.makeAction({0, 0}, {0}, {0, 0});
              }),
              HasSubstr("makeAction: headingDeltas: expected 2 entries"));
  EXPECT_THAT(errorOf([&] {
                sim.makeAction({0, 0}, {0, 0}, {0, std::nan("")});
              }),
              HasSubstr("makeAction: elevationDeltas[1]: expected a finite angle"));
  // A failed call changes nothing, not even the agents before the bad one.
  EXPECT_EQ(sim.getState()[0].step, 0);
  EXPECT_EQ(sim.getState()[0].location.ix, 0);

  // The error type is InputError (a std::runtime_error).
  EXPECT_THROW(sim.makeAction({9, 0}, {0, 0}, {0, 0}), InputError);
  EXPECT_THROW(sim.makeAction({9, 0}, {0, 0}, {0, 0}), std::runtime_error);
}

TEST(GraphSim, ConfigValidation) {
  const auto graphs = oneGraph(makeStar());
  auto errorFor = [&](const std::function<void(GraphSimConfig&)>& edit) {
    GraphSimConfig cfg;
    edit(cfg);
    return errorOf([&] { GraphSim sim(graphs, cfg); });
  };
  EXPECT_EQ(errorFor([](GraphSimConfig& c) { c.batch_size = 0; }),
            "GraphSimConfig: batch_size: must be >= 1, got 0");
  EXPECT_EQ(errorFor([](GraphSimConfig& c) { c.camera_height_px = 0; }),
            "GraphSimConfig: camera_height_px: must be > 0, got 0");
  EXPECT_THAT(errorFor([](GraphSimConfig& c) { c.vfov_rad = std::nan(""); }),
              HasSubstr("GraphSimConfig: vfov_rad: must be a finite number"));
  EXPECT_THAT(errorFor([](GraphSimConfig& c) { c.max_elevation_rad = 2.0; }),
              HasSubstr("GraphSimConfig: min_elevation_rad, max_elevation_rad: expected "
                        "-pi/2 < min < 0 < max < pi/2"));
  GraphSim sim(graphs);
  EXPECT_THAT(errorOf([&] { sim.setCameraResolution(-1, 10); }),
              HasSubstr("setCameraResolution: camera_width_px: must be > 0"));
  EXPECT_THAT(errorOf([&] { sim.setCameraVFOV(0.0); }), HasSubstr("setCameraVFOV: vfov_rad"));
}

// ---------------------------------------------------------------------------------------------
// Elevation limits (§2.2)

TEST(GraphSim, ElevationLimitsSetterRules) {
  GraphSimConfig cfg;
  EXPECT_TRUE(cfg.setElevationLimits(-0.5, 0.25));
  EXPECT_EQ(cfg.min_elevation_rad, -0.5);
  EXPECT_EQ(cfg.max_elevation_rad, 0.25);
  const double h = kPi / 2;
  for (auto [lo, hi] : std::vector<std::pair<double, double>>{{0.0, 0.5},
                                                              {-0.5, 0.0},
                                                              {0.1, 0.5},
                                                              {-0.5, -0.1},
                                                              {-h, 0.5},
                                                              {-0.5, h},
                                                              {-2.0, 0.5},
                                                              {-0.5, 2.0},
                                                              {std::nan(""), 0.5},
                                                              {-0.5, std::nan("")}}) {
    EXPECT_FALSE(cfg.setElevationLimits(lo, hi)) << lo << " " << hi;
    EXPECT_EQ(cfg.min_elevation_rad, -0.5);
    EXPECT_EQ(cfg.max_elevation_rad, 0.25);
  }
  EXPECT_TRUE(cfg.setElevationLimits(-h + 1e-12, h - 1e-12));

  // On a running simulator the new limits clamp from the next call.
  const auto graphs = oneGraph(makeStar());
  GraphSim sim(graphs);
  EXPECT_EQ(sim.config().min_elevation_rad, -0.94);
  EXPECT_EQ(sim.config().max_elevation_rad, 0.94);
  sim.newEpisode({"star"}, {vpId(0)}, {0.0}, {1.5});
  EXPECT_EQ(sim.getState()[0].elevation, 0.94);
  EXPECT_FALSE(sim.setElevationLimits(-0.2, 1.6));
  EXPECT_TRUE(sim.setElevationLimits(-0.2, 0.1));
  sim.makeAction({0}, {0.0}, {0.0});
  EXPECT_EQ(sim.getState()[0].elevation, 0.1);
  sim.makeAction({0}, {0.0}, {-3.0});
  EXPECT_EQ(sim.getState()[0].elevation, -0.2);
}

// ---------------------------------------------------------------------------------------------
// newRandomEpisode (§2.3)

TEST(GraphSim, RandomEpisodeIsSeededAndSkipsExcludedNodes) {
  // Ten nodes in a row; only node 3 is included, so every draw walks (and wraps) onto it.
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 10; ++i) p.emplace_back(i, 0, 1.5);
  std::vector<std::unique_ptr<NavGraph>> v;
  v.push_back(makeGraph("one", p, {}, {0, 1, 2, 4, 5, 6, 7, 8, 9}));
  v.push_back(makeRandomGraph("rand", 60, 3));
  const auto graphs = setOf(std::move(v));
  {
    GraphSim sim(graphs);
    for (int k = 0; k < 50; ++k) {
      sim.newRandomEpisode({"one"});
      EXPECT_EQ(sim.getState()[0].location.ix, 3);
      EXPECT_EQ(sim.getState()[0].step, 0);
    }
  }
  const NavGraph& g = *graphs.find("rand");
  auto draw = [&](int seed, int calls) {
    GraphSimConfig cfg;
    cfg.seed = seed;
    cfg.batch_size = 3;
    GraphSim sim(graphs, cfg);
    std::vector<int> nodes;
    for (int k = 0; k < calls; ++k) {
      sim.newRandomEpisode({"rand", "rand", "rand"});
      for (const SimState& s : sim.getState()) {
        EXPECT_TRUE(g.included(s.location.ix));
        EXPECT_EQ(s.elevation, 0.0);
        checkState(g, s, cfg);
        nodes.push_back(s.location.ix);
      }
    }
    return nodes;
  };
  const std::vector<int> a = draw(1, 40);
  EXPECT_EQ(a, draw(1, 40));
  EXPECT_NE(a, draw(2, 40));
  EXPECT_GT(std::set<int>(a.begin(), a.end()).size(), 20u);

  // The node draws are MatterSim's: std::default_random_engine seeded once, uniform over all
  // records, excluded ones replaced by the next included.
  std::default_random_engine engine(5);
  GraphSimConfig cfg;
  cfg.seed = 5;
  GraphSim sim(graphs, cfg);
  for (int k = 0; k < 30; ++k) {
    int ix = std::uniform_int_distribution<int>(0, g.size() - 1)(engine);
    while (!g.included(ix)) ix = (ix + 1) % g.size();
    sim.newRandomEpisode({"rand"});
    EXPECT_EQ(sim.getState()[0].location.ix, ix);
  }
}

TEST(GraphSim, RandomEpisodeHeadingsRepeatOnEveryCall) {
  const auto graphs = oneGraph(makeRandomGraph("rand", 40, 11));
  GraphSimConfig cfg;
  cfg.batch_size = 4;
  GraphSim sim(graphs, cfg);
  std::default_random_engine fresh;
  std::uniform_real_distribution<double> dist(0.0, kTwoPi);
  std::vector<double> expected;
  for (int i = 0; i < 4; ++i) expected.push_back(dist(fresh));
  for (int call = 0; call < 5; ++call) {
    sim.newRandomEpisode({"rand", "rand", "rand", "rand"});
    for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(sim.getState()[i].heading, expected[i]);
  }
  // Different agents get different headings; the viewpoint sequence moves on between calls.
  EXPECT_NE(expected[0], expected[1]);
}

// ---------------------------------------------------------------------------------------------
// Batches

TEST(GraphSim, BatchOfThreeMatchesThreeSingleSimulators) {
  std::vector<std::unique_ptr<NavGraph>> v;
  v.push_back(makeGrid4x3("grid"));
  v.push_back(makeStar("star"));
  v.push_back(makeRandomGraph("rand", 50, 5));
  const auto graphs = setOf(std::move(v));
  for (const bool discretized : {false, true}) {
    GraphSimConfig cfg;
    cfg.discretized_views = discretized;
    cfg.restricted_navigation = !discretized;
    GraphSimConfig batch_cfg = cfg;
    batch_cfg.batch_size = 3;
    GraphSim batch(graphs, batch_cfg);
    std::vector<std::unique_ptr<GraphSim>> singles;
    for (int i = 0; i < 3; ++i) singles.push_back(std::make_unique<GraphSim>(graphs, cfg));
    const std::vector<std::string> scans = {"grid", "star", "rand"};
    const std::vector<std::string> starts = {vpId(5), vpId(0), vpId(1)};
    const std::vector<double> h0 = {0.3, 4.0, 2.0};
    const std::vector<double> e0 = {0.0, -0.3, 0.2};
    batch.newEpisode(scans, starts, h0, e0);
    for (std::size_t i = 0; i < 3; ++i) {
      singles[i]->newEpisode({scans[i]}, {starts[i]}, {h0[i]}, {e0[i]});
    }
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int t = 0; t < 300; ++t) {
      std::vector<int> idx(3);
      std::vector<double> dh(3);
      std::vector<double> de(3);
      for (std::size_t i = 0; i < 3; ++i) {
        const auto n = batch.getState()[i].navigableLocations.size();
        idx[i] =
            std::min(static_cast<int>(u(rng) * static_cast<double>(n)), static_cast<int>(n) - 1);
        dh[i] = (u(rng) - 0.5) * 2.0;
        de[i] = (u(rng) - 0.5) * 0.6;
      }
      batch.makeAction(idx, dh, de);
      for (std::size_t i = 0; i < 3; ++i) {
        singles[i]->makeAction({idx[i]}, {dh[i]}, {de[i]});
        SCOPED_TRACE("agent " + std::to_string(i) + " step " + std::to_string(t));
        expectSameState(batch.getState()[i], singles[i]->getState()[0]);
        checkState(*graphs.find(scans[i]), batch.getState()[i], cfg);
      }
    }
    EXPECT_EQ(batch.getState()[2].step, 300);
  }
}

TEST(GraphSim, StateReferencesStayValidAndBuffersAreReused) {
  const auto graphs = oneGraph(makeRandomGraph("rand", 60, 9));
  GraphSim sim(graphs);
  const SimState* before = &sim.getState()[0];
  EXPECT_EQ(before->location.viewpointId(), "");  // no episode yet
  sim.newRandomEpisode({"rand"});
  const ViewPoint* data = sim.getState()[0].navigableLocations.data();
  std::mt19937 rng(1);
  for (int t = 0; t < 500; ++t) {
    const auto n = static_cast<int>(sim.getState()[0].navigableLocations.size());
    sim.makeAction({static_cast<int>(rng() % static_cast<unsigned>(n))}, {0.7}, {0.0});
    // No reallocation: the candidate buffer was sized for the busiest node at newEpisode.
    EXPECT_EQ(sim.getState()[0].navigableLocations.data(), data);
  }
  EXPECT_EQ(&sim.getState()[0], before);
}

// ---------------------------------------------------------------------------------------------
// Real Matterport3D graphs

TEST(GraphSimMp3d, ConsistencyRuleOnEveryNode) {
  NAVBRIDGE_REQUIRE_MP3D();
  const NavGraphSet& graphs = realGraphs();
  ASSERT_EQ(graphs.size(), 90u);
  double worst = 0.0;
  std::size_t states = 0;
  std::size_t candidates = 0;
  for (const bool restricted : {true, false}) {
    GraphSimConfig cfg;
    cfg.restricted_navigation = restricted;
    GraphSim sim(graphs, cfg);
    for (const std::string& scan : graphs.scanIds()) {
      const NavGraph& g = graphs.scan(scan);
      for (int ix = 0; ix < g.size(); ++ix) {
        if (!g.included(ix)) continue;
        for (double h : {0.0, 1.7, 3.3, 4.9}) {
          for (double e : {-0.5, 0.0, 0.4}) {
            sim.newEpisode({scan}, {g.viewpointId(ix)}, {h}, {e});
            worst = std::max(worst, checkState(g, sim.getState()[0], cfg));
            candidates += sim.getState()[0].navigableLocations.size() - 1;
            ++states;
          }
        }
      }
    }
  }
  EXPECT_EQ(states, 2u * 10567u * 12u);
  EXPECT_GT(candidates, states);
  RecordProperty("max_consistency_deviation_m", std::to_string(worst));
  std::printf("%zu states, %zu candidates, max consistency deviation %.3g m\n", states, candidates,
              worst);
}

// The heading conventions of NavGraph (headingBetween) and GraphSim (heading + rel_heading)
// agree on the real graphs: both point at the neighbour, clockwise from +y.
TEST(GraphSimMp3d, CandidateHeadingsAgreeWithNavGraphHeadings) {
  NAVBRIDGE_REQUIRE_MP3D();
  const NavGraphSet& graphs = realGraphs();
  GraphSimConfig cfg;
  cfg.restricted_navigation = false;
  GraphSim sim(graphs, cfg);
  std::size_t checked = 0;
  for (const std::string& scan : graphs.scanIds()) {
    const NavGraph& g = graphs.scan(scan);
    for (int ix = 0; ix < g.size(); ++ix) {
      if (!g.included(ix)) continue;
      sim.newEpisode({scan}, {g.viewpointId(ix)}, {0.9}, {0.0});
      for (const ViewPoint& v : sim.getState()[0].navigableLocations) {
        if (v.ix == ix) continue;
        // GraphSim computes in float32 like MatterSim (position error ~1e-6 m), so the angular
        // tolerance grows for short edges.
        const Eigen::Vector3d d = g.position(v.ix) - g.position(ix);
        const double magnitude = g.position(v.ix).norm() + g.position(ix).norm();
        const double tol = 1e-6 + 3e-7 * magnitude / std::max(std::hypot(d.x(), d.y()), 1e-3);
        if (std::hypot(d.x(), d.y()) < 0.01) continue;
        const double h = wrapTwoPi(0.9 + v.rel_heading);
        EXPECT_NEAR(wrapPi(h - g.headingBetween(ix, v.ix)), 0.0, tol) << scan << " " << ix;
        EXPECT_NEAR(v.rel_elevation, g.elevationBetween(ix, v.ix), tol) << scan << " " << ix;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 40000u);
}

TEST(GraphSimMp3d, RandomWalksKeepInvariants) {
  NAVBRIDGE_REQUIRE_MP3D();
  const NavGraphSet& graphs = realGraphs();
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const bool discretized : {false, true}) {
    GraphSimConfig cfg;
    cfg.discretized_views = discretized;
    if (discretized) {  // the R2R setup (§2.8)
      cfg.camera_width_px = 640;
      cfg.camera_height_px = 480;
      cfg.vfov_rad = degToRad(60);
    }
    cfg.batch_size = 6;
    GraphSim sim(graphs, cfg);
    const auto& ids = graphs.scanIds();
    for (std::size_t first = 0; first < ids.size(); first += 6) {
      std::vector<std::string> scans;
      for (std::size_t i = 0; i < 6; ++i) scans.push_back(ids[(first + i) % ids.size()]);
      sim.newRandomEpisode(scans);
      for (int t = 0; t < 60; ++t) {
        std::vector<int> idx(6);
        std::vector<double> dh(6);
        std::vector<double> de(6);
        for (std::size_t i = 0; i < 6; ++i) {
          const auto n = static_cast<int>(sim.getState()[i].navigableLocations.size());
          idx[i] = std::min(static_cast<int>(u(rng) * n), n - 1);
          dh[i] = u(rng) < 0.5 ? 0.0 : (u(rng) - 0.5) * 3.0;
          de[i] = u(rng) < 0.7 ? 0.0 : (u(rng) - 0.5) * 1.0;
        }
        sim.makeAction(idx, dh, de);
        for (std::size_t i = 0; i < 6; ++i) {
          checkState(graphs.scan(scans[i]), sim.getState()[i], cfg);
        }
      }
    }
  }
}

}  // namespace
}  // namespace navbridge::bridge
