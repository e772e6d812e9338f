// End-to-end tests of `navbridge render` and `navbridge eval --render`, headless.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "sim/core/json_input.h"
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

const std::string kWorld = navbridge::testing::sourceDir() + "/worlds/house_0001";
const std::string kNode = "131fd053074d6af5b976f207f35e9b33";  // house_0001's first node

std::string nb() { return "env -u DISPLAY " + navbridge::testing::navbridgeCommand(); }

class RenderCli : public navbridge::testing::TempDirTest {
 protected:
  std::string smallConfig() {
    const std::string p = path("small.yaml");
    std::ofstream(p) << "width: 32\nheight: 24\nequirect_width: 64\n";
    return p;
  }
};

TEST_F(RenderCli, PanoramaWithDepthSemanticAndEquirect) {
  const auto r = runCommand(nb() + " render --world " + shellQuote(kWorld) + " --viewpoint " +
                            kNode + " --render-config " + shellQuote(smallConfig()) +
                            " --depth --semantic --equirect --out " + shellQuote(path("out")));
  ASSERT_EQ(r.status, 0) << r.output;
  for (int k = 0; k < 36; ++k) {
    char stem[8];
    std::snprintf(stem, sizeof(stem), "%02d", k);
    for (const char* kind : {"rgb_", "depth_", "semantic_"}) {
      EXPECT_TRUE(fs::exists(path("out/") + kind + stem + ".png")) << kind << stem;
    }
  }
  const sim::ViewImage eq = sim::readRgbPng(path("out/rgb_equirect.png"));
  EXPECT_EQ(eq.width, 64);
  EXPECT_EQ(eq.height, 32);
  EXPECT_EQ(sim::readRgbPng(path("out/rgb_13.png")).width, 32);
  const auto meta = nlohmann::json::parse(readFileText(path("out/views.json")));
  EXPECT_EQ(meta.at("views").size(), 36u);
  EXPECT_NEAR(meta.at("views")[13].at("heading_deg").get<double>(), 30.0, 1e-9);
  EXPECT_EQ(meta.at("views")[13].at("elevation_deg").get<double>(), 0.0);
  EXPECT_EQ(meta.at("method"), "cube_map");
}

TEST_F(RenderCli, OneViewAtAPosePerViewMethod) {
  const auto r = runCommand(nb() + " render --world " + shellQuote(kWorld) +
                            " --pose 3.25,2.37,0,90 --views 1 --method per_view --render-config " +
                            shellQuote(smallConfig()) + " --out " + shellQuote(path("one")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(sim::readRgbPng(path("one/rgb_view.png")).height, 24);
}

TEST_F(RenderCli, BareSceneAtAPose) {
  const auto r = runCommand(nb() + " render --scene " + shellQuote(kWorld + "/house.glb") +
                            " --pose 3.25,2.37,0,0 --views 1 --semantic --render-config " +
                            shellQuote(smallConfig()) + " --out " + shellQuote(path("bare")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(path("bare/semantic_view.png")));
  const auto e = runCommand(nb() + " render --scene " + shellQuote(kWorld + "/house.glb") +
                            " --viewpoint " + kNode + " --out " + shellQuote(path("bad")));
  EXPECT_EQ(e.status, 2);
  EXPECT_THAT(e.output, HasSubstr("--viewpoint: needs --world"));
}

TEST_F(RenderCli, InputErrorsAreClear) {
  const std::string base =
      nb() + " render --world " + shellQuote(kWorld) + " --out " + shellQuote(path("bad"));
  auto r = runCommand(base + " --viewpoint nowhere");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("connectivity.json: --viewpoint: no viewpoint nowhere in the "
                                  "graph of house_0001"));
  r = runCommand(base + " --pose 1,2,3");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--pose: expected x,y,z,heading_deg (4 numbers), got '1,2,3'"));
  r = runCommand(base + " --pose 1,2,3,4 --viewpoint " + kNode);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("give exactly one of --viewpoint and --pose"));
  r = runCommand(base + " --viewpoint " + kNode + " --views 12");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--views: expected 1 or 36, got 12"));
}

TEST_F(RenderCli, EvalWithRenderingGivesTheSameRecordsForAnOracle) {
  const std::string base = nb() + " eval --world " + shellQuote(kWorld) +
                           " --episode-set val_seen_r2r --mode teleport --max-episodes 2 --quiet";
  auto off = runCommand(base + " --out " + shellQuote(path("off")));
  ASSERT_EQ(off.status, 0) << off.output;
  auto on = runCommand(base + " --render --render-config " + shellQuote(smallConfig()) +
                       " --features builtin --out " + shellQuote(path("on")));
  ASSERT_EQ(on.status, 0) << on.output;
  EXPECT_EQ(readFileText(path("off/episodes.jsonl")), readFileText(path("on/episodes.jsonl")));
  auto bad = runCommand(base + " --render --features onnx:" + shellQuote(path("absent.onnx")) +
                        " --out " + shellQuote(path("bad")));
  EXPECT_EQ(bad.status, 2);
  EXPECT_THAT(bad.output, HasSubstr("absent.onnx: ONNX model not found"));
}

}  // namespace
}  // namespace navbridge
