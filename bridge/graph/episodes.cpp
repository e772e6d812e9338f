#include "bridge/graph/episodes.h"

#include <fmt/format.h>

#include <filesystem>
#include <unordered_set>

#include "bridge/graph/nav_graph.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {
namespace {

// Text of an id field that may be a string or an integer.
std::string idText(const JsonCursor& c) {
  if (c.json().is_string()) {
    std::string s = c.asString();
    if (s.empty()) c.fail("empty id");
    return s;
  }
  if (c.json().is_number_integer() || c.json().is_number_unsigned()) return c.json().dump();
  c.fail("expected an id (string or integer), got " + jsonTypeName(c.json()));
}

std::vector<std::string> viewpointList(const JsonCursor& c) {
  const std::size_t n = c.arraySize();
  if (n == 0) c.fail("empty path");
  std::vector<std::string> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) out.push_back(c[i].asString());
  return out;
}

// RxR guide records may lack a heading (0 then); an R2R record must have one (`required`): a
// silent 0 would start every episode facing +y.
double headingOf(const JsonCursor& rec, bool required) {
  if (!required && !rec.has("heading")) return 0.0;
  return rec["heading"].asDouble();  // "missing field" when required and absent
}

void readR2R(const JsonCursor& rec, const std::string& source, std::vector<Episode>& out) {
  const std::string path_id = idText(rec["path_id"]);
  const std::string scan = rec["scan"].asString();
  const auto path = viewpointList(rec["path"]);
  const double heading = headingOf(rec, true);
  std::optional<double> distance;
  if (rec.has("distance")) distance = rec["distance"].asDouble();
  const JsonCursor instr = rec["instructions"];
  const std::size_t k_count = instr.arraySize();
  if (k_count == 0) instr.fail("no instructions");
  for (std::size_t k = 0; k < k_count; ++k) {
    Episode e;
    e.instr_id = path_id + "_" + std::to_string(k);
    e.path_id = path_id;
    e.scan = scan;
    e.path = path;
    e.heading_rad = heading;
    e.instruction = instr[k].asString();
    e.distance_m = distance;
    e.source = source;
    e.field = rec.path();
    out.push_back(std::move(e));
  }
}

void readRxR(const JsonCursor& rec, const std::string& source, std::vector<Episode>& out) {
  Episode e;
  e.instr_id = idText(rec["instruction_id"]);
  e.path_id = rec.has("path_id") ? idText(rec["path_id"]) : e.instr_id;
  e.scan = rec["scan"].asString();
  e.path = viewpointList(rec["path"]);
  e.heading_rad = headingOf(rec, false);
  e.instruction = rec["instruction"].asString();
  if (rec.has("language")) e.language = rec["language"].asString();
  if (rec.has("split")) e.split = rec["split"].asString();
  e.source = source;
  e.field = rec.path();
  out.push_back(std::move(e));
}

void readEpisodeRecord(const JsonCursor& rec, const std::string& source,
                       std::vector<Episode>& out) {
  rec.expectObject();
  if (rec.has("instructions")) {
    readR2R(rec, source, out);
  } else if (rec.has("instruction_id") || rec.has("instruction")) {
    readRxR(rec, source, out);
  } else {
    rec.fail(
        "not an episode: expected R2R fields (path_id, scan, path, heading, instructions) or "
        "RxR fields (instruction_id, scan, path, heading, instruction)");
  }
}

bool looksLikeJsonLines(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  return first != std::string::npos && text[first] == '{';
}

std::string baseName(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

}  // namespace

std::vector<Episode> parseEpisodes(const std::string& text, const std::string& source) {
  std::vector<Episode> out;
  if (looksLikeJsonLines(text)) {
    const auto docs = parseJsonLines(text, source);
    std::size_t line = 0;
    for (const auto& doc : docs) {
      // parseJsonLines skips blank lines; name records by their position among documents.
      readEpisodeRecord(JsonCursor(doc, source, "record " + std::to_string(++line)), source, out);
    }
  } else {
    const Json doc = parseJson(text, source);
    const JsonCursor top(doc, source);
    if (!top.isArray()) top.fail("expected an array of episodes, got " + jsonTypeName(doc));
    for (std::size_t i = 0; i < top.arraySize(); ++i) readEpisodeRecord(top[i], source, out);
  }
  if (out.empty()) throw InputError(source, "", "no episodes");
  std::unordered_set<std::string> ids;
  for (const auto& e : out) {
    if (!ids.insert(e.instr_id).second) {
      throw InputError(source, e.field, "duplicate instruction id " + e.instr_id);
    }
  }
  return out;
}

