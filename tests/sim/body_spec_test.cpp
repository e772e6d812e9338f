#include "sim/body_spec.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "sim/core/error.h"
#include "tests/common/test_data.h"

namespace navbridge::sim {
namespace {

using ::testing::HasSubstr;

const char* kValid = R"(name: test_bot
radius_m: 0.25
height_m: 1.2
mass_kg: 30
max_step_height_m: 0.05
max_slope_deg: 15
max_linear_velocity_m_per_s: 0.7
max_angular_velocity_deg_per_s: 90
max_linear_acceleration_m_per_s2: 0.5
max_angular_acceleration_deg_per_s2: 120
drive: holonomic
camera_height_m: 1.1
)";

// kValid with the line for `key` replaced by `line` (or removed when `line` is empty).
std::string withLine(const std::string& key, const std::string& line) {
  std::string out;
  std::string text = kValid;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    const std::string l = text.substr(start, end - start);
    if (l.rfind(key + ":", 0) == 0) {
      if (!line.empty()) out += line + "\n";
    } else {
      out += l + "\n";
    }
    start = end + 1;
  }
  return out;
}

std::string errorOf(const std::string& yaml) {
  try {
    parseBodySpec(yaml, "bot.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(BodySpec, ParsesEveryFieldInSiUnits) {
  const BodySpec s = parseBodySpec(kValid, "bot.yaml");
  EXPECT_EQ(s.name, "test_bot");
  EXPECT_DOUBLE_EQ(s.radius_m, 0.25);
  EXPECT_DOUBLE_EQ(s.height_m, 1.2);
  EXPECT_DOUBLE_EQ(s.mass_kg, 30.0);
  EXPECT_DOUBLE_EQ(s.max_step_height_m, 0.05);
  EXPECT_DOUBLE_EQ(s.max_slope_rad, degToRad(15.0));
  EXPECT_DOUBLE_EQ(s.max_linear_velocity_mps, 0.7);
  EXPECT_DOUBLE_EQ(s.max_angular_velocity_radps, degToRad(90.0));
  EXPECT_DOUBLE_EQ(s.max_linear_acceleration_mps2, 0.5);
  EXPECT_DOUBLE_EQ(s.max_angular_acceleration_radps2, degToRad(120.0));
  EXPECT_EQ(s.drive, DriveType::kHolonomic);
  EXPECT_DOUBLE_EQ(s.camera_height_m, 1.1);
  EXPECT_STREQ(driveTypeName(s.drive), "holonomic");
  EXPECT_STREQ(driveTypeName(DriveType::kDifferential), "differential");
}

TEST(BodySpec, StrictErrorsNameFileAndKey) {
  EXPECT_THAT(errorOf(withLine("radius_m", "radius_m: -0.1")),
              HasSubstr("bot.yaml: radius_m: expected a positive number of metres, got -0.1"));
  EXPECT_THAT(errorOf(withLine("radius_m", "radius_m: 0")),
              HasSubstr("bot.yaml: radius_m: expected a positive number"));
  EXPECT_THAT(errorOf(std::string(kValid) + "wheel_base_m: 0.3\n"),
              HasSubstr("bot.yaml: wheel_base_m: unknown key; expected one of name, radius_m"));
  EXPECT_THAT(errorOf(withLine("mass_kg", "")), HasSubstr("bot.yaml: mass_kg: missing field"));
  EXPECT_THAT(errorOf(withLine("drive", "")), HasSubstr("bot.yaml: drive: missing field"));
  EXPECT_THAT(errorOf(withLine("name", "")), HasSubstr("bot.yaml: name: missing field"));
  EXPECT_THAT(errorOf(std::string(kValid) + "height_m: 2.0\n"),
              HasSubstr("bot.yaml: height_m: key given more than once"));
  EXPECT_THAT(errorOf(withLine("height_m", "height_m: tall")),
              HasSubstr("bot.yaml: height_m: expected a number, got 'tall'"));
  EXPECT_THAT(errorOf(withLine("height_m", "height_m: \"1.2\"")),
              HasSubstr("bot.yaml: height_m: expected a number, got '1.2'"));
  EXPECT_THAT(errorOf(withLine("height_m", "height_m: [1, 2]")),
              HasSubstr("bot.yaml: height_m: expected a number, got a list"));
  EXPECT_THAT(errorOf(withLine("height_m", "height_m:")),
              HasSubstr("bot.yaml: height_m: expected a number, got nothing"));
  EXPECT_THAT(errorOf(withLine("mass_kg", "mass_kg: .inf")),
              HasSubstr("bot.yaml: mass_kg: expected a finite number, got .inf"));
  EXPECT_THAT(errorOf(withLine("drive", "drive: tracked")),
              HasSubstr("bot.yaml: drive: expected differential or holonomic, got 'tracked'"));
  EXPECT_THAT(errorOf(withLine("max_step_height_m", "max_step_height_m: 1.5")),
              HasSubstr("bot.yaml: max_step_height_m: expected metres in [0, height_m = 1.2)"));
  EXPECT_THAT(errorOf(withLine("max_slope_deg", "max_slope_deg: 90")),
              HasSubstr("bot.yaml: max_slope_deg: expected degrees in [0, 90), got 90"));
  EXPECT_THAT(errorOf(withLine("camera_height_m", "camera_height_m: 1.3")),
              HasSubstr("bot.yaml: camera_height_m: expected metres in (0, height_m = 1.2]"));
  EXPECT_THAT(
      errorOf(withLine("max_angular_velocity_deg_per_s", "max_angular_velocity_deg_per_s: -5")),
      HasSubstr("bot.yaml: max_angular_velocity_deg_per_s: expected a positive number, "
                "got -5"));
  EXPECT_THAT(errorOf(withLine("name", "name: ''")),
              HasSubstr("bot.yaml: name: expected a non-empty name"));
  EXPECT_THAT(errorOf("radius_m: [0.1\n"), HasSubstr("bot.yaml: line "));
  EXPECT_THAT(errorOf("radius_m: [0.1\n"), HasSubstr("malformed YAML"));
  EXPECT_THAT(errorOf("- 0.1\n- 0.2\n"),
              HasSubstr("bot.yaml: expected a mapping of body-spec keys, got a list"));
  EXPECT_THAT(errorOf(""), HasSubstr("bot.yaml: expected a mapping of body-spec keys"));
}

TEST(BodySpec, PhysicalUpperBounds) {
  EXPECT_THAT(errorOf(withLine("radius_m", "radius_m: 1e9")),
              HasSubstr("bot.yaml: radius_m: expected at most 2 metres, got 1000000000"));
  EXPECT_THAT(errorOf(withLine("height_m", "height_m: 1e9")),
              HasSubstr("bot.yaml: height_m: expected at most 3 metres, got 1000000000"));
  EXPECT_THAT(errorOf(withLine("mass_kg", "mass_kg: 1e308")),
              HasSubstr("bot.yaml: mass_kg: expected at most 2000 kilograms, got 1e+308"));
  EXPECT_THAT(errorOf(withLine("max_linear_velocity_m_per_s", "max_linear_velocity_m_per_s: 11")),
              HasSubstr("bot.yaml: max_linear_velocity_m_per_s: expected at most 10 m/s, got 11"));
  EXPECT_THAT(
      errorOf(withLine("max_angular_velocity_deg_per_s", "max_angular_velocity_deg_per_s: 1e6")),
      HasSubstr("bot.yaml: max_angular_velocity_deg_per_s: expected at most 1000 deg/s"));
  EXPECT_THAT(
      errorOf(withLine("max_linear_acceleration_m_per_s2", "max_linear_acceleration_m_per_s2: 51")),
      HasSubstr("max_linear_acceleration_m_per_s2: expected at most 50 m/s^2, got 51"));
  EXPECT_THAT(errorOf(withLine("max_angular_acceleration_deg_per_s2",
                               "max_angular_acceleration_deg_per_s2: 20000")),
              HasSubstr("max_angular_acceleration_deg_per_s2: expected at most 10000 deg/s^2"));
  // The bounds themselves are accepted.
  std::string edge = withLine("radius_m", "radius_m: 2");
  EXPECT_EQ(errorOf(edge), "");
}

TEST(BodySpec, NamesMustBeUtf8) {
  // A raw 0xFF byte in the file (yaml-cpp passes it through).
  EXPECT_THAT(errorOf(withLine("name", "name: bot\xff")),
              HasSubstr("bot.yaml: name: invalid UTF-8 in \"bot\\xFF\""));
}

TEST(BodySpec, ValidateChecksStructsBuiltInCode) {
  BodySpec s;
  EXPECT_NO_THROW(validateBodySpec(s, "code"));
  s.radius_m = -1.0;
  EXPECT_THROW(validateBodySpec(s, "code"), InputError);
}

TEST(BodySpec, MissingFileNamesIt) {
  try {
    loadBodySpec("/nonexistent/robot.yaml");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/robot.yaml"));
  }
}

TEST(BodySpec, EveryRobotConfigLoads) {
  const std::filesystem::path dir = testing::sourceDir() + "/configs/robots";
  std::map<std::string, BodySpec> specs;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    const BodySpec s = loadBodySpec(entry.path().string());
    EXPECT_EQ(s.name, entry.path().stem().string()) << entry.path();
    specs[s.name] = s;
  }
  ASSERT_EQ(specs.count("vlnce"), 1u);
  ASSERT_EQ(specs.count("rxr_habitat"), 1u);
  ASSERT_EQ(specs.count("locobot"), 1u);
  ASSERT_EQ(specs.count("fetch"), 1u);
  EXPECT_DOUBLE_EQ(specs["vlnce"].radius_m, 0.1);
  EXPECT_DOUBLE_EQ(specs["vlnce"].height_m, 1.5);
  EXPECT_DOUBLE_EQ(specs["rxr_habitat"].radius_m, 0.18);
  EXPECT_DOUBLE_EQ(specs["rxr_habitat"].height_m, 0.88);
  EXPECT_NEAR(specs["locobot"].radius_m, 0.18, 0.02);
  EXPECT_NEAR(specs["locobot"].height_m, 0.6, 0.1);
  EXPECT_LT(specs["locobot"].max_linear_velocity_mps, specs["vlnce"].max_linear_velocity_mps);
  EXPECT_NEAR(specs["fetch"].radius_m, 0.3, 0.02);
  EXPECT_NEAR(specs["fetch"].height_m, 1.1, 0.1);
}

TEST(BodySpec, LoadsAFileFromDisk) {
  const auto path = std::filesystem::temp_directory_path() / "navbridge_body_spec_test.yaml";
  {
    std::ofstream out(path);
    out << withLine("radius_m", "radius_m: -2");
  }
  try {
    loadBodySpec(path.string());
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), path.string());
    EXPECT_EQ(e.field(), "radius_m");
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace navbridge::sim
