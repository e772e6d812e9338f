#include "bridge/report/plot.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <regex>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "tests/common/chromium.h"
#include "tests/common/run_command.h"

namespace navbridge::bridge {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

// The mantissa of a step (1 <= m < 10).
double mantissa(double step) { return step / std::pow(10.0, std::floor(std::log10(step) + 1e-9)); }

bool niceMantissa(double m) {
  for (double n : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (std::abs(m - n) < 1e-6) return true;
  return false;
}

TEST(NiceTicks, KnownRanges) {
  EXPECT_THAT(niceTicks(0.0, 1.0, 6), ElementsAre(0.0, 0.2, 0.4, 0.6, 0.8, 1.0));
  // The old plot's y ticks were 9.76 / 13.02 / 16.27: now multiples of 2.
  EXPECT_THAT(niceTicks(9.76, 16.27, 6), ElementsAre(8.0, 10.0, 12.0, 14.0, 16.0, 18.0));
  EXPECT_THAT(niceTicks(0.0, 4.0, 9), ElementsAre(0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0));
  EXPECT_THAT(niceTicks(0.0, 10.0, 5), ElementsAre(0.0, 2.5, 5.0, 7.5, 10.0));
  // Rounded to the step's decimals: exactly 0.3, not 0.30000000000000004.
  const std::vector<double> t = niceTicks(0.0, 0.35, 5);
  ASSERT_EQ(t.size(), 5u);
  EXPECT_EQ(t[3], 0.3);
  // Degenerate and reversed ranges.
  const std::vector<double> one = niceTicks(1.0, 1.0, 6);
  EXPECT_LE(one.size(), 6u);
  EXPECT_LT(one.front(), 1.0);
  EXPECT_GT(one.back(), 1.0);
  EXPECT_EQ(niceTicks(5.0, 1.0, 6), niceTicks(1.0, 5.0, 6));
  EXPECT_THAT(niceTicks(NAN, 1.0, 6), ElementsAre(0.0, 1.0));
}

TEST(NiceTicks, EveryTickIsAMultipleOfANiceStepCoveringTheRangeWithTheFinestStep) {
  std::mt19937_64 rng(27);
  std::uniform_real_distribution<double> exp10(-4.0, 5.0), unit(0.0, 1.0);
  for (int trial = 0; trial < 3000; ++trial) {
    const double scale = std::pow(10.0, exp10(rng));
    const double lo = (unit(rng) - 0.3) * scale;
    const double hi = lo + unit(rng) * scale + 1e-3 * scale;
    const int max_ticks = 2 + static_cast<int>(unit(rng) * 9);
    SCOPED_TRACE(::testing::Message() << "lo " << lo << " hi " << hi << " max " << max_ticks);
    const std::vector<double> t = niceTicks(lo, hi, max_ticks);
    ASSERT_GE(t.size(), 2u);
    const int allowed = lo < 0.0 && hi > 0.0 ? std::max(max_ticks, 3) : max_ticks;
    ASSERT_LE(t.size(), static_cast<std::size_t>(allowed));
    EXPECT_LE(t.front(), lo + 1e-9 * scale);
    EXPECT_GE(t.back(), hi - 1e-9 * scale);
    const double step = tickStep(t);
    EXPECT_TRUE(niceMantissa(mantissa(step))) << "step " << step;
    for (std::size_t i = 0; i < t.size(); ++i) {
      EXPECT_NEAR(t[i] / step, std::round(t[i] / step), 1e-6) << "tick " << t[i];
      if (i > 0) {
        EXPECT_NEAR(t[i] - t[i - 1], step, 1e-9 * step);
      }
    }
    // The next finer nice step would need more than max_ticks ticks.
    const double m = std::round(mantissa(step) * 10.0) / 10.0;
    const double e = step / m;
    const double finer =
        m == 1.0 ? 5.0 * e / 10.0 : (m == 2.0 ? e : (m == 2.5 ? 2.0 * e : 2.5 * e));
    const double tol = 1e-9 * (hi - lo);
    const double n = std::ceil((hi - tol) / finer) - std::floor((lo + tol) / finer) + 1.0;
    EXPECT_GT(n, allowed) << "finer step " << finer << " also fits";
  }
}

TEST(NiceTicks, TickTextHasTheStepsDecimals) {
  EXPECT_EQ(tickText(0.3, 0.1), "0.3");
  EXPECT_EQ(tickText(0.25, 0.25), "0.25");
  EXPECT_EQ(tickText(2.5, 2.5), "2.5");
  EXPECT_EQ(tickText(1250.0, 250.0), "1250");
  EXPECT_EQ(tickText(-0.0, 0.5), "0.0");
  EXPECT_EQ(tickText(4.0, 1.0), "4");
}

// The numbers of attribute `name` in `tag`.
double attr(const std::string& tag, const std::string& name) {
  std::smatch m;
  const std::regex re(" " + name + "=\"([-0-9.e]+)\"");
  if (!std::regex_search(tag, m, re)) ADD_FAILURE() << "no " << name << " in " << tag;
  return std::stod(m[1]);
}

std::vector<std::string> tagsOfClass(const std::string& svg, const std::string& cls) {
  std::vector<std::string> out;
  const std::regex re("<[a-z]+ class=\"" + cls + "\"[^>]*>");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), re); it != std::sregex_iterator();
       ++it)
    out.push_back(it->str());
  return out;
}

