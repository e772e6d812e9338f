#include "bridge/report/plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numeric>

#include "bridge/report/report.h"
#include "sim/core/error.h"

namespace navbridge::bridge {

namespace {

// The decimals a step of mantissa m x 10^e needs.
int stepDecimals(double mantissa, int exponent) {
  return std::max(0, -exponent + (mantissa == 2.5 ? 1 : 0));
}

double roundTo(double v, int decimals) {
  const double scale = std::pow(10.0, decimals);
  const double r = std::round(v * scale) / scale;
  return r == 0.0 ? 0.0 : r;  // no -0
}

// Width of `text` at `font_px` in a sans-serif font, over-estimated (UTF-8 continuation bytes
// are not characters).
double textWidth(const std::string& text, double font_px) {
  int chars = 0;
  for (unsigned char c : text)
    if ((c & 0xC0) != 0x80) ++chars;
  return 0.62 * font_px * chars;
}

std::string num(double v) { return fmt::format("{:.1f}", v); }

}  // namespace

std::vector<double> niceTicks(double lo, double hi, int max_ticks) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0.0, 1.0};
  if (lo > hi) std::swap(lo, hi);
  if (hi - lo <= 1e-12 * std::max(1.0, std::abs(hi))) {
    lo -= 0.5;
    hi += 0.5;
  }
  // A range across 0 needs a tick on each side of it and one at it.
  const int n = std::max(max_ticks, lo < 0.0 && hi > 0.0 ? 3 : 2);
  const double raw = (hi - lo) / (n - 1);
  const double tol = 1e-9 * (hi - lo);
  const int e0 = static_cast<int>(std::floor(std::log10(raw))) - 1;
  static const double kMantissas[] = {1.0, 2.0, 2.5, 5.0};
  for (int e = e0;; ++e) {
    for (double m : kMantissas) {
      const double step = m * std::pow(10.0, e);
      const double first = std::floor((lo + tol) / step);
      const double last = std::ceil((hi - tol) / step);
      if (last - first + 1.0 > n) continue;
      const int d = stepDecimals(m, e);
      std::vector<double> ticks;
      for (double i = first; i <= last + 0.5; i += 1.0) ticks.push_back(roundTo(i * step, d));
      return ticks;
    }
  }
}

double tickStep(const std::vector<double>& ticks) {
  return ticks.size() >= 2 ? ticks[1] - ticks[0] : 1.0;
}

std::string tickText(double value, double step) {
  step = std::abs(step);
  if (!std::isfinite(value)) return "-";
  if (std::abs(value) >= 1e6 || (step > 0.0 && step < 1e-6)) return fmt::format("{:g}", value);
  int d = 0;
  while (d < 6 && step > 0.0 &&
         std::abs(step * std::pow(10.0, d) - std::round(step * std::pow(10.0, d))) >
             1e-6 * step * std::pow(10.0, d))
    ++d;
  const double v = roundTo(value, d);
  return fmt::format("{:.{}f}", v, d);
}

bool PlotBox::intersects(const PlotBox& o) const {
  return x < o.x + o.width && o.x < x + width && y < o.y + o.height && o.y < y + height;
}

bool PlotBox::contains(double px, double py) const {
  return px >= x && px <= x + width && py >= y && py <= y + height;
}

