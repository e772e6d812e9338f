// MARVAL's tokenizer (agent/marval/tokenizer.h): </s> at the end, lower-casing, truncation, the
// serialized form and its errors.

#include "agent/marval/tokenizer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "sim/core/error.h"
#include "tests/common/marval_fixtures.h"

namespace navbridge::agent::marval {
namespace {

using testing::marval::corpus;
using testing::marval::tokenizer;

TEST(MarvalTokenizer, EncodesWithEosAndKeepsItsSpecialPieces) {
  if (!tokenizerAvailable()) GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
  const Tokenizer& t = tokenizer();
  const auto ids = t.encode("Turn left at the blue sofa.", 64);
  ASSERT_FALSE(ids.empty());
  EXPECT_EQ(ids.back(), Tokenizer::kEos);
  for (int id : ids) EXPECT_LT(id, t.vocabSize());
  EXPECT_EQ(t.encode("TURN LEFT", 64), t.encode("turn left", 64));  // lower-cased
  const auto cut = t.encode(corpus()[1], 5);
  EXPECT_EQ(cut.size(), 5u);
  EXPECT_EQ(cut.back(), Tokenizer::kEos);
  const Tokenizer back = Tokenizer::fromSerialized(t.serialized(), "test");
  EXPECT_EQ(back.encode(corpus()[2], 64), t.encode(corpus()[2], 64));
  EXPECT_THROW(Tokenizer::fromSerialized("not a model", "x.pt"), InputError);
  EXPECT_THROW(Tokenizer::train({"", ""}, 50), InputError);
}

TEST(MarvalTokenizer, LongTextsAreEncodedWhole) {
  if (!tokenizerAvailable()) GTEST_SKIP() << "SentencePiece is not loadable in sanitizer builds";
  // More pieces than the first encoding buffer holds (64), and no limit (max_tokens 0).
  std::string text;
  for (int i = 0; i < 12; ++i)
    text += corpus()[static_cast<std::size_t>(i) % corpus().size()] + " ";
  const Tokenizer& t = tokenizer();
  const auto all = t.encode(text, 0);
  ASSERT_GT(all.size(), 100u);
  EXPECT_EQ(all.back(), Tokenizer::kEos);
  const auto cut = t.encode(text, 100);
  ASSERT_EQ(cut.size(), 100u);
  EXPECT_TRUE(std::equal(cut.begin(), cut.end() - 1, all.begin()));
  EXPECT_EQ(cut.back(), Tokenizer::kEos);
  // The special pieces keep their ids.
  EXPECT_GE(t.vocabSize(), 4);
  EXPECT_EQ(t.encode("", 64), std::vector<int>{Tokenizer::kEos});
}

}  // namespace
}  // namespace navbridge::agent::marval