std::vector<std::pair<double, double>> pointsOf(const std::string& tag) {
  std::smatch m;
  EXPECT_TRUE(std::regex_search(tag, m, std::regex("points=\"([^\"]*)\"")));
  std::vector<std::pair<double, double>> out;
  const std::string text = m[1];
  const std::regex pt("([-0-9.]+),([-0-9.]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), pt); it != std::sregex_iterator();
       ++it)
    out.emplace_back(std::stod((*it)[1]), std::stod((*it)[2]));
  return out;
}

PlotBox boxOf(const std::string& tag) {
  return {attr(tag, "x"), attr(tag, "y"), attr(tag, "width"), attr(tag, "height")};
}

// A plot whose curves reach the top right corner, where a legend drawn inside would cover them.
LinePlot cornerPlot(int series) {
  LinePlot p;
  p.title = "Success rate vs localisation noise";
  p.x_label = "localisation noise";
  p.y_label = "success rate";
  p.x_prefix = "×";
  p.x_rows = {{"σ x,y", 0.2, "m"}, {"σ yaw", 5.0, "°"}};
  p.y_fixed_max = 1.0;
  p.band_label = "95 % interval";
  for (int s = 0; s < series; ++s) {
    PlotSeries ps;
    ps.name = "physics/robot-with-a-long-name-" + std::to_string(s) + " continuous";
    ps.dashed = s % 2 == 1;
    ps.x = {0.0, 0.5, 1.0, 2.0, 4.0};
    ps.y = {1.0, 1.0 - 0.01 * s, 0.9, 0.7 + 0.05 * s, 1.0};
    for (double y : ps.y) {
      ps.lo.push_back(std::max(0.0, y - 0.08));
      ps.hi.push_back(std::min(1.0, y + 0.08));
    }
    p.series.push_back(ps);
  }
  return p;
}