std::vector<Episode> loadEpisodes(const std::string& path) {
  return parseEpisodes(readFileText(path), baseName(path));
}

void validateEpisodes(const std::vector<Episode>& episodes, const NavGraphSet& graphs) {
  for (const auto& e : episodes) {
    const NavGraph* g = graphs.find(e.scan);
    if (!g) {
      throw InputError(
          e.source, e.field + ".scan",
          fmt::format("unknown scan {} (not in {})", e.scan,
                      graphs.directory().empty() ? "the loaded graphs" : graphs.directory()));
    }
    for (std::size_t i = 0; i < e.path.size(); ++i) {
      const auto ix = g->find(e.path[i]);
      const std::string field = fmt::format("{}.path[{}]", e.field, i);
      if (!ix)
        throw InputError(e.source, field, "unknown viewpoint " + e.path[i] + " in scan " + e.scan);
      if (!g->included(*ix)) {
        throw InputError(e.source, field,
                         "viewpoint " + e.path[i] + " is excluded from the connectivity graph");
      }
    }
  }
}

void validateReferenceHops(const std::vector<Episode>& episodes, const NavGraphSet& graphs) {
  for (const auto& e : episodes) {
    const NavGraph* g = graphs.find(e.scan);
    if (!g) continue;  // validateEpisodes reports it
    for (std::size_t i = 1; i < e.path.size(); ++i) {
      const auto a = g->find(e.path[i - 1]);
      const auto b = g->find(e.path[i]);
      if (!a || !b || *a == *b || g->adjacent(*a, *b)) continue;
      throw InputError(e.source, fmt::format("instr_id {}: path[{}]", e.instr_id, i),
                       fmt::format("the reference hop {} -> {} is not an edge of scan {}'s graph "
                                   "(reference paths must follow edges; `navbridge validate` "
                                   "lists such paths)",
                                   e.path[i - 1], e.path[i], e.scan));
    }
  }
}

namespace {

Prediction readPrediction(const JsonCursor& rec) {
  rec.expectObject();
  Prediction p;
  p.field = rec.path();
  if (rec.has("instr_id")) {
    p.instr_id = idText(rec["instr_id"]);
  } else if (rec.has("instruction_id")) {
    p.instr_id = idText(rec["instruction_id"]);
  } else {
    rec["instr_id"];  // throws "missing field"
  }
  const bool has_traj = rec.has("trajectory");
  const JsonCursor traj = has_traj ? rec["trajectory"] : rec["path"];
  const std::size_t n = traj.arraySize();
  if (n == 0) traj.fail("empty trajectory");
  p.viewpoints.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const JsonCursor step = traj[i];
    if (step.json().is_string()) {
      if (!p.headings_rad.empty())
        step.fail("expected [viewpoint, heading, elevation] like the other entries");
      p.viewpoints.push_back(step.asString());
      continue;
    }
    if (!step.isArray()) {
      step.fail("expected [viewpoint, heading, elevation] or a viewpoint id, got " +
                jsonTypeName(step.json()));
    }
    if (i > 0 && p.headings_rad.size() != i)
      step.fail("expected a viewpoint id like the other entries");
    const std::size_t len = step.arraySize();
    if (len != 3)
      step.fail(fmt::format("expected [viewpoint, heading, elevation], got {} elements", len));
    p.viewpoints.push_back(step[0].asString());
    p.headings_rad.push_back(step[1].asDouble());
    p.elevations_rad.push_back(step[2].asDouble());
  }
  return p;
}

}  // namespace

std::vector<Prediction> parsePredictions(const std::string& text, const std::string& source) {
  std::vector<Prediction> out;
  if (looksLikeJsonLines(text)) {
    const auto docs = parseJsonLines(text, source);
    std::size_t line = 0;
    for (const auto& doc : docs) {
      out.push_back(readPrediction(JsonCursor(doc, source, "record " + std::to_string(++line))));
    }
  } else {
    const Json doc = parseJson(text, source);
    const JsonCursor top(doc, source);
    if (!top.isArray()) top.fail("expected an array of predictions, got " + jsonTypeName(doc));
    for (std::size_t i = 0; i < top.arraySize(); ++i) out.push_back(readPrediction(top[i]));
  }
  if (out.empty()) throw InputError(source, "", "no predictions");
  std::unordered_set<std::string> ids;
  for (const auto& p : out) {
    if (!ids.insert(p.instr_id).second) {
      throw InputError(source, p.field + ".instr_id", "duplicate instr_id " + p.instr_id);
    }
  }
  return out;
}

std::vector<Prediction> loadPredictions(const std::string& path) {
  return parsePredictions(readFileText(path), baseName(path));
}

}  // namespace navbridge::bridge
