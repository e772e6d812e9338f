#include "sim/render/contact_sheet.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "sim/core/angles.h"
#include "sim/core/error.h"

namespace navbridge::sim {

namespace {

// Elevation level of a sheet row: row 0 (top) is level 2 (+30 degrees).
int levelOfRow(int row) { return 2 - row; }

}  // namespace

int ContactSheetLayout::width() const {
  return left_px + kPanoramaHeadings * (tile_width + gutter_px);
}

int ContactSheetLayout::height() const { return top_px + 3 * (tile_height + gutter_px); }

Eigen::Vector2i ContactSheetLayout::tileOrigin(int view_index) const {
  NAVBRIDGE_CHECK(view_index >= 0 && view_index < kPanoramaViews, "view index out of range");
  const int column = view_index % kPanoramaHeadings;
  const int row = 2 - view_index / kPanoramaHeadings;
  return {left_px + gutter_px + column * (tile_width + gutter_px),
          top_px + gutter_px + row * (tile_height + gutter_px)};
}

ContactSheetLayout contactSheetLayout(int tile_width, int tile_height) {
  ContactSheetLayout l;
  l.tile_width = tile_width;
  l.tile_height = tile_height;
  return l;
}

ViewImage contactSheet(const Panorama& panorama) {
  NAVBRIDGE_CHECK(panorama.views.size() == static_cast<std::size_t>(kPanoramaViews),
                  "contactSheet: a panorama has 36 views");
  const int w = panorama.views[0].width;
  const int h = panorama.views[0].height;
  const ContactSheetLayout layout = contactSheetLayout(w, h);
  cv::Mat sheet(layout.height(), layout.width(), CV_8UC3, cv::Scalar(255, 255, 255));  // RGB
  for (int k = 0; k < kPanoramaViews; ++k) {
    const ViewImage& v = panorama.views[static_cast<std::size_t>(k)];
    NAVBRIDGE_CHECK(
        v.width == w && v.height == h && v.rgb.size() == static_cast<std::size_t>(w) * h * 3,
        "contactSheet: every view needs RGB of one size");
    const Eigen::Vector2i o = layout.tileOrigin(k);
    const cv::Mat tile(h, w, CV_8UC3, const_cast<std::uint8_t*>(v.rgb.data()));
    tile.copyTo(sheet(cv::Rect(o.x(), o.y(), w, h)));
  }
  const cv::Scalar ink(40, 40, 40);
  constexpr double kScale = 0.4;
  const auto text_width = [&](const std::string& s) {
    int base = 0;
    return cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, kScale, 1, &base).width;
  };
  for (int c = 0; c < kPanoramaHeadings; ++c) {
    const int deg =
        static_cast<int>(std::lround(radToDeg(panoramaViewHeading(c, panorama.base_heading_rad)))) %
        360;
    std::string s = fmt::format("heading {}", deg);
    if (text_width(s) > w) s = std::to_string(deg);
    const int x = layout.tileOrigin(c).x() + (w - text_width(s)) / 2;
    cv::putText(sheet, s, cv::Point(std::max(0, x), layout.top_px - 6), cv::FONT_HERSHEY_SIMPLEX,
                kScale, ink, 1, cv::LINE_AA);
  }
  for (int row = 0; row < 3; ++row) {
    const int level = levelOfRow(row);
    const int deg =
        static_cast<int>(std::lround(radToDeg(panoramaViewElevation(level * kPanoramaHeadings))));
    const std::string s = fmt::format("el {:+d}", deg);
    const int y = layout.tileOrigin(level * kPanoramaHeadings).y() + h / 2 + 5;
    cv::putText(sheet, deg == 0 ? "el 0" : s, cv::Point(4, y), cv::FONT_HERSHEY_SIMPLEX, kScale,
                ink, 1, cv::LINE_AA);
  }
  ViewImage out;
  out.width = sheet.cols;
  out.height = sheet.rows;
  out.rgb.assign(sheet.datastart, sheet.dataend);
  return out;
}

}  // namespace navbridge::sim
