#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bridge/world/world.h"
#include "sim/body_spec.h"
#include "sim/collision.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/pose.h"
#include "sim/render/contact_sheet.h"
#include "sim/render/render.h"
#include "sim/scene.h"
#include "tools/navbridge/commands.h"

namespace navbridge::tools {
namespace {

namespace fs = std::filesystem;

// "x,y,z,heading_deg" -> floor point and heading (radians).
void parsePose(const std::string& text, Eigen::Vector3d& p_W, double& heading_rad) {
  std::stringstream ss(text);
  std::string item;
  std::vector<double> v;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw InputError("--pose", "", "expected x,y,z,heading_deg (numbers), got '" + text + "'");
    }
  }
  if (v.size() != 4) {
    throw InputError("--pose", "", "expected x,y,z,heading_deg (4 numbers), got '" + text + "'");
  }
  // Positions within 100 km of the origin (any building; far beyond it a float camera has no
  // precision left), a finite heading.
  constexpr double kMaxCoordinateM = 1e5;
  for (std::size_t i = 0; i < 4; ++i) {
    if (!std::isfinite(v[i]) || (i < 3 && std::abs(v[i]) > kMaxCoordinateM)) {
      throw InputError("--pose", "",
                       fmt::format("expected finite x, y, z within {} m of the origin and a finite "
                                   "heading, got '{}'",
                                   kMaxCoordinateM, text));
    }
  }
  p_W = {v[0], v[1], v[2]};
  heading_rad = wrapTwoPi(degToRad(v[3]));
}

void writeView(const sim::ViewImage& view, const fs::path& dir, const std::string& stem,
               unsigned channels) {
  if (channels & sim::kRgb) sim::writeRgbPng(view, (dir / ("rgb_" + stem + ".png")).string());
  if (channels & sim::kDepth) sim::writeDepthPng(view, (dir / ("depth_" + stem + ".png")).string());
  if (channels & sim::kObjectId) {
    sim::writeObjectIdPng(view, (dir / ("semantic_" + stem + ".png")).string());
  }
}

// Why a body standing at floor point p_W would not be on the walkable floor, or empty when it
// would: no walkable support within its step height of p_W.z() (the probes physics stands it on),
// or its collision cylinder touching the scene there.
std::string offFloor(const sim::Scene& scene, const bridge::World* world, const sim::BodySpec& body,
                     const Eigen::Vector3d& p_W) {
  const sim::CollisionWorld collision(scene);
  const double reach = body.max_step_height_m;
  const sim::SupportResult s =
      collision.supportBelow(body, p_W.x(), p_W.y(), p_W.z() + reach, 2.0 * reach);
  if (!s.found) {
    return fmt::format("no walkable floor within {:.2f} m of z = {:.2f} m under ({:.2f}, {:.2f})",
                       reach, p_W.z(), p_W.x(), p_W.y());
  }
  sim::PlanarPose pose;
  pose.x_m = p_W.x();
  pose.y_m = p_W.y();
  pose.z_m = s.z_m;
  const sim::CollisionCheck c = collision.check(body, sim::toIsometry(pose));
  if (c.colliding) {
    std::string what = "structure";
    if (c.object_id >= 0) {
      const bridge::SceneObjectInfo* obj = world ? world->findObject(c.object_id) : nullptr;
      what = obj ? fmt::format("object {}, {}", c.object_id, obj->label)
                 : fmt::format("object {}", c.object_id);
    }
    return fmt::format(
        "body {} (radius {:.2f} m, height {:.2f} m) standing there at z = {:.2f} m "
        "touches the scene ({})",
        body.name, body.radius_m, body.height_m, s.z_m, what);
  }
  return "";
}

}  // namespace

