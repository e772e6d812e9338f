// End-to-end tests of `navbridge features`: both layouts of the bundled house0001, rows equal to
// the built-in observer's, byte-identical TSV for any thread count, and the refusals.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "bridge/episode/observations.h"
#include "bridge/features/feature_file.h"
#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/render/render.h"
#include "tests/common/run_command.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge {
namespace {

namespace fs = std::filesystem;
using navbridge::testing::runCommand;
using navbridge::testing::shellQuote;
using ::testing::HasSubstr;

const std::string kWorld = navbridge::testing::sourceDir() + "/worlds/house0001";

std::string nb() { return "env -u DISPLAY " + navbridge::testing::navbridgeCommand(); }

std::string fileBytes(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

class FeaturesCli : public navbridge::testing::TempDirTest {
 protected:
  std::string config() {
    const std::string p = path("small.yaml");
    if (!fs::exists(p)) std::ofstream(p) << "width: 32\nheight: 24\nvfov_deg: 60\n";
    return p;
  }
  testing::CommandResult features(const std::string& args) {
    return runCommand(nb() + " features --world " + shellQuote(kWorld) + " --render-config " +
                      shellQuote(config()) + " --quiet " + args);
  }
};

TEST_F(FeaturesCli, TsvHasEveryNodeAndIsTheSameBytesForAnyThreadCount) {
  const auto a = features("--format tsv --out " + shellQuote(path("a.tsv")));
  ASSERT_EQ(a.status, 0) << a.output;
  EXPECT_THAT(a.output, HasSubstr("36 x 128 builtin features at the node camera (32x24, 60 deg)"));
  const auto b = features("--format tsv --threads 2 --out " + shellQuote(path("b.tsv")));
  ASSERT_EQ(b.status, 0) << b.output;
  EXPECT_EQ(fileBytes(path("a.tsv")), fileBytes(path("b.tsv")));
  // Replacing its own earlier output is allowed, and gives the same bytes again.
  const auto again = features("--format tsv --out " + shellQuote(path("a.tsv")));
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(fileBytes(path("a.tsv")), fileBytes(path("b.tsv")));

  const bridge::World world = bridge::loadWorld(kWorld);
  const bridge::FeatureFile f = bridge::readFeaturesTsv(path("a.tsv"));
  ASSERT_EQ(f.nodes.size(), static_cast<std::size_t>(world.graph->size()));
  EXPECT_EQ(f.info.image_w, 32);
  EXPECT_EQ(f.info.image_h, 24);
  EXPECT_EQ(f.info.size, bridge::kBuiltinFeatureSize);
  // Each line's base64 is 36 x 128 float32, and the row of view k is what the built-in agents'
  // observer encodes for view k at the node's graph camera.
  bridge::ObservationConfig oc;
  oc.render = sim::loadRenderConfig(config());
  oc.features = "builtin";
  bridge::ViewObserver observer(*world.scene, oc);
  for (int i = 0; i < world.graph->size(); ++i) {
    const bridge::NodeFeatures& n = f.nodes[static_cast<std::size_t>(i)];
    EXPECT_EQ(n.scan, "house0001");
    EXPECT_EQ(n.viewpoint, world.graph->viewpointId(i));
    ASSERT_EQ(n.values.size(), 36u * 128u);
    if (i % 10 != 3) continue;
    agent::Observation obs;
    observer.observe(world.graph->position(i), obs);
    for (int k = 0; k < 36; ++k) {
      const std::vector<float> row(n.values.begin() + 128 * k, n.values.begin() + 128 * (k + 1));
      ASSERT_EQ(row, obs.views[static_cast<std::size_t>(k)].feature) << i << " view " << k;
    }
  }
}

TEST_F(FeaturesCli, Hdf5HoldsTheTsvsValues) {
  if (!bridge::hdf5Supported()) GTEST_SKIP() << "built without HDF5 (libhdf5-dev)";
  const auto t = features("--extractor semantic --format tsv --out " + shellQuote(path("f.tsv")));
  ASSERT_EQ(t.status, 0) << t.output;
  const auto h = features("--extractor semantic --format hdf5 --out " + shellQuote(path("f.h5")));
  ASSERT_EQ(h.status, 0) << h.output;
  const bridge::FeatureFile tsv = bridge::readFeaturesTsv(path("f.tsv"));
  const bridge::FeatureFile h5 = bridge::readFeaturesHdf5(path("f.h5"));
  EXPECT_EQ(h5.info.extractor, "semantic");
  EXPECT_EQ(h5.info.at, "node");
  ASSERT_EQ(h5.nodes.size(), tsv.nodes.size());
  std::map<std::string, std::vector<float>> by_key;
  for (const auto& n : tsv.nodes) by_key[n.scan + "_" + n.viewpoint] = n.values;
  for (const auto& n : h5.nodes) {
    EXPECT_EQ(n.values, by_key.at(n.scan + "_" + n.viewpoint)) << n.viewpoint;
  }
}

TEST_F(FeaturesCli, AtBodyUsesTheRobotsCameraHeight) {
  const std::string robot = navbridge::testing::sourceDir() + "/configs/robots/locobot.yaml";
  const auto r = features("--at body --robot " + shellQuote(robot) + " --format tsv --out " +
                          shellQuote(path("body.tsv")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("at the body camera"));
  const bridge::World world = bridge::loadWorld(kWorld);
  bridge::ObservationConfig oc;
  oc.render = sim::loadRenderConfig(config());
  bridge::ViewObserver observer(*world.scene, oc);
  agent::Observation obs;
  const double h = sim::loadBodySpec(robot).camera_height_m;
  observer.observe(world.graph->floorPoint(0) + Eigen::Vector3d(0, 0, h), obs);
  const bridge::FeatureFile f = bridge::readFeaturesTsv(path("body.tsv"));
  EXPECT_EQ(std::vector<float>(f.nodes[0].values.begin(), f.nodes[0].values.begin() + 128),
            obs.views[0].feature);
}

TEST_F(FeaturesCli, BadInputIsRefusedWithExitTwoAndForeignFilesAreKept) {
  const std::string notes = path("notes.tsv");
  std::ofstream(notes) << "my notes\n";
  auto r = features("--format tsv --out " + shellQuote(notes));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(notes + ": --out: exists and is not a tsv feature file"));
  EXPECT_EQ(fileBytes(notes), "my notes\n");

  ASSERT_EQ(features("--format tsv --out " + shellQuote(path("own.tsv"))).status, 0);
  r = features("--format hdf5 --out " + shellQuote(path("own.tsv")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("is not a hdf5 feature file"));

  r = features("--format tsv --extractor sift --out " + shellQuote(path("x.tsv")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--extractor: expected builtin, semantic or onnx:PATH"));
  r = features("--format tsv --at body --out " + shellQuote(path("x.tsv")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--at: body needs --robot"));
  r = features("--format parquet --out " + shellQuote(path("x.tsv")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--format: expected tsv or hdf5, got 'parquet'"));
  r = runCommand(nb() + " features --world " + shellQuote(kWorld) + " --world " +
                 shellQuote(kWorld) + " --format tsv --out " + shellQuote(path("x.tsv")));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("are both scan house0001"));
  EXPECT_FALSE(fs::exists(path("x.tsv")));
}

}  // namespace
}  // namespace navbridge
