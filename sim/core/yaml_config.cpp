#include "sim/core/yaml_config.h"

#include <fmt/format.h>

#include <cmath>

#include "sim/core/error.h"

namespace navbridge::bridge::internal {

YAML::Node loadYamlMapping(const std::string& path, const char* what) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path, "", "cannot open file");
  } catch (const YAML::Exception& e) {
    throw InputError(path, "line " + std::to_string(e.mark.line + 1), "malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) throw InputError(path, "", std::string("expected a mapping of ") + what);
  return root;
}

double yamlNumber(const YAML::Node& value, const std::string& path, const std::string& key,
                  double lo) {
  double x = 0.0;
  try {
    x = value.as<double>();
  } catch (const YAML::Exception&) {
    throw InputError(path, key, "expected a number");
  }
  if (!std::isfinite(x) || x < lo) throw InputError(path, key, fmt::format("must be >= {}", lo));
  return x;
}

}  // namespace navbridge::bridge::internal
