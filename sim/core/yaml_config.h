#pragma once

// Strict reading of the bridge's YAML settings files (planner, controller). Internal: public
// headers do not include it, so yaml-cpp stays out of the API.

#include <yaml-cpp/yaml.h>

#include <string>

namespace navbridge::bridge::internal {

/// Loads `path` and checks that it holds a mapping; InputError (file, line) otherwise. `what`
/// names the settings in the message ("planner settings").
YAML::Node loadYamlMapping(const std::string& path, const char* what);

/// The finite number at `value`, at least `lo`; InputError naming `path` and `key` otherwise.
double yamlNumber(const YAML::Node& value, const std::string& path, const std::string& key,
                  double lo);

}  // namespace navbridge::bridge::internal
