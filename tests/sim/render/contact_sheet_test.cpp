// The contact sheet (sim/render/contact_sheet.h): where each view goes, that it is copied
// unchanged, and the labelled margins.

#include "sim/render/contact_sheet.h"

#include <gtest/gtest.h>

#include <cstdint>

namespace navbridge::sim {
namespace {

// A panorama whose view k is filled with grey level 3 k + 20, with a marker pixel at (1, 2).
Panorama flatPanorama(int w, int h) {
  Panorama p;
  p.views.resize(kPanoramaViews);
  for (int k = 0; k < kPanoramaViews; ++k) {
    ViewImage& v = p.views[static_cast<std::size_t>(k)];
    v.width = w;
    v.height = h;
    v.rgb.assign(static_cast<std::size_t>(w) * h * 3, static_cast<std::uint8_t>(3 * k + 20));
    const std::size_t marker = (2 * static_cast<std::size_t>(w) + 1) * 3;
    v.rgb[marker] = 255;
    v.rgb[marker + 1] = 0;
    v.rgb[marker + 2] = static_cast<std::uint8_t>(k);
  }
  return p;
}

const std::uint8_t* pixel(const ViewImage& img, int x, int y) {
  return &img.rgb[(static_cast<std::size_t>(y) * img.width + x) * 3];
}

TEST(ContactSheet, RowsAreElevationsTopDownAndColumnsHeadings) {
  const ContactSheetLayout l = contactSheetLayout(40, 30);
  EXPECT_EQ(l.width(), l.left_px + 12 * (40 + l.gutter_px));
  EXPECT_EQ(l.height(), l.top_px + 3 * (30 + l.gutter_px));
  // +30 degrees (views 24..35) on top, -30 (0..11) at the bottom; heading steps left to right.
  EXPECT_EQ(l.tileOrigin(24), Eigen::Vector2i(l.left_px + l.gutter_px, l.top_px + l.gutter_px));
  EXPECT_EQ(l.tileOrigin(12).y(), l.tileOrigin(24).y() + 30 + l.gutter_px);
  EXPECT_EQ(l.tileOrigin(0).y(), l.tileOrigin(12).y() + 30 + l.gutter_px);
  EXPECT_EQ(l.tileOrigin(35).x(), l.tileOrigin(24).x() + 11 * (40 + l.gutter_px));
  EXPECT_EQ(l.tileOrigin(35).x() + 40, l.width());
  EXPECT_EQ(l.tileOrigin(11).y() + 30, l.height());
}

TEST(ContactSheet, EachViewIsCopiedUnchangedIntoItsTile) {
  const Panorama p = flatPanorama(40, 30);
  const ViewImage sheet = contactSheet(p);
  const ContactSheetLayout l = contactSheetLayout(40, 30);
  ASSERT_EQ(sheet.width, l.width());
  ASSERT_EQ(sheet.height, l.height());
  ASSERT_EQ(sheet.rgb.size(), static_cast<std::size_t>(sheet.width) * sheet.height * 3);
  for (int k = 0; k < kPanoramaViews; ++k) {
    const Eigen::Vector2i o = l.tileOrigin(k);
    const ViewImage& v = p.views[static_cast<std::size_t>(k)];
    int differing = 0;
    for (int y = 0; y < 30; ++y) {
      for (int x = 0; x < 40; ++x) {
        for (int c = 0; c < 3; ++c)
          differing += pixel(sheet, o.x() + x, o.y() + y)[c] != pixel(v, x, y)[c];
      }
    }
    EXPECT_EQ(differing, 0) << "view " << k;
    EXPECT_EQ(pixel(sheet, o.x() + 1, o.y() + 2)[2], k);  // the marker: this view, not another
  }
  // Labels: dark text in the heading row and the elevation column, white gutters between tiles.
  int dark_top = 0;
  for (int y = 0; y < l.top_px; ++y) {
    for (int x = l.left_px; x < sheet.width; ++x) dark_top += pixel(sheet, x, y)[0] < 128;
  }
  int dark_left = 0;
  for (int y = l.top_px; y < sheet.height; ++y) {
    for (int x = 0; x < l.left_px; ++x) dark_left += pixel(sheet, x, y)[0] < 128;
  }
  EXPECT_GT(dark_top, 12 * 10);  // every column is labelled
  EXPECT_GT(dark_left, 3 * 10);
  const Eigen::Vector2i o = l.tileOrigin(13);
  EXPECT_EQ(pixel(sheet, o.x() - 1, o.y() + 5)[0], 255);
}

}  // namespace
}  // namespace navbridge::sim
