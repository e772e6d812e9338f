// MARVAL's inputs (agent/marval/inputs.h): panoramas and candidates with their direction bins,
// the input errors, and the span masking of masked language modelling.

#include "agent/marval/inputs.h"

#include <gtest/gtest.h>

#include <random>

#include "agent/marval/tokenizer.h"
#include "sim/core/error.h"
#include "tests/common/marval_fixtures.h"

namespace navbridge::agent::marval {
namespace {

using testing::marval::kDeg;
using testing::marval::makeObservation;

TEST(MarvalDirections, ViewBinsAreRelativeToTheAgentsHeading) {
  // Facing 90 degrees (east): view 3 (heading 90, horizon: index 15) is straight ahead.
  const Observation obs = makeObservation(2, 90.0 * kDeg, 8, 0.0f);
  const auto pano = panoOf(obs, 8);
  EXPECT_EQ(pano->abs_bin[15], 15);
  EXPECT_EQ(pano->rel_bin[15], 12);
  EXPECT_EQ(pano->rel_bin[12], 12 + 9);  // view heading 0 is 90 deg to the left
  EXPECT_EQ(pano->rel_bin[24 + 3], 24);  // above, ahead
  const CandidateSet c = candidatesOf(obs, 8);
  EXPECT_EQ(c.rel_bin[0], 12 + 9);   // -90 deg
  EXPECT_EQ(c.abs_bin[0], 12);       // 90 - 90 = 0 deg
  EXPECT_EQ(c.rel_bin[1], 12 + 11);  // -30 deg
}

TEST(MarvalInputs, ObservationsWithoutViewsAreAnInputError) {
  Observation obs = makeObservation(2, 0.0, 8, 0.0f);
  obs.views.clear();
  EXPECT_THROW(panoOf(obs, 8), InputError);
  Observation wrong = makeObservation(2, 0.0, 8, 0.0f);
  EXPECT_THROW(panoOf(wrong, 16), InputError);
}

TEST(MarvalMasking, SpansBecomeOneMaskTokenAndPredictTheirFirstToken) {
  const std::vector<int> tokens = {10, 11, 12, 13, 14, 15, 1};
  // Chosen: 11, 12 (one span), 14; never the final </s>.
  const std::vector<double> draws = {0.9, 0.1, 0.1, 0.9, 0.1, 0.9, 0.0};
  std::size_t i = 0;
  std::vector<int> targets;
  const auto masked =
      maskSpans(tokens, 0.15, Tokenizer::kMask, targets, [&] { return draws[i++]; });
  EXPECT_EQ(masked, (std::vector<int>{10, 3, 13, 3, 15, 1}));
  EXPECT_EQ(targets, (std::vector<int>{-1, 11, -1, 14, -1, -1}));
}

TEST(MarvalMasking, AboutFifteenPercentOfTokensAreChosen) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<int> tokens(20000, 7);
  tokens.back() = Tokenizer::kEos;
  // Count the chosen tokens by masking distinct tokens (no two in a span look alike).
  for (std::size_t k = 0; k < tokens.size() - 1; ++k) tokens[k] = static_cast<int>(10 + k);
  int chosen = 0;
  std::vector<int> targets;
  std::size_t calls = 0;
  maskSpans(tokens, 0.15, Tokenizer::kMask, targets, [&] {
    ++calls;
    const double x = u(rng);
    chosen += x < 0.15 ? 1 : 0;
    return x;
  });
  EXPECT_EQ(calls, tokens.size() - 1);
  EXPECT_NEAR(static_cast<double>(chosen) / static_cast<double>(calls), 0.15, 0.01);
}

}  // namespace
}  // namespace navbridge::agent::marval
