#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <string>

#include "sim/core/error.h"
#include "sim/core/json_input.h"
#include "sim/core/yaml_config.h"
#include "sim/render/render.h"

namespace navbridge::sim {
namespace {

constexpr const char* kKeys =
    "width, height, vfov_deg, near_m, far_m, panorama, cube_face_px, equirect_width, "
    "cull_back_faces, textures";

int readInt(const YAML::Node& node, const std::string& source, const std::string& key) {
  return static_cast<int>(yaml::integer(node, source, key, -1000000, 1000000));
}

}  // namespace

const char* panoramaMethodName(PanoramaMethod method) {
  return method == PanoramaMethod::kCubeMap ? "cube_map" : "per_view";
}

int RenderConfig::cubeFacePx() const {
  if (cube_face_px > 0) return cube_face_px;
  // A view's central pixel subtends 2 tan(vfov / 2) / height (in tangent units); a 90-degree
  // face of F pixels subtends 2 / F there.
  const double t = std::tan(vfov_deg * 3.14159265358979323846 / 360.0);
  const int f = static_cast<int>(std::ceil(static_cast<double>(height) / t));
  return (f + 7) / 8 * 8;
}

void validateRenderConfig(const RenderConfig& c, const std::string& source) {
  if (c.width < 8 || c.width > 8192) throw InputError(source, "width", "expected 8..8192 pixels");
  if (c.height < 8 || c.height > 8192) {
    throw InputError(source, "height", "expected 8..8192 pixels");
  }
  if (!(c.vfov_deg > 0.0 && c.vfov_deg < 150.0)) {
    throw InputError(source, "vfov_deg", "expected degrees in (0, 150)");
  }
  if (!(c.near_m > 0.0)) throw InputError(source, "near_m", "expected a positive distance");
  if (!(c.far_m > c.near_m)) throw InputError(source, "far_m", "expected a distance > near_m");
  if (c.cube_face_px < 0 || c.cube_face_px > 4096) {
    throw InputError(source, "cube_face_px", "expected 0 (automatic) or 1..4096 pixels");
  }
  if (c.equirect_width < 16 || c.equirect_width > 16384 || c.equirect_width % 2 != 0) {
    throw InputError(source, "equirect_width", "expected an even number of pixels in 16..16384");
  }
}

RenderConfig parseRenderConfig(const std::string& yaml_text, const std::string& source) {
  const YAML::Node root = yaml::parseMapping(yaml_text, source, "render settings", true);
  RenderConfig c;
  for (const yaml::Entry& entry : yaml::entries(root, source)) {
    const std::string& key = entry.key;
    const YAML::Node& v = entry.value;
    if (key == "width") {
      c.width = readInt(v, source, key);
    } else if (key == "height") {
      c.height = readInt(v, source, key);
    } else if (key == "vfov_deg") {
      c.vfov_deg = yaml::number(v, source, key);
    } else if (key == "near_m") {
      c.near_m = yaml::number(v, source, key);
    } else if (key == "far_m") {
      c.far_m = yaml::number(v, source, key);
    } else if (key == "cube_face_px") {
      c.cube_face_px = readInt(v, source, key);
    } else if (key == "equirect_width") {
      c.equirect_width = readInt(v, source, key);
    } else if (key == "cull_back_faces") {
      c.cull_back_faces = yaml::boolean(v, source, key);
    } else if (key == "textures") {
      c.textures = yaml::boolean(v, source, key);
    } else if (key == "panorama") {
      const std::string text = yaml::string(v, source, key);
      if (text == "cube_map") {
        c.panorama = PanoramaMethod::kCubeMap;
      } else if (text == "per_view") {
        c.panorama = PanoramaMethod::kPerView;
      } else {
        throw InputError(source, key, "expected cube_map or per_view, got '" + text + "'");
      }
    } else {
      throw InputError(source, key, std::string("unknown key; expected one of ") + kKeys);
    }
  }
  validateRenderConfig(c, source);
  return c;
}

RenderConfig loadRenderConfig(const std::string& path) {
  return parseRenderConfig(readFileText(path), path);
}

}  // namespace navbridge::sim