TEST(SvgLinePlot, TheLegendIsOutsideTheDataAndCoversNoPointCurveOrBand) {
  for (int n : {1, 2, 8}) {
    SCOPED_TRACE(n);
    PlotGeometry g;
    const std::string svg = svgLinePlot(cornerPlot(n), &g);
    const auto legend_tags = tagsOfClass(svg, "legend");
    const auto data_tags = tagsOfClass(svg, "data-area");
    ASSERT_EQ(legend_tags.size(), 1u);
    ASSERT_EQ(data_tags.size(), 1u);
    const PlotBox legend = boxOf(legend_tags[0]);
    const PlotBox data = boxOf(data_tags[0]);
    EXPECT_FALSE(legend.intersects(data));
    // The legend is inside the picture.
    EXPECT_LE(legend.x + legend.width, attr(svg.substr(svg.find("<svg")), "width"));
    EXPECT_LE(legend.y + legend.height, attr(svg.substr(svg.find("<svg")), "height"));
    const auto points = tagsOfClass(svg, "point");
    EXPECT_EQ(points.size(), 5u * static_cast<std::size_t>(n));
    for (const auto& c : points) {
      const double x = attr(c, "cx"), y = attr(c, "cy"), r = attr(c, "r");
      EXPECT_TRUE(data.contains(x - r, y - r) && data.contains(x + r, y + r)) << c;
      EXPECT_FALSE(legend.intersects({x - r, y - r, 2 * r, 2 * r})) << c;
    }
    std::vector<std::string> lines = tagsOfClass(svg, "series");
    EXPECT_EQ(lines.size(), static_cast<std::size_t>(n));
    for (const auto& b : tagsOfClass(svg, "band")) lines.push_back(b);
    EXPECT_EQ(lines.size(), 2u * static_cast<std::size_t>(n));
    for (const auto& l : lines) {
      const auto pts = pointsOf(l);
      ASSERT_GE(pts.size(), 2u);
      for (std::size_t i = 0; i < pts.size(); ++i) {
        EXPECT_TRUE(data.contains(pts[i].first, pts[i].second)) << l;
        // Every segment (and a band's closing edge), sampled finely, misses the legend.
        const auto& a = pts[i];
        const auto& b = pts[(i + 1) % pts.size()];
        for (int k = 0; k <= 200; ++k) {
          const double t = k / 200.0;
          EXPECT_FALSE(legend.contains(a.first + t * (b.first - a.first),
                                       a.second + t * (b.second - a.second)))
              << l;
        }
      }
    }
    EXPECT_EQ(g.legend.x, legend.x);
    EXPECT_EQ(g.data.width, data.width);
  }
}

// `svg` drawn by headless Chromium at 1:1 (a PNG read back, BGR); empty when Chromium is not
// installed.
cv::Mat rasterise(const std::string& svg, const std::string& stem, double width, double height) {
  const std::string browser = navbridge::testing::chromiumBrowser();
  if (browser.empty()) return {};
  const auto dir = std::filesystem::temp_directory_path() / ("navbridge_plot_" + stem);
  std::filesystem::create_directories(dir);
  const std::string file = (dir / "plot.svg").string();
  const std::string png = (dir / "plot.png").string();
  writeTextFile(file, svg);
  const auto r = navbridge::testing::runCommand(
      browser + " --headless --no-sandbox --disable-gpu --force-device-scale-factor=1 " +
      "--hide-scrollbars --window-size=" + std::to_string(static_cast<int>(width) + 20) + "," +
      std::to_string(static_cast<int>(height) + 20) +
      " --screenshot=" + navbridge::testing::shellQuote(png) + " " +
      navbridge::testing::shellQuote("file://" + file) + " >/dev/null 2>&1");
  EXPECT_EQ(r.status, 0) << r.output;
  cv::Mat out = cv::imread(png, cv::IMREAD_COLOR);
  std::filesystem::remove_all(dir);
  return out;
}