Command addRender(CLI::App& app) {
  struct Options {
    std::string world;
    std::string scene;
    std::string scene_up = "z";
    std::string viewpoint;
    std::string pose;
    std::string robot;
    std::string config;
    std::string method;
    int views = 36;
    double elevation_deg = 0.0;
    bool depth = false;
    bool semantic = false;
    bool equirect = false;
    bool sheet = false;
    std::string out;
  };
  auto o = std::make_shared<Options>();
  app.add_option("--world", o->world, "World folder (docs/worlds.md)");
  app.add_option("--scene", o->scene, "A bare mesh file instead of a world (with --pose)");
  app.add_option("--scene-up", o->scene_up, "Up axis of --scene: z or y")->default_val("z");
  app.add_option("--viewpoint", o->viewpoint, "Render at this graph node's floor point");
  app.add_option("--pose", o->pose, "Render at floor point x,y,z (metres) with heading (degrees)");
  app.add_option("--robot", o->robot,
                 "Robot body whose camera_height_m places the camera (default 1.25 m)");
  app.add_option("--render-config", o->config, "Renderer settings (configs/render/*.yaml)");
  app.add_option("--method", o->method, "Panorama path: cube_map or per_view (overrides config)");
  app.add_option("--views", o->views,
                 "36: the panorama's discretised views; 1: one view at the pose's heading")
      ->default_val(36);
  app.add_option("--elevation", o->elevation_deg, "Elevation of the single view (--views 1), deg")
      ->check(finiteIn(-90.0, 90.0));
  app.add_flag("--depth", o->depth, "Also write depth (16-bit PNG, 0.25 mm units)");
  app.add_flag("--semantic", o->semantic, "Also write object ids (16-bit PNG of id + 2)");
  app.add_flag("--equirect", o->equirect, "Also write an equirectangular image");
  app.add_flag("--sheet", o->sheet,
               "Also write rgb_sheet.png: the 36 views as 12 headings x 3 elevations (--views 36)");
  app.add_option("--out", o->out, "Output folder")->required();
  app.footer(
      "Writes rgb_VV.png (and depth_VV.png, semantic_VV.png) per view, VV = viewIndex =\n"
      "12 * elevation level + heading step (headings 0..330 deg from +y, clockwise; elevations\n"
      "-30, 0, +30 deg), equirect_*.png and views.json (docs/rendering.md). --viewpoint uses\n"
      "the node's heading 0 for --views 1. --sheet: rgb_sheet.png, rows elevation +30 (top),\n"
      "0, -30, columns headings 0..330, labelled. A warning on stderr when the body could not\n"
      "stand at the pose: no walkable floor within its step height, or in collision there.");
  return [o] {
    if (o->world.empty() == o->scene.empty()) {
      throw InputError("--world/--scene", "", "give exactly one of --world and --scene");
    }
    if (!o->scene.empty() && !o->viewpoint.empty()) {
      throw InputError("--viewpoint", "", "needs --world (a bare --scene has no graph)");
    }
    if (o->viewpoint.empty() == o->pose.empty()) {
      throw InputError("--viewpoint/--pose", "", "give exactly one of --viewpoint and --pose");
    }
    if (o->views != 1 && o->views != 36) {
      throw InputError("--views", "", fmt::format("expected 1 or 36, got {}", o->views));
    }
    if (o->sheet && o->views != 36) {
      throw InputError("--sheet", "", "a contact sheet is of the 36 views: drop --views 1");
    }
    sim::RenderConfig config;
    if (!o->config.empty()) config = sim::loadRenderConfig(o->config);
    if (o->method == "cube_map") {
      config.panorama = sim::PanoramaMethod::kCubeMap;
    } else if (o->method == "per_view") {
      config.panorama = sim::PanoramaMethod::kPerView;
    } else if (!o->method.empty()) {
      throw InputError("--method", "", "expected cube_map or per_view, got " + o->method);
    }
    sim::BodySpec body;
    if (!o->robot.empty()) body = sim::loadBodySpec(o->robot);

    std::optional<bridge::World> world;
    sim::Scene bare;
    if (!o->world.empty()) {
      world = bridge::loadWorld(o->world);
    } else {
      bare = sim::loadScene(o->scene, {sim::parseUpAxis(o->scene_up, "--scene-up", ""), 1.0});
    }
    const sim::Scene& scene = world ? *world->scene : bare;
    const std::string name = world ? world->name() : fs::path(o->scene).stem().string();
    Eigen::Vector3d p_W_floor;
    double heading_rad = 0.0;
    if (!o->viewpoint.empty()) {
      const auto ix = world->graph->find(o->viewpoint);
      if (!ix) {
        throw InputError(world->spec.connectivity, "--viewpoint",
                         "no viewpoint " + o->viewpoint + " in the graph of " + name);
      }
      p_W_floor = world->graph->floorPoint(*ix);
    } else {
      parsePose(o->pose, p_W_floor, heading_rad);
    }
    if (const std::string why = offFloor(scene, world ? &*world : nullptr, body, p_W_floor);
        !why.empty()) {
      std::fprintf(stderr, "warning: the pose is outside the walkable floor: %s\n", why.c_str());
    }
    const sim::CameraPose camera =
        sim::bodyCamera(p_W_floor, heading_rad, degToRad(o->elevation_deg), body);
    unsigned channels = sim::kRgb;
    if (o->depth) channels |= sim::kDepth;
    if (o->semantic) channels |= sim::kObjectId;

    fs::create_directories(o->out);
    sim::Renderer renderer(scene, config, o->config.empty() ? "render" : o->config);
    for (const auto& missing : renderer.stats().textures_missing) {
      std::fprintf(stderr, "warning: texture %s not found; base colour used\n", missing.c_str());
    }
    nlohmann::json meta;
    meta["world"] = name;
    meta["camera_W"] = {camera.p_WC.x(), camera.p_WC.y(), camera.p_WC.z()};
    meta["width"] = config.width;
    meta["height"] = config.height;
    meta["vfov_deg"] = config.vfov_deg;
    meta["method"] = sim::panoramaMethodName(config.panorama);
    meta["views"] = nlohmann::json::array();
    if (o->views == 1) {
      sim::ViewImage view;
      renderer.renderView(camera, channels, view);
      writeView(view, o->out, "view", channels);
      meta["views"].push_back({{"file", "rgb_view.png"},
                               {"heading_deg", radToDeg(camera.heading_rad)},
                               {"elevation_deg", o->elevation_deg}});
    } else {
      sim::Panorama pano;
      renderer.renderPanorama(camera.p_WC, 0.0, channels, pano);
      if (o->sheet) {
        sim::writeRgbPng(sim::contactSheet(pano), (fs::path(o->out) / "rgb_sheet.png").string());
        meta["sheet"] = "rgb_sheet.png";
      }
      for (int k = 0; k < sim::kPanoramaViews; ++k) {
        const std::string stem = fmt::format("{:02d}", k);
        writeView(pano.views[static_cast<std::size_t>(k)], o->out, stem, channels);
        meta["views"].push_back({{"view_index", k},
                                 {"file", "rgb_" + stem + ".png"},
                                 {"heading_deg", radToDeg(sim::panoramaViewHeading(k, 0.0))},
                                 {"elevation_deg", radToDeg(sim::panoramaViewElevation(k))}});
      }
    }
    if (o->equirect) {
      sim::ViewImage eq;
      renderer.renderEquirect(camera.p_WC, 0.0, channels, eq);
      writeView(eq, o->out, "equirect", channels);
      meta["equirect"] = "rgb_equirect.png";
    }
    std::ofstream(fs::path(o->out) / "views.json") << meta.dump(1) << '\n';
    std::printf("%s: %d view(s) at camera (%.3f, %.3f, %.3f) written to %s\n", name.c_str(),
                o->views, camera.p_WC.x(), camera.p_WC.y(), camera.p_WC.z(), o->out.c_str());
    return 0;
  };
}

}  // namespace navbridge::tools
