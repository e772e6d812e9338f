// Feature files (bridge/features/feature_file.h): base64, the TSV and HDF5 layouts read back,
// and which existing files the command may replace.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "bridge/features/feature_file.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"

namespace navbridge::bridge {
namespace {

namespace fs = std::filesystem;

std::string bytesOf(const std::string& s) { return s; }

TEST(Base64, Rfc4648Vectors) {
  const std::pair<const char*, const char*> cases[] = {{"", ""},
                                                       {"f", "Zg=="},
                                                       {"fo", "Zm8="},
                                                       {"foo", "Zm9v"},
                                                       {"foob", "Zm9vYg=="},
                                                       {"fooba", "Zm9vYmE="},
                                                       {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, coded] : cases) {
    const std::string p = bytesOf(plain);
    EXPECT_EQ(base64Encode(reinterpret_cast<const std::uint8_t*>(p.data()), p.size()), coded);
    const auto back = base64Decode(coded);
    ASSERT_TRUE(back) << coded;
    EXPECT_EQ(std::string(back->begin(), back->end()), p);
  }
  const std::uint8_t high[] = {0xfb, 0xff, 0xfe};
  EXPECT_EQ(base64Encode(high, 3), "+//+");
  for (const char* bad : {"Zg=", "Z===", "Zm9v!A==", "Zg=a", "=Zg="}) {
    EXPECT_FALSE(base64Decode(bad)) << bad;
  }
}

TEST(Float32LittleEndian, KnownBytesAndRoundTrip) {
  const std::vector<float> v = {1.0f, -2.5f, 0.0f};
  const std::vector<std::uint8_t> b = float32LittleEndian(v);
  const std::vector<std::uint8_t> expected = {0x00, 0x00, 0x80, 0x3f, 0x00, 0x00,
                                              0x20, 0xc0, 0x00, 0x00, 0x00, 0x00};
  EXPECT_EQ(b, expected);
  EXPECT_EQ(*floatsFromLittleEndian(b), v);
  EXPECT_FALSE(floatsFromLittleEndian({1, 2, 3}));
}

class FeatureFileTest : public testing::TempDirTest {
 protected:
  static FeatureFileInfo info() {
    FeatureFileInfo i;
    i.image_w = 40;
    i.image_h = 30;
    i.vfov_deg = 60.0;
    i.size = 3;
    i.extractor = "builtin";
    i.at = "node";
    return i;
  }
  static NodeFeatures node(const std::string& vp, float base) {
    NodeFeatures n{"scanA", vp, std::vector<float>(36 * 3)};
    for (std::size_t k = 0; k < n.values.size(); ++k)
      n.values[k] = base + 0.25f * static_cast<float>(k);
    return n;
  }
  void write(FeatureFormat format, const std::string& p) {
    auto w = makeFeatureWriter(format, p, info());
    w->add(node("vp1", 1.0f));
    w->add(node("vp2", -7.0f));
    w->close();
  }
};

TEST_F(FeatureFileTest, TsvLinesAreTheLayoutAndReadBack) {
  const std::string p = path("f.tsv");
  write(FeatureFormat::kTsv, p);
  std::ifstream in(p);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const std::string head = "scanA\tvp1\t40\t30\t60\t";
  ASSERT_EQ(line.substr(0, head.size()), head);
  const auto bytes = base64Decode(line.substr(head.size()));
  ASSERT_TRUE(bytes);
  EXPECT_EQ(bytes->size(), 36u * 3u * 4u);
  EXPECT_EQ(*floatsFromLittleEndian(*bytes), node("vp1", 1.0f).values);
  const FeatureFile f = readFeaturesTsv(p);
  ASSERT_EQ(f.nodes.size(), 2u);
  EXPECT_EQ(f.nodes[1].viewpoint, "vp2");
  EXPECT_EQ(f.nodes[1].values, node("vp2", -7.0f).values);
  EXPECT_EQ(f.info.size, 3);
  EXPECT_EQ(f.info.vfov_deg, 60.0);
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  EXPECT_TRUE(isFeatureFile(FeatureFormat::kTsv, p));
  EXPECT_FALSE(isFeatureFile(FeatureFormat::kHdf5, p));
}

TEST_F(FeatureFileTest, Hdf5DatasetsPerNodeReadBack) {
  if (!hdf5Supported()) GTEST_SKIP() << "built without HDF5 (libhdf5-dev)";
  const std::string p = path("f.h5");
  write(FeatureFormat::kHdf5, p);
  const FeatureFile f = readFeaturesHdf5(p);
  ASSERT_EQ(f.nodes.size(), 2u);
  EXPECT_EQ(f.nodes[0].scan + "_" + f.nodes[0].viewpoint, "scanA_vp1");
  EXPECT_EQ(f.nodes[0].values, node("vp1", 1.0f).values);
  EXPECT_EQ(f.nodes[1].values, node("vp2", -7.0f).values);
  EXPECT_EQ(f.info.extractor, "builtin");
  EXPECT_EQ(f.info.at, "node");
  EXPECT_EQ(f.info.image_w, 40);
  EXPECT_EQ(f.info.size, 3);
  EXPECT_TRUE(isFeatureFile(FeatureFormat::kHdf5, p));
  EXPECT_FALSE(isFeatureFile(FeatureFormat::kTsv, p));
  // The same features give the same bytes (no modification times in the file).
  const std::string q = path("g.h5");
  write(FeatureFormat::kHdf5, q);
  std::ifstream a(p, std::ios::binary), b(q, std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(a), {}),
            std::string(std::istreambuf_iterator<char>(b), {}));
}

TEST_F(FeatureFileTest, ARepeatedKeyIsRefusedAndNoFileIsLeft) {
  const std::string p = path("dup.tsv");
  {
    auto w = makeFeatureWriter(FeatureFormat::kTsv, p, info());
    w->add(node("vp1", 1.0f));
    EXPECT_EQ(testing::inputErrorOf([&] { w->add(node("vp1", 2.0f)); }),
              p + ": scanA_vp1: written twice: two worlds have scan scanA (give each once)");
  }
  EXPECT_FALSE(fs::exists(p));
  EXPECT_FALSE(fs::exists(p + ".tmp"));
}

TEST_F(FeatureFileTest, AnExistingTemporaryIsNeitherReplacedNorRemoved) {
  const std::string p = path("busy.tsv");
  std::ofstream(p + ".tmp") << "someone's\n";
  EXPECT_NE(testing::inputErrorOf([&] {
              makeFeatureWriter(FeatureFormat::kTsv, p, info());
            }).find("its temporary " + p + ".tmp exists"),
            std::string::npos);
  std::ifstream in(p + ".tmp");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "someone's\n");
  EXPECT_FALSE(fs::exists(p));
}

TEST_F(FeatureFileTest, ForeignFilesAreNotFeatureFiles) {
  const std::string text = path("notes.tsv");
  std::ofstream(text) << "a\tb\tc\n";
  EXPECT_FALSE(isFeatureFile(FeatureFormat::kTsv, text));
  const std::string bad_b64 = path("bad.tsv");
  std::ofstream(bad_b64) << "s\tv\t40\t30\t60\tnot*base64\n";
  EXPECT_FALSE(isFeatureFile(FeatureFormat::kTsv, bad_b64));
  EXPECT_FALSE(isFeatureFile(FeatureFormat::kHdf5, text));
  EXPECT_NE(testing::inputErrorOf([&] { readFeaturesTsv(bad_b64); }).find(bad_b64 + ":1: features"),
            std::string::npos);
  EXPECT_EQ(testing::inputErrorOf([] { parseFeatureFormat("csv", "--format"); }),
            "--format: expected tsv or hdf5, got 'csv'");
}

}  // namespace
}  // namespace navbridge::bridge