// By pixel, as a browser draws it: the legend changes no pixel outside its box, and without the
// legend nothing at all is drawn where its box is (no curve, band, point, axis or label).
TEST(SvgLinePlot, ByPixelTheLegendCoversNothingAndNothingIsUnderIt) {
  PlotGeometry g;
  const std::string svg = svgLinePlot(cornerPlot(8), &g);
  const std::string bare_svg = svg.substr(0, svg.find("<rect class=\"legend\"")) + "</svg>\n";
  const cv::Mat full = rasterise(svg, "full", g.width, g.height);
  if (full.empty()) GTEST_SKIP() << "chromium is not installed (scripts/test installs it)";
  const cv::Mat bare = rasterise(bare_svg, "bare", g.width, g.height);
  ASSERT_EQ(full.size(), bare.size());
  ASSERT_GE(full.cols, static_cast<int>(g.width));
  const PlotBox& box = g.legend;
  int inside = 0;
  int differing_inside = 0;
  for (int y = 0; y < full.rows; ++y) {
    for (int x = 0; x < full.cols; ++x) {
      const bool in_box = box.contains(x + 0.5, y + 0.5);
      // The box's 1 px border, antialiased, reaches the pixels around it.
      const bool near_box = x + 2 >= box.x && x <= box.x + box.width + 2 && y + 2 >= box.y &&
                            y <= box.y + box.height + 2;
      const cv::Vec3b a = full.at<cv::Vec3b>(y, x);
      const cv::Vec3b b = bare.at<cv::Vec3b>(y, x);
      if (!near_box) {
        ASSERT_EQ(a, b) << "the legend changed pixel (" << x << ", " << y << ")";
      }
      if (in_box) {
        ++inside;
        ASSERT_EQ(b, cv::Vec3b(255, 255, 255))
            << "something is drawn under the legend at (" << x << ", " << y << ")";
        differing_inside += a != b ? 1 : 0;
      }
    }
  }
  EXPECT_GT(inside, 1000);
  EXPECT_GT(differing_inside, 200);  // the legend itself is drawn there
}

TEST(SvgLinePlot, TicksAreNiceAndTheXAxisShowsThePhysicalScale) {
  PlotGeometry g;
  const std::string svg = svgLinePlot(cornerPlot(2), &g);
  std::vector<double> ys;
  for (const auto& t : tagsOfClass(svg, "y-tick")) {
    const auto at = svg.find(t) + t.size();
    ys.push_back(std::stod(svg.substr(at, svg.find('<', at) - at)));
  }
  EXPECT_THAT(ys, ElementsAre(0.0, 0.2, 0.4, 0.6, 0.8, 1.0));
  EXPECT_EQ(g.y_ticks, ys);
  const double step = tickStep(g.x_ticks);
  EXPECT_TRUE(niceMantissa(mantissa(step)));
  EXPECT_EQ(g.x_ticks.front(), 0.0);
  EXPECT_EQ(g.x_ticks.back(), 4.0);
  // The multiplier row and the two physical rows, with their captions.
  EXPECT_THAT(svg, HasSubstr(">×2</text>"));
  EXPECT_THAT(svg, HasSubstr(">0.4 m</text>"));
  EXPECT_THAT(svg, HasSubstr(">10°</text>"));
  EXPECT_THAT(svg, HasSubstr(">σ x,y</text>"));
  EXPECT_THAT(svg, HasSubstr("stroke-dasharray"));  // the dashed series
  EXPECT_THAT(svg, HasSubstr(">95 % interval</text>"));
  // Text is escaped.
  LinePlot p = cornerPlot(1);
  p.series[0].name = "a<b & c";
  EXPECT_THAT(svgLinePlot(p), HasSubstr("a&lt;b &amp; c"));
}

TEST(SvgLinePlot, NonFiniteValuesAreLeftOutAndRatesStartAtZero) {
  LinePlot p;
  PlotSeries s;
  s.x = {0.0, 1.0, 2.0};
  s.y = {3.0, NAN, 5.0};
  p.series = {s};
  PlotGeometry g;
  const std::string svg = svgLinePlot(p, &g);
  EXPECT_EQ(tagsOfClass(svg, "point").size(), 2u);
  EXPECT_EQ(tagsOfClass(svg, "band").size(), 0u);
  EXPECT_EQ(g.y_ticks.front(), 0.0);
  EXPECT_GE(g.y_ticks.back(), 5.0);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
}

}  // namespace
}  // namespace navbridge::bridge
