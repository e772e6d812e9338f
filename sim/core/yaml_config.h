#pragma once

// The one strict reader of YAML settings files (robots, worlds, render, planner, controller,
// noise, training). Internal: public headers do not include it, so yaml-cpp stays out of the API.
// Every failure is an InputError naming the file and the field (or line and column).

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace navbridge::yaml {

/// How `node` reads in a message: 'text' for a scalar, a list, a mapping, nothing.
std::string kindOf(const YAML::Node& node);

/// Parses `text` (read from `source`) and checks that it is a mapping of `what` ("planner
/// settings"); with `empty_ok`, an empty document is an empty mapping.
YAML::Node parseMapping(const std::string& text, const std::string& source, const std::string& what,
                        bool empty_ok = false);

/// Reads the file `path` and parses it as parseMapping does.
YAML::Node loadMapping(const std::string& path, const std::string& what, bool empty_ok = false);

/// One entry of a mapping: its key, its field name for messages (prefix.key), its value.
struct Entry {
  std::string key;
  std::string field;
  YAML::Node value;
};

/// The entries of the mapping `node` (field `prefix`, "" at the top level), in file order;
/// a key that is not a name or is given twice is an error.
std::vector<Entry> entries(const YAML::Node& node, const std::string& source,
                           const std::string& prefix = "");

/// A plain (unquoted) scalar that reads completely as a finite number in [lo, hi].
double number(const YAML::Node& node, const std::string& source, const std::string& field,
              double lo = -std::numeric_limits<double>::infinity(),
              double hi = std::numeric_limits<double>::infinity());

/// number() with no fractional part.
std::int64_t integer(const YAML::Node& node, const std::string& source, const std::string& field,
                     std::int64_t lo, std::int64_t hi);

/// true or false (YAML's spellings).
bool boolean(const YAML::Node& node, const std::string& source, const std::string& field);

/// A scalar's text; with `non_empty`, an empty one is an error.
std::string string(const YAML::Node& node, const std::string& source, const std::string& field,
                   bool non_empty = false);

/// A list of scalars' texts.
std::vector<std::string> strings(const YAML::Node& node, const std::string& source,
                                 const std::string& field);

}  // namespace navbridge::yaml