std::string svgLinePlot(const LinePlot& plot, PlotGeometry* geometry) {
  const double font = 12.0, small = 11.0, row_h = 15.0;
  // Data ranges.
  double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
  double y_min = x_min, y_max = -x_min;
  bool any_band = false;
  for (const PlotSeries& s : plot.series) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i])) continue;
      x_min = std::min(x_min, s.x[i]);
      x_max = std::max(x_max, s.x[i]);
      for (const std::vector<double>* v : {&s.y, &s.lo, &s.hi}) {
        if (i < v->size() && std::isfinite((*v)[i])) {
          y_min = std::min(y_min, (*v)[i]);
          y_max = std::max(y_max, (*v)[i]);
        }
      }
      if (i < s.lo.size() && i < s.hi.size() && std::isfinite(s.lo[i]) && std::isfinite(s.hi[i]))
        any_band = true;
    }
  }
  if (!std::isfinite(x_min)) x_min = 0.0, x_max = 1.0;
  if (!std::isfinite(y_min)) y_min = 0.0, y_max = 1.0;
  if (plot.y_from_zero) y_min = std::min(y_min, 0.0), y_max = std::max(y_max, 0.0);
  if (plot.y_fixed_max > 0.0) y_max = std::max(y_max, plot.y_fixed_max);
  const std::vector<double> y_ticks = niceTicks(y_min, y_max, 6);
  const double y_step = tickStep(y_ticks);

  // x ticks: as many as fit with the widest label of any row.
  const double W = plot.data_width, H = plot.data_height;
  auto x_label_rows = [&](double v, double step) {
    std::vector<std::string> rows = {plot.x_prefix + tickText(v, step)};
    for (const AxisRow& r : plot.x_rows) {
      const double pv = v * r.per_unit;
      // "0.4 m", "10 %", but "10°" and "9.2°/m".
      const bool tight = r.unit.empty() || r.unit.rfind("°", 0) == 0;
      rows.push_back(tickText(pv, step * r.per_unit) + (tight ? "" : " ") + r.unit);
    }
    return rows;
  };
  std::vector<double> x_ticks;
  for (int n = 6; n >= 2; --n) {
    x_ticks = niceTicks(x_min, x_max, n);
    double widest = 0.0;
    for (double t : x_ticks)
      for (const auto& text : x_label_rows(t, tickStep(x_ticks)))
        widest = std::max(widest, textWidth(text, small));
    if (static_cast<double>(x_ticks.size()) * (widest + 10.0) <= W) break;
  }
  const double x_step = tickStep(x_ticks);

  // Margins: the y label (rotated), the y tick labels, the captions of the x rows.
  double y_tick_w = 0.0;
  for (double t : y_ticks) y_tick_w = std::max(y_tick_w, textWidth(tickText(t, y_step), small));
  double caption_w = textWidth(plot.x_prefix.empty() ? "" : "multiplier", small);
  for (const AxisRow& r : plot.x_rows) caption_w = std::max(caption_w, textWidth(r.caption, small));
  const double left = std::max(28.0 + y_tick_w + 8.0, caption_w + 16.0);
  const double top = 34.0;
  PlotBox data{left, top, W, H};
  const double pad_x = 12.0, pad_y = 8.0;
  const double x0 = x_ticks.front(), x1 = x_ticks.back();
  const double y0 = y_ticks.front(), y1 = y_ticks.back();
  auto px = [&](double x) { return data.x + pad_x + (W - 2 * pad_x) * (x - x0) / (x1 - x0); };
  auto py = [&](double y) { return data.y + H - pad_y - (H - 2 * pad_y) * (y - y0) / (y1 - y0); };

  const std::size_t rows = 1 + plot.x_rows.size();
  const double axis_bottom = data.y + H + 6.0 + row_h * static_cast<double>(rows);
  const double x_label_y = axis_bottom + 18.0;

  // Legend right of the data area.
  PlotBox legend;
  const bool show_band = any_band && !plot.band_label.empty();
  const std::size_t entries = plot.series.size() + (show_band ? 1 : 0);
  if (entries > 0) {
    double widest = show_band ? textWidth(plot.band_label, font) : 0.0;
    for (const PlotSeries& s : plot.series) widest = std::max(widest, textWidth(s.name, font));
    legend = {data.x + W + 18.0, data.y, 10.0 + 28.0 + 6.0 + widest + 10.0,
              8.0 + 18.0 * static_cast<double>(entries) + 4.0};
  }
  const double width = std::max(entries > 0 ? legend.x + legend.width + 10.0 : data.x + W + 16.0,
                                textWidth(plot.title, 14.0) + 20.0);
  const double height = std::max(x_label_y + 12.0, legend.y + legend.height + 10.0);

  std::string svg = fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" "
      "viewBox=\"0 0 {0} {1}\" font-family=\"DejaVu Sans, Arial, sans-serif\" "
      "font-size=\"{2}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      num(width), num(height), num(small));
  svg += fmt::format("<text x=\"{}\" y=\"20\" font-size=\"14\" font-weight=\"bold\">{}</text>\n",
                     num(data.x), htmlEscape(plot.title));
  // Grid and ticks.
  for (double t : y_ticks) {
    const double y = py(t);
    svg += fmt::format(
        "<line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"#e4e4e4\"/>\n"
        "<text class=\"y-tick\" x=\"{3}\" y=\"{4}\" text-anchor=\"end\">{5}</text>\n",
        num(data.x), num(y), num(data.x + W), num(data.x - 6.0), num(y + 4.0),
        htmlEscape(tickText(t, y_step)));
  }
  for (double t : x_ticks) {
    const double x = px(t);
    svg += fmt::format(
        "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#f0f0f0\"/>\n"
        "<line x1=\"{0}\" y1=\"{2}\" x2=\"{0}\" y2=\"{3}\" stroke=\"#555\"/>\n",
        num(x), num(data.y), num(data.y + H), num(data.y + H + 4.0));
    const auto labels = x_label_rows(t, x_step);
    for (std::size_t r = 0; r < labels.size(); ++r) {
      svg += fmt::format(
          "<text class=\"x-tick\" x=\"{}\" y=\"{}\" text-anchor=\"middle\"{}>{}</text>\n", num(x),
          num(data.y + H + 6.0 + row_h * static_cast<double>(r + 1) - 3.0),
          r > 0 ? " fill=\"#555\"" : "", htmlEscape(labels[r]));
    }
  }
  // Captions of the tick rows, left of the axis.
  if (!plot.x_rows.empty()) {
    std::vector<std::string> captions = {plot.x_prefix.empty() ? "" : "multiplier"};
    for (const AxisRow& r : plot.x_rows) captions.push_back(r.caption);
    for (std::size_t r = 0; r < captions.size(); ++r) {
      svg += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"end\" fill=\"#555\">{}</text>\n",
                         num(data.x - 8.0),
                         num(data.y + H + 6.0 + row_h * static_cast<double>(r + 1) - 3.0),
                         htmlEscape(captions[r]));
    }
  }
  svg += fmt::format(
      "<rect class=\"data-area\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" "
      "stroke=\"#888\"/>\n",
      num(data.x), num(data.y), num(W), num(H));
  svg += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"{}\">{}</text>\n",
                     num(data.x + W / 2), num(x_label_y), num(font), htmlEscape(plot.x_label));
  const double yl_x = 14.0, yl_y = data.y + H / 2;
  svg += fmt::format(
      "<text x=\"{0}\" y=\"{1}\" text-anchor=\"middle\" font-size=\"{2}\" "
      "transform=\"rotate(-90 {0} {1})\">{3}</text>\n",
      num(yl_x), num(yl_y), num(font), htmlEscape(plot.y_label));

  // Bands, then curves, then points, each series in x order.
  auto order = [](const PlotSeries& s) {
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
      if (std::isfinite(s.x[i])) idx.push_back(i);
    std::stable_sort(idx.begin(), idx.end(),
                     [&](std::size_t a, std::size_t b) { return s.x[a] < s.x[b]; });
    return idx;
  };
  for (const PlotSeries& s : plot.series) {
    std::vector<std::size_t> band;
    for (std::size_t i : order(s))
      if (i < s.lo.size() && i < s.hi.size() && std::isfinite(s.lo[i]) && std::isfinite(s.hi[i]))
        band.push_back(i);
    if (band.empty()) continue;
    std::string pts;
    for (std::size_t i : band) pts += num(px(s.x[i])) + "," + num(py(s.hi[i])) + " ";
    for (auto it = band.rbegin(); it != band.rend(); ++it)
      pts += num(px(s.x[*it])) + "," + num(py(s.lo[*it])) + " ";
    if (band.size() == 1) {
      // One point: a short vertical bar stands for its interval.
      const std::size_t i = band.front();
      pts = fmt::format("{0},{1} {2},{1} {2},{3} {0},{3}", num(px(s.x[i]) - 3.0), num(py(s.hi[i])),
                        num(px(s.x[i]) + 3.0), num(py(s.lo[i])));
    }
    svg += fmt::format(
        "<polygon class=\"band\" points=\"{}\" fill=\"{}\" fill-opacity=\"0.16\" "
        "stroke=\"none\"/>\n",
        pts, htmlEscape(s.colour));
  }
  for (const PlotSeries& s : plot.series) {
    std::string pts;
    int n = 0;
    for (std::size_t i : order(s)) {
      if (!std::isfinite(s.y[i])) continue;
      pts += (n++ ? " " : "") + num(px(s.x[i])) + "," + num(py(s.y[i]));
    }
    if (n >= 2) {
      svg += fmt::format(
          "<polyline class=\"series\" points=\"{}\" fill=\"none\" stroke=\"{}\" "
          "stroke-width=\"2\"{}/>\n",
          pts, htmlEscape(s.colour), s.dashed ? " stroke-dasharray=\"6 4\"" : "");
    }
    for (std::size_t i : order(s)) {
      if (!std::isfinite(s.y[i])) continue;
      svg += fmt::format(
          "<circle class=\"point\" cx=\"{}\" cy=\"{}\" r=\"3.5\" fill=\"{}\" stroke=\"{}\" "
          "stroke-width=\"1.5\"/>\n",
          num(px(s.x[i])), num(py(s.y[i])), s.dashed ? "white" : htmlEscape(s.colour),
          htmlEscape(s.colour));
    }
  }

  // Legend.
  if (entries > 0) {
    svg += fmt::format(
        "<rect class=\"legend\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"white\" "
        "stroke=\"#bbb\"/>\n",
        num(legend.x), num(legend.y), num(legend.width), num(legend.height));
    double y = legend.y + 8.0 + 9.0;
    const double lx = legend.x + 10.0;
    for (const PlotSeries& s : plot.series) {
      svg += fmt::format(
          "<line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"{3}\" "
          "stroke-width=\"2\"{4}/>\n"
          "<circle cx=\"{5}\" cy=\"{1}\" r=\"3.5\" fill=\"{6}\" stroke=\"{3}\" "
          "stroke-width=\"1.5\"/>\n"
          "<text x=\"{7}\" y=\"{8}\" font-size=\"{9}\">{10}</text>\n",
          num(lx), num(y), num(lx + 28.0), htmlEscape(s.colour),
          s.dashed ? " stroke-dasharray=\"6 4\"" : "", num(lx + 14.0),
          s.dashed ? "white" : htmlEscape(s.colour), num(lx + 34.0), num(y + 4.0), num(font),
          htmlEscape(s.name));
      y += 18.0;
    }
    if (show_band) {
      svg += fmt::format(
          "<rect x=\"{}\" y=\"{}\" width=\"28\" height=\"10\" fill=\"#555\" "
          "fill-opacity=\"0.16\"/>\n"
          "<text x=\"{}\" y=\"{}\" font-size=\"{}\">{}</text>\n",
          num(lx), num(y - 5.0), num(lx + 34.0), num(y + 4.0), num(font),
          htmlEscape(plot.band_label));
    }
  }
  svg += "</svg>\n";
  if (geometry != nullptr) {
    geometry->width = width;
    geometry->height = height;
    geometry->data = data;
    geometry->legend = legend;
    geometry->x_ticks = x_ticks;
    geometry->y_ticks = y_ticks;
  }
  return svg;
}

void writeTextFile(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  f.close();
  if (!f) throw InputError(path, "", "cannot write the file");
}

}  // namespace navbridge::bridge
