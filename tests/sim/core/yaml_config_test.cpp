#include "sim/core/yaml_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "sim/core/error.h"

namespace navbridge::yaml {
namespace {

using ::testing::HasSubstr;

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

YAML::Node doc(const std::string& text) { return parseMapping(text, "s.yaml", "settings"); }

TEST(YamlConfig, ParseMappingNamesLineAndColumnAndTheExpectedKind) {
  EXPECT_EQ(doc("a: 1\n")["a"].Scalar(), "1");
  EXPECT_EQ(errorOf([] { doc("a: [1\n"); }),
            "s.yaml: line 2, column 1: malformed YAML: end of sequence flow not found");
  EXPECT_EQ(errorOf([] { doc("- 1\n"); }), "s.yaml: expected a mapping of settings, got a list");
  EXPECT_EQ(errorOf([] { doc(""); }), "s.yaml: expected a mapping of settings, got nothing");
  EXPECT_TRUE(parseMapping("", "s.yaml", "settings", true).IsMap());
  EXPECT_EQ(parseMapping("", "s.yaml", "settings", true).size(), 0u);
}

TEST(YamlConfig, LoadMappingReadsAFileAndNamesAMissingOne) {
  const auto path = std::filesystem::temp_directory_path() / "navbridge_yaml_config_test.yaml";
  { std::ofstream(path) << "speed: 2\n"; }
  EXPECT_EQ(number(loadMapping(path.string(), "settings")["speed"], path.string(), "speed"), 2.0);
  std::filesystem::remove(path);
  EXPECT_EQ(errorOf([&] { loadMapping(path.string(), "settings"); }),
            path.string() + ": cannot open file");
}

TEST(YamlConfig, EntriesKeepFileOrderAndRefuseDuplicateOrNonNameKeys) {
  const auto e = entries(doc("b: 1\na: 2\nphysics: {dt_s: 3}\n"), "s.yaml");
  ASSERT_EQ(e.size(), 3u);
  EXPECT_EQ(e[0].key, "b");
  EXPECT_EQ(e[1].key, "a");
  const auto inner = entries(e[2].value, "s.yaml", e[2].field);
  ASSERT_EQ(inner.size(), 1u);
  EXPECT_EQ(inner[0].field, "physics.dt_s");
  EXPECT_EQ(errorOf([] { entries(doc("a: 1\na: 2\n"), "s.yaml"); }),
            "s.yaml: a: key given more than once");
  EXPECT_EQ(errorOf([] { entries(doc("[1, 2]: 1\n"), "s.yaml"); }),
            "s.yaml: expected keys to be names, got a list");
  EXPECT_EQ(errorOf([] { entries(doc("p: 3\n")["p"], "s.yaml", "p"); }),
            "s.yaml: p: expected a mapping, got '3'");
}

TEST(YamlConfig, NumbersAreStrictFiniteAndInRange) {
  auto num = [](const std::string& text, double lo = -1e300, double hi = 1e300) {
    return number(doc("x: " + text + "\n")["x"], "s.yaml", "x", lo, hi);
  };
  EXPECT_EQ(num("2.5"), 2.5);
  EXPECT_EQ(num("+2.5e-1"), 0.25);
  EXPECT_EQ(num("-3"), -3.0);
  EXPECT_EQ(errorOf([&] { num("\"2\""); }), "s.yaml: x: expected a number, got '2'");
  EXPECT_EQ(errorOf([&] { num("2m"); }), "s.yaml: x: expected a number, got '2m'");
  EXPECT_EQ(errorOf([&] { num("[1]"); }), "s.yaml: x: expected a number, got a list");
  EXPECT_EQ(errorOf([&] { num("~"); }), "s.yaml: x: expected a number, got nothing");
  EXPECT_EQ(errorOf([&] { num(".inf"); }), "s.yaml: x: expected a finite number, got .inf");
  EXPECT_EQ(errorOf([&] { num("1e400"); }), "s.yaml: x: expected a number, got '1e400'");
  EXPECT_EQ(errorOf([&] { num("0.001", 0.01); }), "s.yaml: x: must be >= 0.01, got 0.001");
  EXPECT_EQ(errorOf([&] { num("7", 0.0, 5.0); }), "s.yaml: x: must be <= 5, got 7");
}

TEST(YamlConfig, IntegersBooleansAndStrings) {
  const YAML::Node d =
      doc("i: 12\nf: 1.5\nbig: 99999999999999\nb: true\nq: \"true\"\n"
          "s: word\nl: [a, b]\nbad: [a, [b]]\ne: ''\n");
  EXPECT_EQ(integer(d["i"], "s.yaml", "i", 0, 100), 12);
  EXPECT_EQ(errorOf([&] { integer(d["f"], "s.yaml", "f", 0, 100); }),
            "s.yaml: f: expected an integer, got 1.5");
  EXPECT_THAT(errorOf([&] { integer(d["big"], "s.yaml", "big", 1, 1000000000); }),
              HasSubstr("s.yaml: big: must be <= 1000000000"));
  EXPECT_TRUE(boolean(d["b"], "s.yaml", "b"));
  EXPECT_EQ(errorOf([&] { boolean(d["q"], "s.yaml", "q"); }),
            "s.yaml: q: expected true or false, got 'true'");
  EXPECT_EQ(string(d["s"], "s.yaml", "s"), "word");
  EXPECT_EQ(errorOf([&] { string(d["l"], "s.yaml", "l"); }),
            "s.yaml: l: expected a string, got a list");
  EXPECT_EQ(errorOf([&] { string(d["e"], "s.yaml", "e", true); }),
            "s.yaml: e: expected a non-empty string");
  EXPECT_EQ(strings(d["l"], "s.yaml", "l"), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(errorOf([&] { strings(d["bad"], "s.yaml", "bad"); }),
            "s.yaml: bad[1]: expected a string, got a list");
  EXPECT_EQ(errorOf([&] { strings(d["s"], "s.yaml", "s"); }),
            "s.yaml: s: expected a list of strings, got 'word'");
}

}  // namespace
}  // namespace navbridge::yaml
