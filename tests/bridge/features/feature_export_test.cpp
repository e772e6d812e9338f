// Feature export (bridge/features/feature_export.h): a node's exported rows are the features the
// built-in agents observe for that node's rendered views.

#include <gtest/gtest.h>

#include "bridge/episode/observations.h"
#include "bridge/features/feature_export.h"
#include "bridge/train/marval_train.h"
#include "bridge/world/world.h"
#include "sim/render/render.h"
#include "tests/common/input_error.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

const World& house() {
  static const World w = loadWorld(testing::sourceDir() + "/worlds/house0001");
  return w;
}

FeatureExportConfig smallConfig(const std::string& extractor) {
  FeatureExportConfig c;
  c.observation.render.width = 40;
  c.observation.render.height = 30;
  c.observation.features = extractor;
  return c;
}

TEST(FeatureExport, EveryNodeInGraphOrderWith36RowsOfTheExtractorsSize) {
  const auto nodes = exportWorldFeatures(house(), smallConfig("builtin"));
  const NavGraph& g = *house().graph;
  ASSERT_EQ(nodes.size(), static_cast<std::size_t>(g.size()));
  for (int i = 0; i < g.size(); ++i) {
    EXPECT_EQ(nodes[i].scan, "house0001");
    EXPECT_EQ(nodes[i].viewpoint, g.viewpointId(i));
    EXPECT_EQ(nodes[i].values.size(), 36u * kBuiltinFeatureSize);
  }
  // The views differ between nodes (the rows are rendered, not a constant).
  EXPECT_NE(nodes[0].values, nodes[1].values);
}

// --at node: each row is what a ViewObserver (the runner's observer) encodes at the node's
// graph camera, view k in row k.
TEST(FeatureExport, NodeRowsEqualTheObserversViewsAtTheGraphCamera) {
  const FeatureExportConfig config = smallConfig("semantic");
  const auto nodes = exportWorldFeatures(house(), config);
  const NavGraph& g = *house().graph;
  ViewObserver observer(*house().scene, config.observation);
  for (int i : {0, 7, g.size() - 1}) {
    EXPECT_EQ(featureCameraPoint(g, i, config), g.position(i));
    agent::Observation obs;
    observer.observe(g.position(i), obs);
    ASSERT_EQ(obs.views.size(), 36u);
    for (int k = 0; k < 36; ++k) {
      const std::vector<float>& f = obs.views[static_cast<std::size_t>(k)].feature;
      const std::vector<float> row(nodes[i].values.begin() + k * kBuiltinFeatureSize,
                                   nodes[i].values.begin() + (k + 1) * kBuiltinFeatureSize);
      ASSERT_EQ(row, f) << "node " << i << " view " << k;
    }
  }
}

// --at body: the rows are the views MARVAL is trained and evaluated on (marvalWorldFeatures,
// itself tested equal to the runner's teleport observations): the camera camera_height_m above
// the node's floor point.
TEST(FeatureExport, BodyRowsEqualMarvalsViewsForTheSameBody) {
  agent::marval::FeatureSettings fs;
  fs.extractor = "semantic";
  fs.width = 40;
  fs.height = 30;
  fs.camera_height_m = 0.55;
  const MarvalWorld marval = marvalWorldFeatures(house(), fs);
  FeatureExportConfig config = smallConfig("semantic");
  config.at = FeatureCamera::kBody;
  config.camera_height_m = 0.55;
  const auto nodes = exportWorldFeatures(house(), config);
  const NavGraph& g = *house().graph;
  int compared = 0;
  for (int i = 0; i < g.size(); ++i) {
    EXPECT_EQ(featureCameraPoint(g, i, config), g.floorPoint(i) + Eigen::Vector3d(0.0, 0.0, 0.55));
    if (g.neighbours(i).empty()) continue;  // MARVAL zero-fills nodes it never stands on
    EXPECT_EQ(nodes[i].values, marval.views[static_cast<std::size_t>(i)]) << "node " << i;
    ++compared;
  }
  EXPECT_GT(compared, 20);
  // And the body's camera sees other views than the graph camera's.
  const auto at_node = exportWorldFeatures(house(), smallConfig("semantic"));
  EXPECT_NE(at_node[0].values, nodes[0].values);
}

TEST(FeatureExport, ThreadsDoNotChangeTheValues) {
  FeatureExportConfig one = smallConfig("builtin");
  FeatureExportConfig two = one;
  two.threads = 2;
  std::size_t last = 0;
  const auto a = exportWorldFeatures(house(), one);
  const auto b = exportWorldFeatures(house(), two, [&](std::size_t done) { last = done; });
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(last, a.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].values, b[i].values) << i;
}

TEST(FeatureExport, BadSettingsNameTheirSource) {
  EXPECT_EQ(testing::inputErrorOf([] { parseFeatureCamera("floor", "--at"); }),
            "--at: expected node or body, got 'floor'");
  WorldLoadOptions no_mesh;
  no_mesh.load_mesh = false;
  const World bare = loadWorld(testing::sourceDir() + "/worlds/house0001", no_mesh);
  EXPECT_NE(testing::inputErrorOf([&] {
              exportWorldFeatures(bare, smallConfig("builtin"));
            }).find("feature export needs the world's mesh"),
            std::string::npos);
}

}  // namespace
}  // namespace navbridge::bridge
