#pragma once

// A contact sheet of a panorama: its 36 views in one picture, 12 headings by 3 elevations
// (`navbridge render --sheet`, docs/rendering.md). Rows top to bottom are elevation +30, 0 and
// -30 degrees, columns heading steps 0 to 11 (base heading + 0, 30, ..., 330 degrees); each view's
// RGB is copied unchanged into its tile, under a row of heading labels and beside a column of
// elevation labels, tiles 2 pixels apart on white.

#include <Eigen/Core>

#include "sim/render/render.h"

namespace navbridge::sim {

/// Where things are on a contact sheet of views `tile_width` x `tile_height` pixels.
struct ContactSheetLayout {
  int tile_width = 0;
  int tile_height = 0;
  int left_px = 56;  ///< the elevation labels' column.
  int top_px = 20;   ///< the heading labels' row.
  int gutter_px = 2;

  int width() const;
  int height() const;
  /// Top-left pixel (column, row) of the tile of view `view_index` (0..35).
  Eigen::Vector2i tileOrigin(int view_index) const;
};

ContactSheetLayout contactSheetLayout(int tile_width, int tile_height);

/// The sheet of `panorama` (36 views of one size with RGB; checked): RGB only, labelled with the
/// views' headings (from panorama.base_heading_rad) and elevations in degrees.
ViewImage contactSheet(const Panorama& panorama);

}  // namespace navbridge::sim
