// The furniture catalogue (bridge/authoring/worldgen/catalogue.h): colour names and values, and
// object shapes whose parts fill the object's unit box.

#include "bridge/authoring/worldgen/catalogue.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <set>
#include <string>

namespace navbridge::bridge::worldgen {
namespace {

TEST(Catalogue, ColoursHaveUniqueNamesAndLinearRgbValues) {
  std::set<std::string> names;
  for (const ColourDef& c : colourTable()) {
    EXPECT_TRUE(names.insert(c.name).second) << c.name << " twice";
    for (float v : {c.r, c.g, c.b}) {
      EXPECT_GE(v, 0.0f) << c.name;
      EXPECT_LE(v, 1.0f) << c.name;
    }
    EXPECT_EQ(colourRgb(c.name), Eigen::Vector3f(c.r, c.g, c.b)) << c.name;
  }
  EXPECT_GE(names.size(), 10u);
  for (const char* c : {"white", "black", "red", "blue", "green", "grey", "brown"}) {
    EXPECT_TRUE(names.count(c)) << c;
  }
  // Red is red, white is light, black is dark.
  const Eigen::Vector3f red = colourRgb("red");
  EXPECT_GT(red.x(), red.y() + 0.3f);
  EXPECT_GT(colourRgb("white").minCoeff(), 0.8f);
  EXPECT_LT(colourRgb("black").maxCoeff(), 0.1f);
}

TEST(Catalogue, AnUnknownColourIsMidGrey) {
  EXPECT_EQ(colourRgb("ultraviolet"), Eigen::Vector3f(0.5f, 0.5f, 0.5f));
  EXPECT_EQ(colourRgb(""), Eigen::Vector3f(0.5f, 0.5f, 0.5f));
}

TEST(Catalogue, EveryShapeFillsItsUnitBoxAndStandsOnTheFloor) {
  for (const char* label :
       {"bed",          "sofa",         "armchair", "chair",    "office chair", "table",
        "dining table", "coffee table", "desk",     "bench",    "shelf",        "bookshelf",
        "toilet",       "sink",         "bathtub",  "plant",    "lamp",         "counter",
        "stove",        "tv stand",     "tv",       "wardrobe", "fridge"}) {
    const std::vector<Part>& parts = partsOf(label);
    ASSERT_FALSE(parts.empty()) << label;
    Eigen::AlignedBox3d all;
    for (const Part& p : parts) {
      EXPECT_TRUE((p.lo.array() < p.hi.array()).all()) << label << ": an empty part";
      EXPECT_GE(p.lo.x(), -0.5) << label;
      EXPECT_GE(p.lo.y(), -0.5) << label;
      EXPECT_GE(p.lo.z(), 0.0) << label;
      EXPECT_LE(p.hi.x(), 0.5) << label;
      EXPECT_LE(p.hi.y(), 0.5) << label;
      EXPECT_LE(p.hi.z(), 1.0) << label;
      all.extend(p.lo);
      all.extend(p.hi);
    }
    // objects.json gives the bounding box: the parts reach every side of it.
    EXPECT_TRUE(all.min().isApprox(Eigen::Vector3d(-0.5, -0.5, 0.0))) << label;
    EXPECT_TRUE(all.max().isApprox(Eigen::Vector3d(0.5, 0.5, 1.0))) << label;
  }
}

TEST(Catalogue, ShapedClassesHaveTheirParts) {
  EXPECT_EQ(partsOf("table").size(), 5u);  // four legs and a top
  EXPECT_EQ(partsOf("chair").size(), 6u);  // four legs, a seat, a back
  EXPECT_EQ(&partsOf("table"), &partsOf("table"));
  // A class without a shape is one box.
  const std::vector<Part>& box = partsOf("wardrobe");
  ASSERT_EQ(box.size(), 1u);
  EXPECT_EQ(box[0].lo, Eigen::Vector3d(-0.5, -0.5, 0.0));
  EXPECT_EQ(box[0].hi, Eigen::Vector3d(0.5, 0.5, 1.0));
  // A chair's back is at its back (-y).
  EXPECT_LT(partsOf("chair").back().hi.y(), 0.0);
}

}  // namespace
}  // namespace navbridge::bridge::worldgen
