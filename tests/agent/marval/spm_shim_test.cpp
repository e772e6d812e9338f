// The C interface to SentencePiece (agent/marval/spm_shim.cpp, libnavbridge_spm.so), loaded
// privately as the tokenizer loads it: training, loading, encoding (with the full length
// returned when the buffer is short), piece ids, the model's special ids, and errors returned
// as messages, never thrown across the C boundary.

#include <dlfcn.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "agent/marval/spm_shim.h"
#include "agent/marval/tokenizer.h"
#include "sim/core/error.h"
#include "tests/common/marval_fixtures.h"
#include "tests/common/test_data.h"

namespace navbridge::agent::marval {
namespace {

using ::testing::HasSubstr;

class SpmShimModule : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!tokenizerAvailable()) GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
    const std::string file = testing::binaryDir() + "/lib/libnavbridge_spm.so";
    void* lib = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
    ASSERT_NE(lib, nullptr) << dlerror();
    ASSERT_NO_THROW(s_ = bindSpmShim(lib));
  }

  // Trains on the test corpus with `args`; returns the model bytes, or "" and sets `error`.
  std::string train(const std::vector<std::pair<std::string, std::string>>& args,
                    std::string& error) const {
    std::vector<const char*> sentences, keys, values;
    for (const auto& s : testing::marval::corpus()) sentences.push_back(s.c_str());
    for (const auto& [k, v] : args) {
      keys.push_back(k.c_str());
      values.push_back(v.c_str());
    }
    char* model = nullptr;
    std::size_t size = 0;
    char* e = nullptr;
    if (s_.train(sentences.data(), static_cast<int>(sentences.size()), keys.data(), values.data(),
                 static_cast<int>(keys.size()), &model, &size, &e) != 0) {
      error = e ? e : "";
      s_.free_buffer(e);
      return "";
    }
    std::string bytes(model, size);
    s_.free_buffer(model);
    return bytes;
  }

  SpmShim s_;
};

const std::vector<std::pair<std::string, std::string>> kArgs = {{"model_type", "unigram"},
                                                                {"vocab_size", "60"},
                                                                {"hard_vocab_limit", "false"},
                                                                {"pad_id", "0"},
                                                                {"eos_id", "1"},
                                                                {"unk_id", "2"},
                                                                {"bos_id", "-1"},
                                                                {"user_defined_symbols", "<m>"},
                                                                {"num_threads", "1"},
                                                                {"minloglevel", "2"}};

TEST_F(SpmShimModule, TrainsLoadsAndEncodes) {
  std::string error;
  const std::string bytes = train(kArgs, error);
  ASSERT_FALSE(bytes.empty()) << error;
  char* load_error = nullptr;
  void* sp = s_.load(bytes.data(), bytes.size(), &load_error);
  ASSERT_NE(sp, nullptr) << load_error;
  EXPECT_EQ(s_.info(sp, 1), 0);  // pad
  EXPECT_EQ(s_.info(sp, 2), 1);  // eos
  EXPECT_EQ(s_.info(sp, 3), 2);  // unk
  EXPECT_GT(s_.info(sp, 0), 4);  // pieces
  EXPECT_LE(s_.info(sp, 0), 60);
  EXPECT_EQ(s_.piece_to_id(sp, "<m>"), 3);  // the user symbol follows the special pieces
  EXPECT_EQ(s_.piece_to_id(sp, "no such piece"), 2);
  const char* text = "turn left, walk past the blue sofa on your right";
  std::vector<int> ids(256, -1);
  const int n = s_.encode(sp, text, ids.data(), static_cast<int>(ids.size()));
  ASSERT_GT(n, 3);
  for (int i = 0; i < n; ++i) {
    EXPECT_GE(ids[static_cast<std::size_t>(i)], 0);
    EXPECT_LT(ids[static_cast<std::size_t>(i)], s_.info(sp, 0));
  }
  EXPECT_EQ(ids[static_cast<std::size_t>(n)], -1);  // nothing written past the pieces
  // A short buffer gets the first pieces and the full count, so the caller can grow it.
  std::vector<int> few(3, -1);
  EXPECT_EQ(s_.encode(sp, text, few.data(), 3), n);
  EXPECT_TRUE(std::equal(few.begin(), few.end(), ids.begin()));
  s_.free_sp(sp);
}

TEST_F(SpmShimModule, ErrorsAreReturnedAsMessages) {
  char* error = nullptr;
  const std::string junk = "this is not a model";
  EXPECT_EQ(s_.load(junk.data(), junk.size(), &error), nullptr);
  ASSERT_NE(error, nullptr);
  EXPECT_FALSE(std::string(error).empty());
  s_.free_buffer(error);
  std::string message;
  EXPECT_EQ(train({{"model_type", "unigram"}, {"no_such_option", "1"}}, message), "");
  EXPECT_THAT(message, HasSubstr("no_such_option"));
}

TEST_F(SpmShimModule, AModelWithoutMarvalsPiecesIsRefusedByTheTokenizer) {
  // SentencePiece's own defaults (unk 0, bos 1, eos 2), and no <mask>.
  std::string error;
  const std::string bytes = train({{"model_type", "unigram"},
                                   {"vocab_size", "50"},
                                   {"hard_vocab_limit", "false"},
                                   {"minloglevel", "2"}},
                                  error);
  ASSERT_FALSE(bytes.empty()) << error;
  try {
    Tokenizer::fromSerialized(bytes, "plain.model");
    FAIL() << "a model without <mask> was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "plain.model");
    EXPECT_THAT(e.what(), HasSubstr("lacks MARVAL's special pieces"));
  }
}

}  // namespace
}  // namespace navbridge::agent::marval
