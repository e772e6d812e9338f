// Base64 and float32 bytes (sim/core/base64.h): what feature files and the agent protocol carry.

#include "sim/core/base64.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace navbridge {
namespace {

TEST(Base64, KnownVectorsOfRfc4648) {
  const std::string text = "foobar";
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(text.data());
  EXPECT_EQ(base64Encode(bytes, 0), "");
  EXPECT_EQ(base64Encode(bytes, 1), "Zg==");
  EXPECT_EQ(base64Encode(bytes, 2), "Zm8=");
  EXPECT_EQ(base64Encode(bytes, 3), "Zm9v");
  EXPECT_EQ(base64Encode(bytes, 6), "Zm9vYmFy");
  EXPECT_FALSE(base64Decode("Zg=").has_value());
  EXPECT_FALSE(base64Decode("Z===").has_value());
  EXPECT_FALSE(base64Decode("Zm9*").has_value());
}

TEST(Base64, AppendWritesAfterWhatIsThereForEveryLength) {
  const std::string text = "foobar";
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(text.data());
  std::string out = "prefix:";
  for (std::size_t n = 0; n <= text.size(); ++n) {
    const std::size_t before = out.size();
    appendBase64(bytes, n, out);
    EXPECT_EQ(out.substr(before), base64Encode(bytes, n)) << n;
    EXPECT_EQ(*base64Decode(out.substr(before)), std::vector<std::uint8_t>(bytes, bytes + n)) << n;
  }
  EXPECT_EQ(out.substr(0, 7), "prefix:");
}

TEST(Float32Base64, IsTheBase64OfTheLittleEndianBytesForEveryLength) {
  // 1.0f is 00 00 80 3F little-endian: "AACAPw==".
  const float one = 1.0f;
  EXPECT_EQ(float32Base64(&one, 1), "AACAPw==");
  // Every remainder of 3 bytes (counts 0..8 give 0, 4, 8, 12, ... bytes).
  std::vector<float> values;
  for (int n = 0; n <= 8; ++n) {
    const std::string direct = float32Base64(values.data(), values.size());
    const auto bytes = float32LittleEndian(values);
    EXPECT_EQ(direct, base64Encode(bytes.data(), bytes.size())) << n << " floats";
    const auto back = float32FromBase64(direct);
    ASSERT_TRUE(back.has_value()) << n;
    EXPECT_EQ(*back, values) << n;
    values.push_back(static_cast<float>(n) * -0.375f + 1e-7f * static_cast<float>(n * n));
  }
}

TEST(Float32Base64Writer, PiecesGiveTheTextOfTheWholeArray) {
  std::vector<float> all;
  for (int i = 0; i < 11; ++i) all.push_back(0.5f * static_cast<float>(i) - 2.0f);
  const std::string whole = float32Base64(all.data(), all.size());
  // Every split into pieces of 1, 2, 3, 5 floats carries the held bytes across pieces.
  for (std::size_t piece : {1u, 2u, 3u, 5u}) {
    std::string out = "prefix:";
    Float32Base64Writer w(out);
    for (std::size_t i = 0; i < all.size(); i += piece)
      w.add(all.data() + i, std::min(piece, all.size() - i));
    w.finish();
    EXPECT_EQ(out, "prefix:" + whole) << piece;
  }
}

TEST(Float32Base64, KeepsEveryBitOfSpecialValues) {
  const std::vector<float> values = {0.0f,
                                     -0.0f,
                                     std::numeric_limits<float>::infinity(),
                                     std::numeric_limits<float>::denorm_min(),
                                     std::numeric_limits<float>::max(),
                                     3.14159265f};
  const auto back = float32FromBase64(float32Base64(values.data(), values.size()));
  ASSERT_TRUE(back.has_value());
  ASSERT_EQ(back->size(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    EXPECT_EQ(std::signbit((*back)[i]), std::signbit(values[i])) << i;
    EXPECT_EQ((*back)[i], values[i]) << i;
  }
}

TEST(Float32Base64, RefusesTextThatIsNotWholeFloats) {
  EXPECT_FALSE(float32FromBase64("Zm9v").has_value());   // 3 bytes
  EXPECT_FALSE(float32FromBase64("AACAP").has_value());  // not padded
  EXPECT_TRUE(float32FromBase64("").has_value());
}

}  // namespace
}  // namespace navbridge
