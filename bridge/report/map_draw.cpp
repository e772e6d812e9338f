// TopDownMap: the panels, the sliced mesh, the graph and the episode, the legend and the PNG.

#include "bridge/report/map.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "sim/core/error.h"

namespace navbridge::bridge {

namespace {

constexpr int kHeaderPx = 34;
constexpr int kPanelTitlePx = 24;
constexpr int kLegendPx = 300;
constexpr int kShift = 4;  // fixed-point bits of polygon vertices
constexpr double kLevelBelowM = 0.5;
constexpr double kCropMarginM = 1.0;  // around a cropped episode: room for the scale bar

cv::Scalar bgr(const Rgb& c) { return cv::Scalar(c[2], c[1], c[0]); }

// Sutherland-Hodgman clipping of a polygon to z >= lo and z <= hi.
std::vector<Eigen::Vector3d> clipZ(std::vector<Eigen::Vector3d> poly, double lo, double hi) {
  auto clip = [](const std::vector<Eigen::Vector3d>& in, double bound, bool keep_above) {
    std::vector<Eigen::Vector3d> out;
    const std::size_t n = in.size();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d& a = in[i];
      const Eigen::Vector3d& b = in[(i + 1) % n];
      const bool ina = keep_above ? a.z() >= bound : a.z() <= bound;
      const bool inb = keep_above ? b.z() >= bound : b.z() <= bound;
      if (ina) out.push_back(a);
      if (ina != inb) {
        const double t = (bound - a.z()) / (b.z() - a.z());
        out.push_back(a + (b - a) * t);
      }
    }
    return out;
  };
  poly = clip(poly, lo, true);
  if (poly.size() < 3) return {};
  poly = clip(poly, hi, false);
  if (poly.size() < 3) return {};
  return poly;
}

}  // namespace

struct TopDownMap::Impl {
  MapOptions options;
  std::string world_name;
  std::vector<MapLevel> all_levels;
  std::vector<MapLevel> levels;
  Eigen::AlignedBox2d box;
  double px_per_m = 1.0;
  int panel_w = 0;
  int panel_h = 0;                                       // map area, without the panel title
  cv::Mat canvas;                                        // BGR
  std::vector<std::pair<std::string, Rgb>> legend_fill;  // swatches: areas
  std::vector<std::pair<std::string, Rgb>> legend_line;  // swatches: lines
  std::vector<std::pair<std::string, Rgb>> legend_dot;   // swatches: markers
  std::vector<std::pair<std::string, Rgb>> legend_dash;  // swatches: dashed lines
  std::vector<std::string> notes;
  // Labels are placed and drawn when the picture is finished, most important first, so that a
  // failed move's label is never crowded out by the furniture's.
  struct PendingLabel {
    int priority = 0;  // lower first
    int panel = 0;
    cv::Point2d at;  // wanted centre, picture pixels
    std::string text;
    double scale = 0.4;
    Rgb colour{0, 0, 0};
  };
  std::vector<PendingLabel> pending_labels;
  std::vector<cv::Rect> keep_out;  // markers no label may cover
  // The finished picture, made when first asked for after a change (at() reads it per pixel).
  mutable cv::Mat finished_cache;
  const cv::Mat& picture() const {
    if (finished_cache.empty()) finished_cache = finished();
    return finished_cache;
  }

