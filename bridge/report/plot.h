#pragma once

// A small SVG line-plot writer for reports: nice-number ticks, axis labels, shaded confidence
// bands, and the legend outside the data area (to its right), so it never covers a curve.
//
//   LinePlot p;
//   p.title = "success vs localisation noise";
//   p.series.push_back({"kinematic/vlnce", "#1f77b4", false, {0, 1, 2}, {1, .9, .6}, lo, hi});
//   const std::string svg = svgLinePlot(p);
//
// The SVG is self-contained (no scripts, no fonts, no network). Coordinates are in SVG user
// units (pixels at 100 % zoom), y down. Pure functions; thread-safe.

#include <string>
#include <vector>

namespace navbridge::bridge {

/// Ticks for an axis over [lo, hi]: multiples of a step of 1, 2, 2.5 or 5 x 10^k, from the
/// largest multiple <= lo to the smallest >= hi, at most max(max_ticks, 2) of them (3 when
/// the range spans 0), with the smallest such step. lo > hi are swapped; lo == hi is widened to a
/// unit-wide range around it. Values are rounded to the step's decimals (0.30000000000000004 is
/// 0.3). Non-finite bounds give {0, 1}.
std::vector<double> niceTicks(double lo, double hi, int max_ticks);

/// The step of a tick list (its second minus its first; 1 for fewer than two ticks).
double tickStep(const std::vector<double>& ticks);

/// A tick value as text with the step's decimals ("0.25", "2", "1e+06" for big steps).
std::string tickText(double value, double step);

/// One curve. `lo`/`hi`: the interval at each x, drawn as a shaded band (empty: no band);
/// non-finite y (or lo/hi) values leave the point (band) out.
struct PlotSeries {
  std::string name;
  std::string colour = "#1f77b4";  ///< an SVG colour.
  bool dashed = false;
  std::vector<double> x;
  std::vector<double> y;
  std::vector<double> lo;
  std::vector<double> hi;
};

/// An extra row of x tick labels: the tick value times `per_unit`, with `unit` ("m", "°"),
/// captioned `caption` left of the axis. For a second physical scale of the same axis (the
/// noise sigma beside its multiplier).
struct AxisRow {
  std::string caption;
  double per_unit = 1.0;
  std::string unit;
};

struct LinePlot {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::string x_prefix;  ///< before each x tick value ("×" for multipliers).
  std::vector<AxisRow> x_rows;
  std::vector<PlotSeries> series;
  bool y_from_zero = true;   ///< the y axis includes 0.
  double y_fixed_max = 0.0;  ///< when > 0, the y axis includes it (1 for rates).
  std::string band_label;    ///< legend text for the shaded bands ("95 % CI"), if any.
  int data_width = 440;      ///< of the data area.
  int data_height = 280;
};

/// An axis-aligned box in SVG units.
struct PlotBox {
  double x = 0.0, y = 0.0, width = 0.0, height = 0.0;
  bool intersects(const PlotBox& o) const;
  bool contains(double px, double py) const;
};

/// Where svgLinePlot put things, for tests and image maps.
struct PlotGeometry {
  double width = 0.0, height = 0.0;  ///< of the picture.
  PlotBox data;                      ///< the data area (inside the axes).
  PlotBox legend;                    ///< the legend's box (empty when no series).
  std::vector<double> x_ticks, y_ticks;
};

/// The SVG of `plot` (an <svg> element with an XML declaration). Every point, curve segment
/// and band lies inside geometry->data, and the legend box right of it. Elements carry classes
/// for machines: "data-area", "legend", "series" (polyline, one per series with >= 2 points),
/// "point" (circle), "band" (polygon), "x-tick", "y-tick" (text).
std::string svgLinePlot(const LinePlot& plot, PlotGeometry* geometry = nullptr);

/// Writes `svg` to `path`; throws InputError naming the path when it cannot.
void writeTextFile(const std::string& path, const std::string& svg);

}  // namespace navbridge::bridge
