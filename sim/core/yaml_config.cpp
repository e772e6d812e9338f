#include "sim/core/yaml_config.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string_view>

#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::yaml {

std::string kindOf(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      break;
  }
  return "nothing";
}

YAML::Node parseMapping(const std::string& text, const std::string& source, const std::string& what,
                        bool empty_ok) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source, fmt::format("line {}, column {}", e.mark.line + 1, e.mark.column + 1),
                     "malformed YAML: " + e.msg);
  }
  if (empty_ok && (root.IsNull() || !root.IsDefined())) return YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) {
    throw InputError(source, "", "expected a mapping of " + what + ", got " + kindOf(root));
  }
  return root;
}

YAML::Node loadMapping(const std::string& path, const std::string& what, bool empty_ok) {
  return parseMapping(readFileText(path), path, what, empty_ok);
}

std::vector<Entry> entries(const YAML::Node& node, const std::string& source,
                           const std::string& prefix) {
  if (!node.IsMap()) throw InputError(source, prefix, "expected a mapping, got " + kindOf(node));
  std::vector<Entry> out;
  std::set<std::string> seen;
  for (const auto& kv : node) {
    if (!kv.first.IsScalar() || kv.first.Scalar().empty()) {
      throw InputError(source, prefix, "expected keys to be names, got " + kindOf(kv.first));
    }
    const std::string key = kv.first.Scalar();
    const std::string field = prefix.empty() ? key : prefix + "." + key;
    if (!seen.insert(key).second) throw InputError(source, field, "key given more than once");
    out.push_back({key, field, kv.second});
  }
  return out;
}

double number(const YAML::Node& node, const std::string& source, const std::string& field,
              double lo, double hi) {
  // A quoted scalar carries the tag "!": it is a string whatever it spells.
  if (!node.IsScalar() || node.Tag() == "!") {
    throw InputError(source, field, "expected a number, got " + kindOf(node));
  }
  const std::string& s = node.Scalar();
  const char* first = s.data();
  const char* last = s.data() + s.size();
  if (first != last && *first == '+') ++first;
  double v = 0.0;
  const std::string_view body(first, static_cast<std::size_t>(last - first));
  for (const char* special :
       {".inf", ".Inf", ".INF", "-.inf", "-.Inf", "-.INF", ".nan", ".NaN", ".NAN"}) {
    if (body == special) throw InputError(source, field, "expected a finite number, got " + s);
  }
  const auto [end, ec] = std::from_chars(first, last, v);
  if (first == last || ec != std::errc() || end != last) {
    throw InputError(source, field, "expected a number, got " + kindOf(node));
  }
  if (!std::isfinite(v)) throw InputError(source, field, "expected a finite number, got " + s);
  if (v < lo) throw InputError(source, field, fmt::format("must be >= {}, got {}", lo, s));
  if (v > hi) throw InputError(source, field, fmt::format("must be <= {}, got {}", hi, s));
  return v;
}

std::int64_t integer(const YAML::Node& node, const std::string& source, const std::string& field,
                     std::int64_t lo, std::int64_t hi) {
  const double v = number(node, source, field, static_cast<double>(lo), static_cast<double>(hi));
  if (v != std::floor(v)) {
    throw InputError(source, field, "expected an integer, got " + node.Scalar());
  }
  return static_cast<std::int64_t>(v);
}

bool boolean(const YAML::Node& node, const std::string& source, const std::string& field) {
  bool value = false;
  if (!node.IsScalar() || node.Tag() == "!" || !YAML::convert<bool>::decode(node, value)) {
    throw InputError(source, field, "expected true or false, got " + kindOf(node));
  }
  return value;
}

std::string string(const YAML::Node& node, const std::string& source, const std::string& field,
                   bool non_empty) {
  if (!node.IsScalar()) throw InputError(source, field, "expected a string, got " + kindOf(node));
  if (non_empty && node.Scalar().empty()) {
    throw InputError(source, field, "expected a non-empty string");
  }
  return node.Scalar();
}

std::vector<std::string> strings(const YAML::Node& node, const std::string& source,
                                 const std::string& field) {
  if (!node.IsSequence()) {
    throw InputError(source, field, "expected a list of strings, got " + kindOf(node));
  }
  std::vector<std::string> out;
  for (std::size_t i = 0; i < node.size(); ++i) {
    out.push_back(string(node[i], source, fmt::format("{}[{}]", field, i)));
  }
  return out;
}

}  // namespace navbridge::yaml
