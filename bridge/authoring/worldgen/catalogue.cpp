#include "bridge/authoring/worldgen/catalogue.h"

#include <map>

namespace navbridge::bridge::worldgen {
namespace {

Part part(double x0, double y0, double z0, double x1, double y1, double z1) {
  return {Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1)};
}

// Four legs under a top that starts at height z.
std::vector<Part> legs(double z, double t) {
  return {part(-0.5, -0.5, 0, -0.5 + t, -0.5 + t, z), part(0.5 - t, -0.5, 0, 0.5, -0.5 + t, z),
          part(-0.5, 0.5 - t, 0, -0.5 + t, 0.5, z), part(0.5 - t, 0.5 - t, 0, 0.5, 0.5, z)};
}

std::vector<Part> table() {
  std::vector<Part> p = legs(0.93, 0.08);
  p.push_back(part(-0.5, -0.5, 0.93, 0.5, 0.5, 1.0));
  return p;
}

std::vector<Part> chair() {
  std::vector<Part> p = legs(0.45, 0.1);
  p.push_back(part(-0.5, -0.5, 0.45, 0.5, 0.5, 0.52));
  p.push_back(part(-0.5, -0.5, 0.52, 0.5, -0.4, 1.0));
  return p;
}

std::vector<Part> sofa() {
  return {part(-0.5, -0.5, 0, 0.5, 0.5, 0.5), part(-0.5, -0.5, 0.5, 0.5, -0.25, 1.0),
          part(-0.5, -0.25, 0.5, -0.42, 0.5, 0.72), part(0.42, -0.25, 0.5, 0.5, 0.5, 0.72)};
}

std::vector<Part> shelf() {
  std::vector<Part> p = {part(-0.5, -0.5, 0, -0.45, 0.5, 1.0), part(0.45, -0.5, 0, 0.5, 0.5, 1.0),
                         part(-0.45, -0.5, 0, 0.45, -0.42, 1.0)};
  for (double z : {0.0, 0.25, 0.5, 0.75}) p.push_back(part(-0.45, -0.42, z, 0.45, 0.5, z + 0.04));
  p.push_back(part(-0.45, -0.42, 0.96, 0.45, 0.5, 1.0));
  return p;
}

}  // namespace

const std::vector<ColourDef>& colourTable() {
  static const std::vector<ColourDef> kColours = {
      {"white", 0.92f, 0.92f, 0.90f},  {"black", 0.06f, 0.06f, 0.07f},
      {"grey", 0.45f, 0.45f, 0.47f},   {"silver", 0.75f, 0.76f, 0.78f},
      {"brown", 0.42f, 0.26f, 0.14f},  {"beige", 0.85f, 0.77f, 0.60f},
      {"red", 0.72f, 0.10f, 0.10f},    {"blue", 0.12f, 0.28f, 0.72f},
      {"green", 0.18f, 0.52f, 0.22f},  {"yellow", 0.90f, 0.78f, 0.18f},
      {"orange", 0.90f, 0.48f, 0.12f}, {"purple", 0.45f, 0.22f, 0.58f},
      {"pink", 0.90f, 0.55f, 0.65f},   {"gold", 0.80f, 0.64f, 0.24f}};
  return kColours;
}

Eigen::Vector3f colourRgb(const std::string& name) {
  for (const ColourDef& c : colourTable()) {
    if (name == c.name) return {c.r, c.g, c.b};
  }
  return {0.5f, 0.5f, 0.5f};
}

const std::vector<Part>& partsOf(const std::string& label) {
  static const std::map<std::string, std::vector<Part>> kShapes = {
      {"bed",
       {part(-0.5, -0.5, 0, 0.5, 0.5, 0.55), part(-0.5, -0.5, 0.55, 0.5, -0.45, 1.0),
        part(-0.45, -0.42, 0.55, 0.45, -0.25, 0.62)}},
      {"sofa", sofa()},
      {"armchair", sofa()},
      {"chair", chair()},
      {"office chair", chair()},
      {"table", table()},
      {"dining table", table()},
      {"coffee table", table()},
      {"desk", table()},
      {"bench", table()},
      {"shelf", shelf()},
      {"bookshelf", shelf()},
      {"toilet", {part(-0.3, -0.2, 0, 0.3, 0.5, 0.5), part(-0.5, -0.5, 0, 0.5, -0.2, 1.0)}},
      {"sink", {part(-0.45, -0.5, 0, 0.45, 0.4, 0.88), part(-0.5, -0.5, 0.88, 0.5, 0.5, 1.0)}},
      {"bathtub",
       {part(-0.5, -0.5, 0, 0.5, 0.5, 0.2), part(-0.5, -0.5, 0.2, -0.42, 0.5, 1.0),
        part(0.42, -0.5, 0.2, 0.5, 0.5, 1.0), part(-0.42, -0.5, 0.2, 0.42, -0.45, 1.0),
        part(-0.42, 0.45, 0.2, 0.42, 0.5, 1.0)}},
      {"plant", {part(-0.3, -0.3, 0, 0.3, 0.3, 0.35), part(-0.5, -0.5, 0.35, 0.5, 0.5, 1.0)}},
      {"lamp",
       {part(-0.3, -0.3, 0, 0.3, 0.3, 0.04), part(-0.07, -0.07, 0.04, 0.07, 0.07, 0.75),
        part(-0.5, -0.5, 0.75, 0.5, 0.5, 1.0)}},
      {"counter", {part(-0.5, -0.45, 0, 0.5, 0.45, 0.94), part(-0.5, -0.5, 0.94, 0.5, 0.5, 1.0)}},
      {"stove", {part(-0.5, -0.5, 0, 0.5, 0.5, 0.9), part(-0.5, -0.5, 0.9, 0.5, -0.4, 1.0)}},
      {"tv stand", {part(-0.5, -0.5, 0.1, 0.5, 0.5, 1.0), part(-0.45, -0.45, 0, 0.45, 0.45, 0.1)}},
      {"tv", {part(-0.5, -0.2, 0.12, 0.5, 0.2, 1.0), part(-0.15, -0.5, 0, 0.15, 0.5, 0.12)}},
  };
  static const std::vector<Part> kBox = {part(-0.5, -0.5, 0, 0.5, 0.5, 1.0)};
  const auto it = kShapes.find(label);
  return it == kShapes.end() ? kBox : it->second;
}

}  // namespace navbridge::bridge::worldgen