  cv::Point2d px(int panel, const Eigen::Vector2d& xy) const {
    return {static_cast<double>(panel * panel_w) + (xy.x() - box.min().x()) * px_per_m,
            static_cast<double>(kHeaderPx + kPanelTitlePx) + (box.max().y() - xy.y()) * px_per_m};
  }
  cv::Point fixed(const cv::Point2d& p) const {
    return {static_cast<int>(std::lround(p.x * (1 << kShift))),
            static_cast<int>(std::lround(p.y * (1 << kShift)))};
  }
  // Storey of height z among all storeys of the world.
  int worldLevelOf(double z) const {
    int k = 0;
    for (std::size_t i = 0; i < all_levels.size(); ++i) {
      if (z >= all_levels[i].floor_z - kLevelBelowM) k = static_cast<int>(i);
    }
    return k;
  }
  int panelOf(double z) const {
    const int k = worldLevelOf(z);
    for (std::size_t i = 0; i < levels.size(); ++i) {
      if (levels[i].index == all_levels[static_cast<std::size_t>(k)].index)
        return static_cast<int>(i);
    }
    return -1;
  }
  void segment(int p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Rgb& colour,
               int thickness) {
    // Drawn into the panel's view, so that a segment is clipped to its panel.
    cv::Mat roi = panelRoi(p);
    const cv::Point2d o(p * panel_w, kHeaderPx + kPanelTitlePx);
    cv::line(roi, fixed(px(p, a.head<2>()) - o), fixed(px(p, b.head<2>()) - o), bgr(colour),
             thickness, cv::LINE_AA, kShift);
  }
  void polyline(const std::vector<Eigen::Vector3d>& pts, const Rgb& colour, int thickness) {
    for (std::size_t i = 1; i < pts.size(); ++i) {
      const int pa = panelOf(pts[i - 1].z());
      const int pb = panelOf(pts[i].z());
      if (pa >= 0) segment(pa, pts[i - 1], pts[i], colour, thickness);
      if (pb >= 0 && pb != pa) segment(pb, pts[i - 1], pts[i], colour, thickness);
    }
  }
  cv::Mat panelRoi(int p) {
    return canvas(cv::Rect(p * panel_w, kHeaderPx + kPanelTitlePx, panel_w, panel_h));
  }
  void marker(const Eigen::Vector3d& p_W, int radius, const Rgb& fill, const Rgb& edge,
              const std::string& letter) {
    const int p = panelOf(p_W.z());
    if (p < 0) return;
    cv::Mat roi = panelRoi(p);
    const cv::Point2d c = px(p, p_W.head<2>()) - offset(p);
    cv::circle(roi, fixed(c), radius << kShift, bgr(fill), cv::FILLED, cv::LINE_AA, kShift);
    cv::circle(roi, fixed(c), radius << kShift, bgr(edge), 1, cv::LINE_AA, kShift);
    keepOut(c + offset(p), radius + 1);
    if (!letter.empty()) {
      int base = 0;
      const cv::Size s = cv::getTextSize(letter, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &base);
      cv::putText(roi, letter,
                  cv::Point(static_cast<int>(std::lround(c.x)) - s.width / 2,
                            static_cast<int>(std::lround(c.y)) + s.height / 2),
                  cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
  }
  cv::Point2d offset(int p) const { return cv::Point2d(p * panel_w, kHeaderPx + kPanelTitlePx); }
  void label(int p, const cv::Point2d& at, const std::string& text, double scale, const Rgb& colour,
             int priority) {
    pending_labels.push_back({priority, p, at, text, scale, colour});
  }
  void keepOut(const cv::Point2d& centre, int half) {
    keep_out.emplace_back(static_cast<int>(std::floor(centre.x)) - half,
                          static_cast<int>(std::floor(centre.y)) - half, 2 * half + 2,
                          2 * half + 2);
  }
  // The scale bar's length in metres: the first of 1, 2, 5, ... m at least 70 pixels long.
  double scaleBarM() const {
    double bar_m = 1.0;
    for (double c : {1.0, 2.0, 5.0, 10.0, 20.0, 50.0}) {
      bar_m = c;
      if (c * px_per_m >= 70.0) break;
    }
    return bar_m;
  }
  cv::Rect scaleBarRect(int p) const {
    const int len = static_cast<int>(std::lround(scaleBarM() * px_per_m));
    return {p * panel_w + 10, kHeaderPx + kPanelTitlePx + panel_h - 20, len + 56, 16};
  }
  struct Placed {
    const PendingLabel* label;
    cv::Rect rect;
  };
  std::vector<Placed> placeLabels(int* skipped) const;
  // A dashed segment: dashes of kDashPx, gaps of kGapPx, starting with a dash at `a`.
  static constexpr double kDashPx = 9.0;
  static constexpr double kGapPx = 6.0;
  void dashed(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Rgb& colour,
              int thickness) {
    const double len_px = (b - a).head<2>().norm() * px_per_m;
    const int pa = panelOf(a.z());
    const int pb = panelOf(b.z());
    for (double s0 = 0.0; s0 < len_px; s0 += kDashPx + kGapPx) {
      const double s1 = std::min(len_px, s0 + kDashPx);
      const Eigen::Vector3d u = a + (b - a) * (s0 / len_px);
      const Eigen::Vector3d v = a + (b - a) * (s1 / len_px);
      if (pa >= 0) segment(pa, u, v, colour, thickness);
      if (pb >= 0 && pb != pa) segment(pb, u, v, colour, thickness);
    }
  }
  void addLegend(std::vector<std::pair<std::string, Rgb>>& list, const std::string& name,
                 const Rgb& c) {
    for (const auto& [n, _] : list) {
      if (n == name) return;
    }
    list.emplace_back(name, c);
  }
  void drawScene(const World& world);
  cv::Mat finished() const;
};

void TopDownMap::Impl::drawScene(const World& world) {
  const sim::Scene& scene = *world.scene;
  bool any_raised = false;
  bool any_object = false;
  for (std::size_t p = 0; p < levels.size(); ++p) {
    const int panel = static_cast<int>(p);
    const MapLevel& lv = levels[p];
    double next_z = std::numeric_limits<double>::infinity();
    for (const auto& l : all_levels) {
      if (l.floor_z > lv.floor_z + 1e-6) next_z = std::min(next_z, l.floor_z);
    }
    const double lo = lv.floor_z + options.slice_bottom_m;
    const double hi = std::min(lv.floor_z + options.slice_top_m, next_z - 0.05);
    cv::Mat roi = panelRoi(panel);
    const cv::Point2d o(panel * panel_w, kHeaderPx + kPanelTitlePx);
    // Three passes so that obstacles stay on top of floors: floor, raised surfaces, obstacles.
    // Before the second, the footprints of the objects of objects.json that reach into the band:
    // a slice through a tall hollow mesh (a fridge, a wardrobe) is only its outline.
    for (int pass = 0; pass < 3; ++pass) {
      if (pass == 1) {
        for (const auto& obj : world.objects) {
          if (obj.center.z() + obj.size.z() / 2.0 < lo || obj.center.z() - obj.size.z() / 2.0 > hi)
            continue;
          const double c = std::cos(obj.yaw);
          const double s = std::sin(obj.yaw);
          std::vector<cv::Point> pts;
          for (const auto& [u, v] : {std::pair{-1.0, -1.0}, {1.0, -1.0}, {1.0, 1.0}, {-1.0, 1.0}}) {
            const double dx = u * obj.size.x() / 2.0;
            const double dy = v * obj.size.y() / 2.0;
            const Eigen::Vector2d q(obj.center.x() + c * dx - s * dy,
                                    obj.center.y() + s * dx + c * dy);
            pts.push_back(fixed(px(panel, q) - o));
          }
          cv::fillConvexPoly(roi, pts, bgr(map_colours::kObject), cv::LINE_8, kShift);
          any_object = true;
        }
      }
      for (std::size_t t = 0; t < scene.triangles.size(); ++t) {
        const Eigen::Vector3i& tri = scene.triangles[t];
        std::vector<Eigen::Vector3d> v = {
            scene.vertices[static_cast<std::size_t>(tri[0])].cast<double>(),
            scene.vertices[static_cast<std::size_t>(tri[1])].cast<double>(),
            scene.vertices[static_cast<std::size_t>(tri[2])].cast<double>()};
        const Eigen::Vector3d n = (v[1] - v[0]).cross(v[2] - v[0]);
        const double nn = n.norm();
        if (nn <= 0.0) continue;
        const double nz = n.z() / nn;
        const double zmin = std::min({v[0].z(), v[1].z(), v[2].z()});
        const double zmax = std::max({v[0].z(), v[1].z(), v[2].z()});
        const bool up = nz > 0.7;
        const int object = scene.triangle_object[t];
        Rgb colour;
        std::vector<Eigen::Vector3d> poly;
        if (pass == 0) {
          // The storey's floor: upward faces near its height.
          if (!up || zmin < lv.floor_z - 0.3 || zmax > lo) continue;
          poly = v;
          colour = map_colours::kFloor;
        } else {
          if (zmax < lo || zmin > hi) continue;
          if ((pass == 1) != (up && object < 0)) continue;
          poly = clipZ(v, lo, hi);
          if (poly.empty()) continue;
          colour = pass == 1 ? map_colours::kRaised
                             : (object >= 0 ? map_colours::kObject : map_colours::kStructure);
          if (pass == 1) any_raised = true;
          if (object >= 0) any_object = true;
        }
        std::vector<cv::Point> pts;
        for (const auto& q : poly) pts.push_back(fixed(px(panel, q.head<2>()) - o));
        cv::fillConvexPoly(roi, pts, bgr(colour), cv::LINE_8, kShift);
        if (pass == 2 && std::abs(nz) < 0.3) {
          // Vertical faces project to lines: draw them so that thin walls show.
          cv::polylines(roi, pts, true,
                        bgr(object >= 0 ? map_colours::kObjectEdge : map_colours::kStructure), 2,
                        cv::LINE_8, kShift);
        }
      }
    }
  }
  addLegend(legend_fill, "floor", map_colours::kFloor);
  addLegend(legend_fill,
            fmt::format("wall / structure ({:.2f}-{:.2f} m)", options.slice_bottom_m,
                        options.slice_top_m),
            map_colours::kStructure);
  if (any_object) addLegend(legend_fill, "object", map_colours::kObject);
  if (any_raised) addLegend(legend_fill, "raised surface (stairs)", map_colours::kRaised);

  if (!options.labels) return;
  for (const auto& r : world.rooms) {
    const int p = panelOf(r.floor_z + 0.01);
    if (p < 0 || levels[static_cast<std::size_t>(p)].index != r.floor) continue;
    const Eigen::Vector2d at(r.box.center().x(), r.box.max().y() - 0.25);
    std::string type = r.type;
    std::replace(type.begin(), type.end(), '_', ' ');
    label(p, px(p, at), type, 0.42, {110, 110, 110}, 2);
  }
  for (const auto& obj : world.objects) {
    const int p = panelOf(obj.center.z() - obj.size.z() / 2.0 + 0.05);
    if (p < 0) continue;
    label(p, px(p, obj.center.head<2>()), obj.label, 0.36, {60, 35, 10}, 3);
  }
}

TopDownMap::TopDownMap(const World& world, const MapOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  // Ranges of the options (docs/reports.md); outside them OpenCV fails on the canvas size.
  if (!(options.px_per_m >= 1.0 && options.px_per_m <= 1000.0)) {
    throw InputError(
        "map", "--px-per-m",
        fmt::format("expected pixels per metre in [1, 1000], got {}", options.px_per_m));
  }
  if (!(options.max_panel_px >= 100 && options.max_panel_px <= 20000)) {
    throw InputError("map", "max_panel_px",
                     fmt::format("expected pixels in [100, 20000], got {}", options.max_panel_px));
  }
  if (!(options.margin_m >= 0.0 && options.margin_m <= 100.0)) {
    throw InputError("map", "margin_m",
                     fmt::format("expected metres in [0, 100], got {}", options.margin_m));
  }
  if (!world.scene) throw InputError(world.dir, "", "the map needs the world's mesh");
  m.options = options;
  m.world_name = world.name();
  m.all_levels = worldLevels(world);
  for (const auto& l : m.all_levels) {
    if (options.floors.empty() ||
        std::find(options.floors.begin(), options.floors.end(), l.index) != options.floors.end())
      m.levels.push_back(l);
  }
  for (int f : options.floors) {
    if (std::none_of(m.all_levels.begin(), m.all_levels.end(),
                     [f](const MapLevel& l) { return l.index == f; })) {
      throw InputError("--floor", "",
                       fmt::format("world {} has no storey {} (it has {})", world.name(), f,
                                   m.all_levels.size()));
    }
  }
  m.box = options.region_W && !options.region_W->isEmpty() ? *options.region_W : worldBounds(world);
  m.box.extend(options.include_W);
  m.box.min() -= Eigen::Vector2d::Constant(options.margin_m);
  m.box.max() += Eigen::Vector2d::Constant(options.margin_m);
  const Eigen::Vector2d ext = m.box.sizes();
  m.px_per_m = std::min(options.px_per_m, options.max_panel_px / std::max(ext.maxCoeff(), 1e-3));
  m.panel_w = std::max(160, static_cast<int>(std::ceil(ext.x() * m.px_per_m)));
  m.panel_h = static_cast<int>(std::ceil(ext.y() * m.px_per_m));
  const int legend_h = 420;
  const int w = m.panel_w * static_cast<int>(m.levels.size()) + kLegendPx;
  const int h = kHeaderPx + std::max(kPanelTitlePx + m.panel_h, legend_h);
  m.canvas = cv::Mat(h, w, CV_8UC3, bgr(map_colours::kBackground));
  m.drawScene(world);
}

TopDownMap::~TopDownMap() = default;

const std::vector<MapLevel>& TopDownMap::levels() const { return impl_->levels; }
int TopDownMap::levelOf(double z) const { return impl_->panelOf(z); }

std::optional<Eigen::Vector2d> TopDownMap::pixel(const Eigen::Vector3d& p_W) const {
  const int p = impl_->panelOf(p_W.z());
  if (p < 0) return std::nullopt;
  const cv::Point2d c = impl_->px(p, p_W.head<2>());
  return Eigen::Vector2d(c.x, c.y);
}

void TopDownMap::drawGraph(const NavGraph& graph, const std::vector<MapEdgeColour>& edge_colours,
                           const std::vector<std::pair<std::string, Rgb>>& edge_legend) {
  Impl& m = *impl_;
  m.finished_cache.release();
  std::map<std::pair<int, int>, Rgb> colours;
  for (const auto& e : edge_colours)
    colours[{std::min(e.from, e.to), std::max(e.from, e.to)}] = e.colour;
  // Grey edges first, coloured ones on top.
  for (const bool coloured : {false, true}) {
    for (int i = 0; i < graph.size(); ++i) {
      if (!graph.included(i)) continue;
      for (int j : graph.neighbours(i)) {
        if (j <= i) continue;
        auto it = colours.find({i, j});
        if ((it != colours.end()) != coloured) continue;
        m.polyline({graph.floorPoint(i), graph.floorPoint(j)},
                   coloured ? it->second : map_colours::kGraphEdge, coloured ? 3 : 2);
      }
    }
  }
  for (int i = 0; i < graph.size(); ++i) {
    if (!graph.included(i)) continue;
    const Eigen::Vector3d p = graph.floorPoint(i);
    const int panel = m.panelOf(p.z());
    if (panel < 0) continue;
    // Into the panel's view: a node outside a cropped panel is not drawn.
    cv::circle(m.panelRoi(panel), m.fixed(m.px(panel, p.head<2>()) - m.offset(panel)), 3 << kShift,
               bgr(map_colours::kGraphNode), cv::FILLED, cv::LINE_AA, kShift);
    m.keepOut(m.px(panel, p.head<2>()), 3);
  }
  if (edge_legend.empty()) {
    m.addLegend(m.legend_line, "graph edge", map_colours::kGraphEdge);
  } else {
    for (const auto& [name, c] : edge_legend) m.addLegend(m.legend_line, name, c);
  }
  m.addLegend(m.legend_dot, "graph node", map_colours::kGraphNode);
}

void TopDownMap::drawEpisode(const MapEpisode& e, const NavGraph& graph, double success_radius_m) {
  Impl& m = *impl_;
  m.finished_cache.release();
  auto node = [&](const std::string& id) {
    const auto ix = graph.find(id);
    if (!ix) throw InputError(e.instr_id, "", "viewpoint " + id + " is not in the graph");
    return graph.floorPoint(*ix);
  };
  std::vector<Eigen::Vector3d> ref;
  for (const auto& id : e.reference_path) ref.push_back(node(id));
  if (ref.size() >= 2) {
    m.polyline(ref, map_colours::kReference, 7);
    m.addLegend(m.legend_line, "reference path", map_colours::kReference);
  }
  for (const auto& plan : e.planned_paths) m.polyline(plan, map_colours::kPlanned, 2);
  if (!e.planned_paths.empty()) m.addLegend(m.legend_line, "planned paths", map_colours::kPlanned);
  if (e.trajectory_W.size() >= 2) {
    m.polyline(e.trajectory_W, map_colours::kTrajectory, 3);
    m.addLegend(m.legend_line, "true trajectory", map_colours::kTrajectory);
  }
  // Failed moves: repeated tries of one target from one place with one outcome are one line.
  struct Tried {
    Eigen::Vector3d from_W;
    Eigen::Vector3d to_W;
    std::string outcome;
    int count = 0;
  };
  std::vector<Tried> tried;
  for (const auto& f : e.failed_moves) {
    const Eigen::Vector3d to = node(f.target);
    auto same = std::find_if(tried.begin(), tried.end(), [&](const Tried& t) {
      return t.outcome == f.outcome && (t.to_W - to).norm() < 1e-9 &&
             (t.from_W - f.from_W).norm() < 0.05;
    });
    if (same == tried.end()) {
      tried.push_back({f.from_W, to, f.outcome, 1});
    } else {
      ++same->count;
    }
  }
  for (const Tried& t : tried) {
    m.dashed(t.from_W, t.to_W, map_colours::kFailedMove, 3);
    const Eigen::Vector3d mid = 0.5 * (t.from_W + t.to_W);
    const int p = m.panelOf(t.from_W.z());
    if (p >= 0) {
      // Just above the line's middle, so that the label leaves the dashes visible.
      m.label(p, m.px(p, mid.head<2>()) - cv::Point2d(0, 11),
              t.count > 1 ? fmt::format("{} x{}", t.outcome, t.count) : t.outcome, 0.4,
              map_colours::kFailedMoveLabel, 0);
    }
  }
  if (!tried.empty()) {
    m.addLegend(m.legend_dash,
                fmt::format("failed move to its target ({}), labelled", e.failed_moves.size()),
                map_colours::kFailedMove);
  }
  for (std::size_t i = 1; i < e.discrete_path.size(); ++i) {
    const Eigen::Vector3d p = node(e.discrete_path[i]);
    const int panel = m.panelOf(p.z());
    if (panel < 0) continue;
    cv::Mat roi = m.panelRoi(panel);
    cv::circle(roi, m.fixed(m.px(panel, p.head<2>()) - m.offset(panel)), 6 << kShift,
               bgr(map_colours::kLocalised), 2, cv::LINE_AA, kShift);
  }
  if (e.discrete_path.size() > 1)
    m.addLegend(m.legend_dot, "localised node (ring)", map_colours::kLocalised);
  for (const auto& p : e.off_graph_W) {
    const int panel = m.panelOf(p.z());
    if (panel < 0) continue;
    cv::Mat roi = m.panelRoi(panel);
    const cv::Point2d c = m.px(panel, p.head<2>()) - m.offset(panel);
    cv::line(roi, c + cv::Point2d(-6, -6), c + cv::Point2d(6, 6), bgr(map_colours::kOffGraph), 3,
             cv::LINE_AA);
    cv::line(roi, c + cv::Point2d(-6, 6), c + cv::Point2d(6, -6), bgr(map_colours::kOffGraph), 3,
             cv::LINE_AA);
  }
  if (!e.off_graph_W.empty()) {
    m.addLegend(m.legend_dot, fmt::format("ended off the graph (cross, {})", e.off_graph_W.size()),
                map_colours::kOffGraph);
  }
  if (!ref.empty()) {
    const Eigen::Vector3d goal = ref.back();
    const int p = m.panelOf(goal.z());
    if (p >= 0) {
      cv::Mat roi = m.panelRoi(p);
      cv::circle(roi, m.fixed(m.px(p, goal.head<2>()) - m.offset(p)),
                 static_cast<int>(std::lround(success_radius_m * m.px_per_m)) << kShift,
                 bgr(map_colours::kGoal), 2, cv::LINE_AA, kShift);
      m.addLegend(m.legend_line, fmt::format("success radius ({:g} m)", success_radius_m),
                  map_colours::kGoal);
    }
    if (!e.trajectory_W.empty()) {
      // A hollow square around the goal marker when they coincide.
      const Eigen::Vector3d end = e.trajectory_W.back();
      const int q = m.panelOf(end.z());
      if (q >= 0) {
        const cv::Point c = m.px(q, end.head<2>()) - m.offset(q);
        cv::rectangle(m.panelRoi(q), c - cv::Point(11, 11), c + cv::Point(11, 11),
                      bgr(map_colours::kTrajectory), 2);
        m.keepOut(m.px(q, end.head<2>()), 12);
        m.addLegend(m.legend_dot, "final position (square)", map_colours::kTrajectory);
      }
    }
    m.marker(ref.front(), 8, map_colours::kStart, {255, 255, 255}, "S");
    m.marker(goal, 8, map_colours::kGoal, {255, 255, 255}, "G");
    m.addLegend(m.legend_dot, "start", map_colours::kStart);
    m.addLegend(m.legend_dot, "goal", map_colours::kGoal);
  }
  // Contacts last: nothing hides them.
  for (const auto& c : e.contacts) m.marker(c.p_W, 5, map_colours::kContact, {90, 0, 90}, "");
  if (!e.contacts.empty()) {
    m.addLegend(m.legend_dot, fmt::format("contact ({})", e.contacts.size()),
                map_colours::kContact);
  }
}

void TopDownMap::drawCells(const std::vector<Eigen::Vector3d>& cells_W, double cell_m,
                           const Rgb& colour, const std::string& label, const std::string& legend) {
  if (cells_W.empty()) return;
  Impl& m = *impl_;
  m.finished_cache.release();
  const double h = 0.5 * cell_m;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& c : cells_W) {
    mean += c;
    const int p = m.panelOf(c.z());
    if (p < 0) continue;
    const cv::Point2d o = m.offset(p);
    const cv::Point2d a = m.px(p, c.head<2>() + Eigen::Vector2d(-h, h)) - o;
    const cv::Point2d b = m.px(p, c.head<2>() + Eigen::Vector2d(h, -h)) - o;
    cv::rectangle(m.panelRoi(p), m.fixed(a), m.fixed(b), bgr(colour), cv::FILLED, cv::LINE_8,
                  kShift);
  }
  m.addLegend(m.legend_fill, legend, colour);
  mean /= static_cast<double>(cells_W.size());
  const int p = m.panelOf(mean.z());
  if (!label.empty() && p >= 0) {
    m.label(p, m.px(p, mean.head<2>()), label, 0.42, map_colours::kDroppedLabel, 1);
  }
}

void TopDownMap::addNote(const std::string& text) {
  impl_->finished_cache.release();
  impl_->notes.push_back(text);
}

std::vector<TopDownMap::Impl::Placed> TopDownMap::Impl::placeLabels(int* skipped) const {
  std::vector<const PendingLabel*> order;
  for (const auto& l : pending_labels) order.push_back(&l);
  std::stable_sort(order.begin(), order.end(), [](const PendingLabel* a, const PendingLabel* b) {
    return a->priority < b->priority;
  });
  std::vector<Placed> placed;
  int left_out = 0;
  for (const PendingLabel* l : order) {
    int base = 0;
    const cv::Size s = cv::getTextSize(l->text, cv::FONT_HERSHEY_SIMPLEX, l->scale, 1, &base);
    // The text with its 3-pixel white outline.
    const int w = s.width + 4;
    const int h = s.height + base + 4;
    const cv::Rect panel(l->panel * panel_w + 2, kHeaderPx + kPanelTitlePx, panel_w - 4, panel_h);
    const cv::Rect bar = scaleBarRect(l->panel);
    // The spot, then above, below, right, left, the corners, and farther above and below.
    const double dx = 0.5 * w + 6.0;
    const double dy = h + 1.0;
    const std::array<cv::Point2d, 11> offsets{{{0, 0},
                                               {0, -dy},
                                               {0, dy},
                                               {dx, 0},
                                               {-dx, 0},
                                               {dx, -dy},
                                               {-dx, -dy},
                                               {dx, dy},
                                               {-dx, dy},
                                               {0, -2 * dy},
                                               {0, 2 * dy}}};
    bool done = false;
    for (const cv::Point2d& d : offsets) {
      const cv::Point2d c = l->at + d;
      const cv::Rect r(static_cast<int>(std::lround(c.x - 0.5 * w)),
                       static_cast<int>(std::lround(c.y - 0.5 * h)), w, h);
      if ((r & panel) != r || (r & bar).area() > 0) continue;
      const auto hits = [&](const cv::Rect& o) { return (r & o).area() > 0; };
      if (std::any_of(keep_out.begin(), keep_out.end(), hits)) continue;
      if (std::any_of(placed.begin(), placed.end(), [&](const Placed& q) { return hits(q.rect); }))
        continue;
      placed.push_back({l, r});
      done = true;
      break;
    }
    if (!done) ++left_out;
  }
  if (skipped) *skipped = left_out;
  return placed;
}

std::vector<MapLabel> TopDownMap::placedLabels() const {
  std::vector<MapLabel> out;
  for (const auto& p : impl_->placeLabels(nullptr)) {
    out.push_back({p.label->text, {p.rect.x, p.rect.y, p.rect.width, p.rect.height}});
  }
  return out;
}

int TopDownMap::skippedLabels() const {
  int skipped = 0;
  impl_->placeLabels(&skipped);
  return skipped;
}

cv::Mat TopDownMap::Impl::finished() const {
  cv::Mat img = canvas.clone();
  const cv::Scalar black(0, 0, 0);
  for (const Placed& p : placeLabels(nullptr)) {
    int base = 0;
    const PendingLabel& l = *p.label;
    const cv::Size s = cv::getTextSize(l.text, cv::FONT_HERSHEY_SIMPLEX, l.scale, 1, &base);
    const cv::Point org(p.rect.x + 2, p.rect.y + 2 + s.height);
    cv::putText(img, l.text, org, cv::FONT_HERSHEY_SIMPLEX, l.scale, cv::Scalar(255, 255, 255), 3,
                cv::LINE_AA);
    cv::putText(img, l.text, org, cv::FONT_HERSHEY_SIMPLEX, l.scale, bgr(l.colour), 1, cv::LINE_AA);
  }
  const std::string title = options.title.empty() ? world_name : options.title;
  cv::putText(img, title, cv::Point(8, 23), cv::FONT_HERSHEY_SIMPLEX, 0.6, black, 1, cv::LINE_AA);
  // Panel titles, separators and scale bars.
  const double bar_m = scaleBarM();
  for (std::size_t p = 0; p < levels.size(); ++p) {
    const int x0 = static_cast<int>(p) * panel_w;
    cv::putText(img,
                fmt::format("floor {} (z = {:.2f} m)", levels[p].index,
                            // + 0.0: a height of -0.001 m reads 0.00, not -0.00.
                            std::round(levels[p].floor_z * 100.0) / 100.0 + 0.0),
                cv::Point(x0 + 8, kHeaderPx + 17), cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1,
                cv::LINE_AA);
    if (p > 0) cv::line(img, {x0, kHeaderPx}, {x0, img.rows}, cv::Scalar(160, 160, 160), 1);
    const int y = kHeaderPx + kPanelTitlePx + panel_h - 12;
    const int len = static_cast<int>(std::lround(bar_m * px_per_m));
    const cv::Point a(x0 + 12, y);
    const cv::Point b(x0 + 12 + len, y);
    cv::rectangle(img, a - cv::Point(0, 3), b + cv::Point(0, 3), cv::Scalar(255, 255, 255),
                  cv::FILLED);
    cv::rectangle(img, a - cv::Point(0, 3), b + cv::Point(0, 3), black, 1);
    cv::rectangle(img, a - cv::Point(0, 3), a + cv::Point(len / 2, 3), black, cv::FILLED);
    cv::putText(img, fmt::format("{:g} m", bar_m), b + cv::Point(6, 5), cv::FONT_HERSHEY_SIMPLEX,
                0.45, black, 1, cv::LINE_AA);
  }
  // Legend.
  const int lx = static_cast<int>(levels.size()) * panel_w + 12;
  int y = kHeaderPx + 18;
  cv::line(img, {lx - 12, kHeaderPx}, {lx - 12, img.rows}, cv::Scalar(160, 160, 160), 1);
  cv::putText(img, "legend", cv::Point(lx, y), cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1,
              cv::LINE_AA);
  y += 20;
  auto text = [&](const std::string& s) {
    cv::putText(img, s, cv::Point(lx + 30, y + 4), cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1,
                cv::LINE_AA);
    y += 19;
  };
  for (const auto& [name, c] : legend_fill) {
    cv::rectangle(img, cv::Point(lx, y - 6), cv::Point(lx + 20, y + 6), bgr(c), cv::FILLED);
    cv::rectangle(img, cv::Point(lx, y - 6), cv::Point(lx + 20, y + 6), cv::Scalar(120, 120, 120),
                  1);
    text(name);
  }
  for (const auto& [name, c] : legend_line) {
    cv::line(img, cv::Point(lx, y), cv::Point(lx + 20, y), bgr(c), 3, cv::LINE_AA);
    text(name);
  }
  for (const auto& [name, c] : legend_dash) {
    for (int x = 0; x < 20; x += 8) {
      cv::line(img, cv::Point(lx + x, y), cv::Point(lx + std::min(20, x + 5), y), bgr(c), 3,
               cv::LINE_AA);
    }
    text(name);
  }
  for (const auto& [name, c] : legend_dot) {
    cv::circle(img, cv::Point(lx + 10, y), 5, bgr(c), cv::FILLED, cv::LINE_AA);
    text(name);
  }
  y += 6;
  cv::putText(img, "x right, y up (heading 0)", cv::Point(lx, y), cv::FONT_HERSHEY_SIMPLEX, 0.38,
              cv::Scalar(90, 90, 90), 1, cv::LINE_AA);
  y += 24;
  for (const auto& n : notes) {
    cv::putText(img, n, cv::Point(lx, y), cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1, cv::LINE_AA);
    y += 18;
  }
  return img;
}

std::unique_ptr<TopDownMap> episodeMap(const World& world, const MapEpisode& episode,
                                       const MapOptions& options) {
  MapOptions o = options;
  if (o.title.empty()) o.title = world.name() + "  episode " + episode.instr_id;
  if (o.floors.empty()) {
    // Only the storeys the episode visits.
    const std::vector<MapLevel> levels = worldLevels(world);
    auto storey = [&](double z) {
      int k = levels.front().index;
      for (const auto& l : levels) {
        if (z >= l.floor_z - kLevelBelowM) k = l.index;
      }
      return k;
    };
    std::set<int> used;
    for (const auto& p : episode.trajectory_W) used.insert(storey(p.z()));
    for (const auto& id : episode.reference_path) {
      if (const auto ix = world.graph->find(id))
        used.insert(storey(world.graph->floorPoint(*ix).z()));
    }
    o.floors.assign(used.begin(), used.end());
  }
  if (!o.region_W) {
    // The episode and its success circle always fit; cropped to them when asked, or when the
    // whole scene would make them small.
    const Eigen::AlignedBox2d episode_W = episodeBounds(episode, *world.graph);
    const bool crop =
        o.crop == MapOptions::Crop::kOn ||
        (o.crop == MapOptions::Crop::kAuto && autoCrop(worldBounds(world), episode_W, o.margin_m));
    if (crop) {
      o.region_W = episode_W;
      o.margin_m = std::max(o.margin_m, kCropMarginM);
    } else {
      o.include_W.extend(episode_W);
    }
  }
  auto map = std::make_unique<TopDownMap>(world, o);
  map->drawGraph(*world.graph);
  map->drawEpisode(episode, *world.graph);
  for (const auto& line : episode.summary) map->addNote(line);
  return map;
}

void writeEpisodeMap(const World& world, const MapEpisode& episode, const MapOptions& options,
                     const std::string& png_path) {
  episodeMap(world, episode, options)->writePng(png_path);
}

MapRect TopDownMap::panelArea(int k) const {
  const Impl& m = *impl_;
  NAVBRIDGE_CHECK(k >= 0 && k < static_cast<int>(m.levels.size()), "no such panel");
  return {k * m.panel_w, kHeaderPx + kPanelTitlePx, m.panel_w, m.panel_h};
}

int TopDownMap::width() const { return impl_->canvas.cols; }
int TopDownMap::height() const { return impl_->canvas.rows; }

Rgb TopDownMap::at(int column, int row) const {
  const cv::Mat& img = impl_->picture();
  NAVBRIDGE_CHECK(column >= 0 && row >= 0 && column < img.cols && row < img.rows,
                  "pixel outside the map");
  const cv::Vec3b v = img.at<cv::Vec3b>(row, column);
  return {v[2], v[1], v[0]};
}

void TopDownMap::writePng(const std::string& path) const {
  const cv::Mat& img = impl_->picture();
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception& e) {
    throw InputError(path, "", std::string("cannot write the PNG: ") + e.what());
  }
  if (!ok) throw InputError(path, "", "cannot write the PNG");
}

}  // namespace navbridge::bridge
