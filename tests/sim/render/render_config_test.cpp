// Renderer settings (sim/render/render.h RenderConfig, sim/render/render_config.cpp): strict
// YAML with the file and key in every error, the range checks, and the automatic cube face size.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "sim/core/error.h"
#include "sim/render/render.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge::sim {
namespace {

using ::testing::HasSubstr;

// "source | field" of the InputError that parsing `yaml` throws, or "no error".
std::string errorOf(const std::string& yaml) {
  try {
    parseRenderConfig(yaml, "render.yaml");
  } catch (const InputError& e) {
    return e.source() + " | " + e.field();
  }
  return "no error";
}

TEST(RenderConfig, AnEmptyFileGivesTheDefaults) {
  const RenderConfig c = parseRenderConfig("", "render.yaml");
  const RenderConfig d;
  EXPECT_EQ(c.width, d.width);
  EXPECT_EQ(c.height, d.height);
  EXPECT_EQ(c.vfov_deg, d.vfov_deg);
  EXPECT_EQ(c.panorama, PanoramaMethod::kCubeMap);
  EXPECT_TRUE(c.cull_back_faces);
  EXPECT_TRUE(c.textures);
}

TEST(RenderConfig, EveryKeyIsRead) {
  const RenderConfig c = parseRenderConfig(
      "width: 320\nheight: 240\nvfov_deg: 75.5\nnear_m: 0.1\nfar_m: 40\npanorama: per_view\n"
      "cube_face_px: 128\nequirect_width: 512\ncull_back_faces: false\ntextures: false\n",
      "render.yaml");
  EXPECT_EQ(c.width, 320);
  EXPECT_EQ(c.height, 240);
  EXPECT_DOUBLE_EQ(c.vfov_deg, 75.5);
  EXPECT_DOUBLE_EQ(c.near_m, 0.1);
  EXPECT_DOUBLE_EQ(c.far_m, 40.0);
  EXPECT_EQ(c.panorama, PanoramaMethod::kPerView);
  EXPECT_STREQ(panoramaMethodName(c.panorama), "per_view");
  EXPECT_STREQ(panoramaMethodName(PanoramaMethod::kCubeMap), "cube_map");
  EXPECT_EQ(c.cube_face_px, 128);
  EXPECT_EQ(c.cubeFacePx(), 128);
  EXPECT_EQ(c.equirect_width, 512);
  EXPECT_FALSE(c.cull_back_faces);
  EXPECT_FALSE(c.textures);
}

TEST(RenderConfig, BadKeysTypesAndValuesNameTheFileAndKey) {
  EXPECT_EQ(errorOf("widht: 100\n"), "render.yaml | widht");
  EXPECT_EQ(errorOf("width: wide\n"), "render.yaml | width");
  EXPECT_EQ(errorOf("width: 100.5\n"), "render.yaml | width");
  EXPECT_EQ(errorOf("width: 4\n"), "render.yaml | width");
  EXPECT_EQ(errorOf("height: 9000\n"), "render.yaml | height");
  EXPECT_EQ(errorOf("vfov_deg: 150\n"), "render.yaml | vfov_deg");
  EXPECT_EQ(errorOf("vfov_deg: [60]\n"), "render.yaml | vfov_deg");
  EXPECT_EQ(errorOf("near_m: 0\n"), "render.yaml | near_m");
  EXPECT_EQ(errorOf("near_m: 2\nfar_m: 1\n"), "render.yaml | far_m");
  EXPECT_EQ(errorOf("panorama: sphere\n"), "render.yaml | panorama");
  EXPECT_EQ(errorOf("cube_face_px: -1\n"), "render.yaml | cube_face_px");
  EXPECT_EQ(errorOf("equirect_width: 1023\n"), "render.yaml | equirect_width");
  EXPECT_EQ(errorOf("equirect_width: 8\n"), "render.yaml | equirect_width");
  EXPECT_EQ(errorOf("textures: maybe\n"), "render.yaml | textures");
  EXPECT_EQ(errorOf("width: 64\nwidth: 64\n").substr(0, 11), "render.yaml");
  EXPECT_EQ(errorOf("[1, 2]\n").substr(0, 11), "render.yaml");
  EXPECT_EQ(errorOf("width: [\n").substr(0, 11), "render.yaml");
  try {
    parseRenderConfig("panorama: sphere\n", "render.yaml");
  } catch (const InputError& e) {
    EXPECT_THAT(e.message(), HasSubstr("cube_map or per_view"));
  }
  try {
    parseRenderConfig("colour: red\n", "render.yaml");
  } catch (const InputError& e) {
    EXPECT_THAT(e.message(), HasSubstr("width, height, vfov_deg"));
  }
}

TEST(RenderConfig, ValidationChecksAStructBuiltInCode) {
  RenderConfig c;
  EXPECT_NO_THROW(validateRenderConfig(c, "code"));
  c.far_m = c.near_m;
  try {
    validateRenderConfig(c, "code");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "code");
    EXPECT_EQ(e.field(), "far_m");
  }
}

TEST(RenderConfig, TheAutomaticCubeFaceMatchesTheViewsCentralResolution) {
  RenderConfig c;  // 224 px over 60 degrees: 224 / tan(30 deg) = 387.98 -> 388 -> 392
  EXPECT_EQ(c.cubeFacePx(), 392);
  c.vfov_deg = 90.0;  // a 90-degree view is a cube face: its own height, rounded up to 8
  c.height = 100;
  EXPECT_EQ(c.cubeFacePx(), 104);
  c.height = 105;
  EXPECT_EQ(c.cubeFacePx(), 112);
  c.cube_face_px = 50;
  EXPECT_EQ(c.cubeFacePx(), 50);
}

class RenderConfigFile : public testing::TempDirTest {};

TEST_F(RenderConfigFile, LoadNamesTheFile) {
  const RenderConfig d = loadRenderConfig(testing::sourceDir() + "/configs/render/default.yaml");
  EXPECT_GE(d.width, 8);
  try {
    loadRenderConfig(path("missing.yaml"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), path("missing.yaml"));
  }
  std::ofstream(path("bad.yaml")) << "width: 64\nheight: 2\n";
  try {
    loadRenderConfig(path("bad.yaml"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), path("bad.yaml"));
    EXPECT_EQ(e.field(), "height");
  }
}

}  // namespace
}  // namespace navbridge::sim
