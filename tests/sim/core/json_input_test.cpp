#include "sim/core/json_input.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdio>
#include <filesystem>

#include "sim/core/error.h"
#include "tests/common/input_error.h"

namespace navbridge {
namespace {

using ::testing::HasSubstr;

using navbridge::testing::inputErrorOf;

TEST(JsonInput, CursorNamesThePath) {
  const std::string src = "f.json";
  const Json doc = parseJson(R"({"a": [1, "x", {"b": 2.5}], "n": 3.0, "t": true})", src);
  const JsonCursor c(doc, src);
  EXPECT_EQ(c["a"][0].asInt(), 1);
  EXPECT_EQ(c["a"][1].asString(), "x");
  EXPECT_DOUBLE_EQ(c["a"][2]["b"].asDouble(), 2.5);
  EXPECT_EQ(c["n"].asInt(), 3);
  EXPECT_TRUE(c["t"].asBool());
  EXPECT_EQ(c["a"].arraySize(), 3u);
  EXPECT_THAT(inputErrorOf([&] { c["a"][1].asDouble(); }),
              HasSubstr("f.json: a[1]: expected a number, got a string"));
  EXPECT_THAT(inputErrorOf([&] { c["a"][2]["c"]; }), HasSubstr("f.json: a[2].c: missing field"));
  EXPECT_THAT(inputErrorOf([&] { c["a"][7]; }),
              HasSubstr("a: index 7 out of range for 3 elements"));
  EXPECT_THAT(inputErrorOf([&] { c["a"][2]["b"].asInt(); }),
              HasSubstr("expected an integer, got 2.5"));
  EXPECT_THAT(inputErrorOf([&] { c["t"].arraySize(); }),
              HasSubstr("t: expected an array, got a boolean"));
}

TEST(JsonInput, SyntaxErrorsGiveLineAndColumn) {
  EXPECT_THAT(inputErrorOf([] { parseJson("[1,\n  2,,]", "f.json"); }),
              HasSubstr("f.json: line 2, column 5: malformed JSON"));
  EXPECT_THAT(inputErrorOf([] { parseJson("  \n", "f.json"); }), HasSubstr("f.json: empty file"));
  EXPECT_THAT(inputErrorOf([] { parseJson("[NaN]", "f.json"); }), HasSubstr("malformed JSON"));
  EXPECT_THAT(inputErrorOf([] { parseJsonLines("{}\n{\"a\":}\n", "f.jsonl"); }),
              HasSubstr("f.jsonl: line 2: malformed JSON"));
  EXPECT_EQ(parseJsonLines("{}\n\n{\"a\":1}\n", "f.jsonl").size(), 2u);
  // Found by the fuzzer: a number beyond double range is an input error, not a crash.
  const std::string huge = "[" + std::string(100, '5') + "1e222]";
  EXPECT_THAT(inputErrorOf([&] { parseJson(huge, "f.json"); }),
              HasSubstr("f.json: malformed JSON: number overflow"));
  EXPECT_THAT(inputErrorOf([&] {
                parseJsonLines("{\"a\": " + std::string(100, '5') + "1e222}\n", "f.jsonl");
              }),
              HasSubstr("f.jsonl: line 1: malformed JSON: number overflow"));
  // Messages carry no library tags and no invalid UTF-8 (Python decodes them as UTF-8).
  const std::string tagged = inputErrorOf([] { parseJson("[1e400]", "f.json"); });
  EXPECT_THAT(tagged, HasSubstr("number overflow parsing '1e400'"));
  EXPECT_THAT(tagged, ::testing::Not(HasSubstr("json.exception")));
  const std::string bad_utf8 = inputErrorOf([] { parseJson("[\"a\xff\xfe\"]", "f.json"); });
  EXPECT_THAT(bad_utf8, HasSubstr("ill-formed UTF-8"));
  EXPECT_EQ(escapeInvalidUtf8(bad_utf8), bad_utf8);
  EXPECT_EQ(jsonErrorMessage("[json.exception.parse_error.101] parse error at line 1, column 2: "
                             "x [json.exception.out_of_range.406] y",
                             true),
            "x y");
}

TEST(JsonInput, ReadsPlainAndGzipFiles) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string gz = (dir / "navbridge_json_input_test.json.gz").string();
  gzFile f = gzopen(gz.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  gzputs(f, "{\"k\": 42}\n");
  gzclose(f);
  EXPECT_EQ(parseJson(readFileText(gz), gz)["k"], 42);
  std::remove(gz.c_str());
  EXPECT_THAT(inputErrorOf([] { readFileText("/nonexistent/x.json"); }),
              HasSubstr("/nonexistent/x.json: cannot open file"));
  EXPECT_THAT(inputErrorOf([&] { readFileText(dir.string()); }),
              HasSubstr("is a directory, expected a file"));
}

TEST(JsonInput, GzipFilesHaveADecompressedSizeLimit) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string gz = (dir / "navbridge_json_input_bomb.json.gz").string();
  gzFile f = gzopen(gz.c_str(), "wb9");
  ASSERT_NE(f, nullptr);
  const std::string spaces(1 << 16, ' ');
  for (int i = 0; i < 64; ++i) gzwrite(f, spaces.data(), static_cast<unsigned>(spaces.size()));
  gzclose(f);
  // 4 MiB of whitespace against a 1 MiB limit (the default is kMaxDecompressedBytes, 1 GiB).
  EXPECT_EQ(inputErrorOf([&] { readFileText(gz, std::size_t{1} << 20); }),
            gz + ": decompresses to more than 1048576 bytes (the limit for a .gz input)");
  EXPECT_EQ(readFileText(gz).size(), std::size_t{4} << 20);
  std::remove(gz.c_str());
}

TEST(JsonInput, Utf8Checks) {
  EXPECT_TRUE(validUtf8(""));
  EXPECT_TRUE(validUtf8("house0001 \u00e9\u4e2d\U0001F600"));
  EXPECT_FALSE(validUtf8("a\xff"));
  EXPECT_FALSE(validUtf8("\xc3"));              // truncated two-byte sequence
  EXPECT_FALSE(validUtf8("\xe4\xb8"));          // truncated three-byte sequence
  EXPECT_FALSE(validUtf8("\xc0\xaf"));          // overlong '/'
  EXPECT_FALSE(validUtf8("\xed\xa0\x80"));      // a surrogate
  EXPECT_FALSE(validUtf8("\xf4\x90\x80\x80"));  // above U+10FFFF
  EXPECT_EQ(escapeInvalidUtf8("ok \u00e9"), "ok \u00e9");
  EXPECT_EQ(escapeInvalidUtf8("a\xff\xc3"), "a\\xFF\\xC3");
  EXPECT_TRUE(validUtf8(escapeInvalidUtf8("\xe4\xb8\x80\xe4\xb8")));
  EXPECT_EQ(inputErrorOf([] { requireUtf8("w\xff", "world.yaml", "name"); }),
            "world.yaml: name: invalid UTF-8 in \"w\\xFF\" (names, ids and paths must be UTF-8)");
  // JSON output of the escaped text never throws.
  EXPECT_NO_THROW(Json(escapeInvalidUtf8("\xff\xfe")).dump());
}

TEST(JsonInput, EveryNonBlankLineWithItsNumberAndALastLineWithoutNewline) {
  std::vector<std::pair<std::string, int>> seen;
  forEachNonBlankLine("a\n\n  \t\r\nb\r\nc", [&](std::string_view line, int n) {
    seen.emplace_back(std::string(line), n);
  });
  EXPECT_EQ(seen, (std::vector<std::pair<std::string, int>>{{"a", 1}, {"b\r", 4}, {"c", 5}}));
  seen.clear();
  forEachNonBlankLine(
      "", [&](std::string_view line, int n) { seen.emplace_back(std::string(line), n); });
  EXPECT_TRUE(seen.empty());
  EXPECT_EQ(inputErrorOf([] { parseJsonLines("{}\n\n{", "f.jsonl"); }).substr(0, 20),
            "f.jsonl: line 3: mal");
}

}  // namespace
}  // namespace navbridge
