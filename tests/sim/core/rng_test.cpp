#include "sim/core/rng.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include "sim/core/error.h"

namespace navbridge {
namespace {

// The seed derivations are part of every recorded result: their values are pinned.
TEST(Seeds, DerivationsArePinned) {
  EXPECT_EQ(mixSeed(0), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(mixSeed(1), 0x910a2dec89025cc1ULL);
  EXPECT_EQ(deriveSeed(7, 3), mixSeed(7 ^ mixSeed(4)));
  EXPECT_EQ(combineSeed(0, 0), 0x642b365eb0080e29ULL);
  EXPECT_EQ(combineSeed(5, 9), 0xf52a35459172298eULL);
  EXPECT_EQ(textSeed(0, ""), 0xc87b6ac855c065deULL);
  EXPECT_EQ(textSeed(1, "12_0"), 0x7df70a2a1a2088bbULL);
  EXPECT_NE(textSeed(1, "12_0"), textSeed(2, "12_0"));
  EXPECT_NE(textSeed(1, "12_0"), textSeed(1, "12_1"));
}

TEST(Rng, IsDeterministicInRangeAndPinned) {
  Rng a(42), b(42);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.next(), b.next());
  Rng r(7);
  std::vector<int> counts(5, 0);
  for (int i = 0; i < 5000; ++i) {
    const auto v = r.uniformInt(-2, 2);
    ASSERT_GE(v, -2);
    ASSERT_LE(v, 2);
    ++counts[static_cast<std::size_t>(v + 2)];
    const double u = r.uniform(1.0, 3.0);
    ASSERT_GE(u, 1.0);
    ASSERT_LT(u, 3.0);
  }
  for (int c : counts) EXPECT_GT(c, 800);
  // Streams are independent of draws made on the parent.
  Rng p(9);
  const Rng f1 = p.fork(3);
  p.next();
  Rng f2 = p.fork(3);
  Rng f1c = f1;
  EXPECT_EQ(f1c.next(), f2.next());
  const std::string id = r.hex32();
  EXPECT_EQ(id.size(), 32u);
  EXPECT_EQ(id.find_first_not_of("0123456789abcdef"), std::string::npos);
  // mt19937_64's output sequence is fixed by the standard and every derived draw is our own
  // arithmetic, so these values hold on every platform (bit-identical worlds depend on it).
  Rng fixed(0);
  EXPECT_EQ(fixed.next(), 16461397835623557320ULL);
  EXPECT_EQ(fixed.uniformInt(0, 999999), 18946);
  EXPECT_EQ(fixed.uniform01(), 0x1.8c71331052d1cp-1);
}

TEST(Rng, ForkIsTheDerivedSeedsGenerator) {
  Rng a = Rng(11).fork(2);
  Rng b(deriveSeed(11, 2));
  EXPECT_EQ(a.seed(), b.seed());
  for (int i = 0; i < 5; ++i) EXPECT_EQ(a.next(), b.next());
}

TEST(Rng, DrawsStayInTheirRanges) {
  Rng rng(3);
  for (int i = 0; i < 2000; ++i) {
    const std::int64_t x = rng.uniformInt(-3, 4);
    EXPECT_GE(x, -3);
    EXPECT_LE(x, 4);
    const double u = rng.uniform01();
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
    EXPECT_LT(rng.index(7), 7u);
  }
  EXPECT_EQ(rng.uniformInt(5, 5), 5);
  EXPECT_DEATH(rng.index(0), "empty range");
  EXPECT_EQ(rng.hex32().size(), 32u);
}

// Portable values: the same on every platform and standard library.
TEST(PortableDraws, ValuesArePinned) {
  std::mt19937_64 g(42);
  EXPECT_EQ(random::uniformIndex(g, 10), 7u);
  EXPECT_EQ(random::uniformIndex(g, 1000003), 639033u);
  EXPECT_DOUBLE_EQ(random::canonical(g), 0.7521452007480266);
  random::Normal normal;
  EXPECT_DOUBLE_EQ(normal(g), 0.15826780056722603);
  EXPECT_DOUBLE_EQ(normal(g), -0.86154825632147036);
  std::vector<int> v(10);
  std::iota(v.begin(), v.end(), 0);
  random::shuffle(v, g);
  EXPECT_EQ(v, (std::vector<int>{7, 4, 1, 3, 8, 5, 2, 9, 0, 6}));
}

TEST(PortableDraws, UniformIndexCoversItsRangeWithoutBias) {
  std::mt19937_64 g(1);
  std::vector<int> counts(6, 0);
  for (int i = 0; i < 60000; ++i) ++counts[random::uniformIndex(g, 6)];
  for (int c : counts) EXPECT_NEAR(c, 10000, 400);
  EXPECT_EQ(random::uniformIndex(g, 1), 0u);
  EXPECT_DEATH(random::uniformIndex(g, 0), "empty range");
  // A range above 2^63 still gives values below it.
  const std::uint64_t big = (1ULL << 63) + 12345;
  for (int i = 0; i < 100; ++i) EXPECT_LT(random::uniformIndex(g, big), big);
}

TEST(PortableDraws, NormalHasUnitMomentsAndShuffleKeepsTheElements) {
  std::mt19937_64 g(9);
  random::Normal normal;
  double sum = 0.0, sum2 = 0.0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double z = normal(g);
    sum += z;
    sum2 += z * z;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.02);
  EXPECT_NEAR(sum2 / n, 1.0, 0.02);
  std::vector<int> v(101);
  std::iota(v.begin(), v.end(), 0);
  random::shuffle(v, g);
  std::vector<int> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < 101; ++i) EXPECT_EQ(sorted[static_cast<std::size_t>(i)], i);
  std::vector<int> empty;
  random::shuffle(empty, g);
  EXPECT_TRUE(empty.empty());
}

#if defined(__GLIBCXX__)
// With libstdc++ (the library every recorded figure was made with), the portable draws equal
// the std:: ones draw for draw: recorded results did not change when they replaced them.
TEST(PortableDraws, EqualLibstdcxxDrawForDraw) {
  for (std::uint64_t seed : {1ULL, 7ULL, 12345ULL}) {
    std::mt19937_64 a(seed), b(seed);
    for (int i = 0; i < 1000; ++i) {
      ASSERT_EQ(random::canonical(a), std::uniform_real_distribution<double>(0.0, 1.0)(b));
      ASSERT_EQ(random::uniformReal(a, -2.5, 7.0),
                std::uniform_real_distribution<double>(-2.5, 7.0)(b));
    }
    for (std::uint64_t n : {1ULL, 2ULL, 3ULL, 10ULL, 1000003ULL, (1ULL << 40) + 7, ~0ULL - 3}) {
      for (int i = 0; i < 300; ++i) {
        ASSERT_EQ(random::uniformIndex(a, n),
                  std::uniform_int_distribution<std::size_t>(0, n - 1)(b))
            << "n " << n;
      }
    }
    random::Normal mine;
    std::normal_distribution<double> theirs(0.0, 1.0);
    for (int i = 0; i < 1001; ++i) ASSERT_EQ(mine(a), theirs(b));
    for (std::size_t size : {0u, 1u, 2u, 3u, 4u, 5u, 10u, 33u, 64u, 257u, 5000u}) {
      std::vector<int> x(size), y(size);
      std::iota(x.begin(), x.end(), 0);
      std::iota(y.begin(), y.end(), 0);
      random::shuffle(x, a);
      std::shuffle(y.begin(), y.end(), b);
      ASSERT_EQ(x, y) << "size " << size;
    }
    ASSERT_EQ(a(), b());
  }
}
#endif

}  // namespace
}  // namespace navbridge
