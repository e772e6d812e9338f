#include "bridge/graph/vlnce_episodes.h"

#include <zlib.h>

#include <Eigen/Geometry>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "bridge/graph/nav_graph.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"

namespace navbridge::bridge {
namespace {

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

Eigen::Vector3d readPoint(const JsonCursor& c) {
  if (c.arraySize() != 3)
    c.fail("expected [x, y, z], got " + std::to_string(c.arraySize()) + " numbers");
  return Eigen::Vector3d(c[0].asDouble(), c[1].asDouble(), c[2].asDouble());
}

Json pointJson(const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d p_H = habitatFromWorld(p_W);
  return Json::array({p_H.x(), p_H.y(), p_H.z()});
}

// An id: an integer, or a string of digits (Habitat keeps episode ids as strings).
std::int64_t readId(const JsonCursor& c) {
  if (c.json().is_string()) {
    const std::string s = c.asString();
    if (s.empty() || s.size() > 18 || s.find_first_not_of("0123456789") != std::string::npos)
      c.fail("expected an integer id, got \"" + s + "\"");
    return std::stoll(s);
  }
  return c.asInt();
}

VlnceInstruction readInstruction(const JsonCursor& c) {
  c.expectObject();
  VlnceInstruction out;
  out.text = c["instruction_text"].asString();
  for (const auto& [key, value] : c.json().items()) {
    const JsonCursor m = c[key];
    if (key == "instruction_text") continue;
    if (key == "instruction_tokens") {
      std::vector<std::int64_t> tokens;
      for (std::size_t i = 0; i < m.arraySize(); ++i) tokens.push_back(m[i].asInt());
      out.tokens = std::move(tokens);
    } else if (key == "instruction_id") {
      out.instruction_id = value.is_string() ? m.asString() : std::to_string(m.asInt());
    } else if (key == "language") {
      out.language = m.asString();
    } else {
      out.extra[key] = value;
    }
  }
  return out;
}

VlnceEpisode readEpisode(const JsonCursor& c) {
  c.expectObject();
  VlnceEpisode e;
  e.episode_id = readId(c["episode_id"]);
  e.trajectory_id = readId(c["trajectory_id"]);
  e.scene_id = c["scene_id"].asString();
  e.scan = scanOfSceneId(e.scene_id, c.source(), c["scene_id"].path());
  e.start_W = worldFromHabitat(readPoint(c["start_position"]));
  const JsonCursor rot = c["start_rotation"];
  if (rot.arraySize() != 4) rot.fail("expected a quaternion [x, y, z, w]");
  double norm2 = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    e.start_rotation[i] = rot[i].asDouble();
    norm2 += e.start_rotation[i] * e.start_rotation[i];
  }
  if (!(norm2 > 1e-12)) rot.fail("the quaternion is zero");
  {
    // The forward axis must not point straight up or down: it would have no heading.
    Eigen::Quaterniond q(e.start_rotation[3], e.start_rotation[0], e.start_rotation[1],
                         e.start_rotation[2]);
    const Eigen::Vector3d f_H = q.normalized() * Eigen::Vector3d(0.0, 0.0, -1.0);
    if (std::hypot(f_H.x(), f_H.z()) < 1e-9)
      rot.fail("the rotation points the agent straight up or down (no heading)");
  }
  const JsonCursor info = c["info"];
  info.expectObject();
  for (const auto& [key, value] : info.json().items()) {
    if (key == "geodesic_distance") {
      e.geodesic_distance_m = info[key].asDouble();
    } else {
      e.info_extra[key] = value;
    }
  }
  const JsonCursor goals = c["goals"];
  if (goals.arraySize() == 0) goals.fail("expected at least one goal");
  for (std::size_t i = 0; i < goals.arraySize(); ++i) {
    const JsonCursor g = goals[i];
    g.expectObject();
    VlnceGoal goal;
    goal.position_W = worldFromHabitat(readPoint(g["position"]));
    goal.radius_m = g["radius"].asDouble();
    if (!(goal.radius_m > 0.0)) g["radius"].fail("expected a positive radius in metres");
    e.goals.push_back(goal);
  }
  const JsonCursor path = c["reference_path"];
  for (std::size_t i = 0; i < path.arraySize(); ++i)
    e.reference_path_W.push_back(worldFromHabitat(readPoint(path[i])));
  e.instruction = readInstruction(c["instruction"]);
  static const std::set<std::string> kKnown = {"episode_id",     "trajectory_id",  "scene_id",
                                               "start_position", "start_rotation", "info",
                                               "goals",          "reference_path", "instruction"};
  for (const auto& [key, value] : c.json().items()) {
    if (kKnown.count(key) == 0) e.extra[key] = value;
  }
  return e;
}

Json instructionJson(const VlnceInstruction& in) {
  Json out = in.extra;
  if (in.instruction_id) out["instruction_id"] = *in.instruction_id;
  if (in.language) out["language"] = *in.language;
  out["instruction_text"] = in.text;
  if (in.tokens) out["instruction_tokens"] = *in.tokens;
  return out;
}

Json episodeJson(const VlnceEpisode& e) {
  Json out = e.extra;
  out["episode_id"] = e.episode_id;
  out["trajectory_id"] = e.trajectory_id;
  out["scene_id"] = e.scene_id;
  out["start_position"] = pointJson(e.start_W);
  out["start_rotation"] = Json::array(
      {e.start_rotation[0], e.start_rotation[1], e.start_rotation[2], e.start_rotation[3]});
  Json info = e.info_extra;
  if (e.geodesic_distance_m) info["geodesic_distance"] = *e.geodesic_distance_m;
  out["info"] = info;
  Json goals = Json::array();
  for (const auto& g : e.goals) {
    Json goal = Json::object();
    goal["position"] = pointJson(g.position_W);
    goal["radius"] = g.radius_m;
    goals.push_back(goal);
  }
  out["goals"] = goals;
  Json path = Json::array();
  for (const auto& p : e.reference_path_W) path.push_back(pointJson(p));
  out["reference_path"] = path;
  out["instruction"] = instructionJson(e.instruction);
  return out;
}

VlnceEpisodeFile fromJson(const Json& doc, const std::string& source) {
  const JsonCursor root(doc, source);
  if (!root.isObject())
    root.fail("expected a VLN-CE episode file: an object {\"episodes\": [...]}, got " +
              jsonTypeName(doc));
  const JsonCursor episodes = root["episodes"];
  if (episodes.arraySize() == 0) episodes.fail("the file has no episodes");
  VlnceEpisodeFile out;
  std::set<std::int64_t> ids;
  for (std::size_t i = 0; i < episodes.arraySize(); ++i) {
    out.episodes.push_back(readEpisode(episodes[i]));
    if (!ids.insert(out.episodes.back().episode_id).second)
      episodes[i]["episode_id"].fail(
          "episode_id " + std::to_string(out.episodes.back().episode_id) + " is given twice");
  }
  if (root.has("instruction_vocab")) {
    root["instruction_vocab"].expectObject();
    out.instruction_vocab = doc.at("instruction_vocab");
  }
  return out;
}

}  // namespace

bool operator==(const VlnceInstruction& a, const VlnceInstruction& b) {
  return a.text == b.text && a.tokens == b.tokens && a.instruction_id == b.instruction_id &&
         a.language == b.language && a.extra == b.extra;
}

bool operator==(const VlnceEpisode& a, const VlnceEpisode& b) {
  if (a.goals.size() != b.goals.size()) return false;
  for (std::size_t i = 0; i < a.goals.size(); ++i) {
    if (a.goals[i].position_W != b.goals[i].position_W ||
        a.goals[i].radius_m != b.goals[i].radius_m)
      return false;
  }
  return a.episode_id == b.episode_id && a.trajectory_id == b.trajectory_id &&
         a.scene_id == b.scene_id && a.scan == b.scan && a.start_W == b.start_W &&
         a.start_rotation == b.start_rotation && a.reference_path_W == b.reference_path_W &&
         a.geodesic_distance_m == b.geodesic_distance_m && a.info_extra == b.info_extra &&
         a.instruction == b.instruction && a.extra == b.extra;
}

Eigen::Vector3d habitatFromWorld(const Eigen::Vector3d& p_W) {
  return Eigen::Vector3d(p_W.x(), p_W.z(), -p_W.y());
}

Eigen::Vector3d worldFromHabitat(const Eigen::Vector3d& p_H) {
  return Eigen::Vector3d(p_H.x(), -p_H.z(), p_H.y());
}

double vlnceHeading(const std::array<double, 4>& r) {
  const Eigen::Quaterniond q(r[3], r[0], r[1], r[2]);
  NAVBRIDGE_CHECK(q.norm() > 0.0, "zero quaternion");
  // The agent looks along -z_H; its heading is that of the forward axis's horizontal part in W.
  const Eigen::Vector3d f_W = worldFromHabitat(q.normalized() * Eigen::Vector3d(0.0, 0.0, -1.0));
  NAVBRIDGE_CHECK(std::hypot(f_W.x(), f_W.y()) > 0.0, "the forward axis is vertical");
  return headingOf(f_W.x(), f_W.y());
}

std::array<double, 4> vlnceRotation(double heading_rad) {
  const double half = -0.5 * heading_rad;
  return {0.0, std::sin(half), 0.0, std::cos(half)};
}

std::string scanOfSceneId(const std::string& scene_id, const std::string& source,
                          const std::string& field) {
  const std::string scan = std::filesystem::path(scene_id).stem().string();
  if (scan.empty())
    throw InputError(
        source, field,
        "expected a scene file such as mp3d/<scan>/<scan>.glb, got \"" + scene_id + "\"");
  return scan;
}

VlnceEpisodeFile parseVlnceEpisodes(const std::string& text, const std::string& source) {
  return fromJson(parseJson(text, source), source);
}

std::optional<VlnceEpisodeFile> vlnceEpisodesIn(const std::string& text,
                                                const std::string& source) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || text[first] != '{') return std::nullopt;
  // JSON Lines fail to parse as one document: not a VLN-CE file.
  Json doc = Json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_object() || !doc.contains("episodes")) return std::nullopt;
  return fromJson(doc, source);
}

std::vector<Episode> graphEpisodesFromVlnce(const VlnceEpisodeFile& file, const NavGraphSet& graphs,
                                            const std::string& source) {
  std::vector<Episode> out;
  const auto nearest = [](const NavGraph& g, const Eigen::Vector3d& p_W) {
    int best = -1;
    double best_d = 0.0;
    for (int i = 0; i < g.size(); ++i) {
      if (!g.included(i)) continue;
      const double d = (g.floorPoint(i) - p_W).squaredNorm();
      if (best < 0 || d < best_d) {
        best = i;
        best_d = d;
      }
    }
    return best;
  };
  for (std::size_t i = 0; i < file.episodes.size(); ++i) {
    const VlnceEpisode& v = file.episodes[i];
    const std::string field = "episodes[" + std::to_string(i) + "]";
    const NavGraph* g = graphs.find(v.scan);
    if (g == nullptr)
      throw InputError(source, field + ".scene_id", "scan " + v.scan + " is not loaded");
    const int start = nearest(*g, v.start_W);
    const int goal = nearest(
        *g, v.reference_path_W.empty() ? v.goals.front().position_W : v.reference_path_W.back());
    if (start < 0) throw InputError(source, field, "scan " + v.scan + " has no included node");
    const std::vector<int> path = g->shortestPath(start, goal);
    if (path.empty())
      throw InputError(source, field,
                       "the goal's nearest node " + g->viewpointId(goal) +
                           " is not reachable from the start's nearest node " +
                           g->viewpointId(start) + " on the graph");
    Episode e;
    e.instr_id = v.instruction.instruction_id.value_or(std::to_string(v.episode_id));
    e.path_id = std::to_string(v.trajectory_id);
    e.scan = v.scan;
    for (int n : path) e.path.push_back(g->viewpointId(n));
    e.heading_rad = vlnceHeading(v.start_rotation);
    e.instruction = v.instruction.text;
    e.distance_m = v.geodesic_distance_m;
    e.language = v.instruction.language.value_or("");
    e.source = source;
    e.field = field;
    // Scored against the episode's own goal (on the floor), not the node nearest it.
    if (!v.goals.empty()) {
      const Eigen::Vector3d& p = v.goals.front().position_W;
      e.goal_position = std::array<double, 3>{p.x(), p.y(), p.z()};
    }
    out.push_back(std::move(e));
  }
  return out;
}

VlnceEpisodeFile loadVlnceEpisodes(const std::string& path) {
  return parseVlnceEpisodes(readFileText(path), path);
}

std::string vlnceEpisodesJson(const VlnceEpisodeFile& file) {
  Json doc = Json::object();
  Json episodes = Json::array();
  for (const auto& e : file.episodes) episodes.push_back(episodeJson(e));
  doc["episodes"] = std::move(episodes);
  if (!file.instruction_vocab.is_null()) doc["instruction_vocab"] = file.instruction_vocab;
  return doc.dump();
}

void writeVlnceEpisodes(const VlnceEpisodeFile& file, const std::string& path) {
  const std::string text = vlnceEpisodesJson(file);
  if (endsWith(path, ".gz")) {
    gzFile f = gzopen(path.c_str(), "wb");
    if (f == nullptr) throw InputError(path, "", "cannot open the file for writing");
    std::size_t done = 0;
    bool ok = true;
    while (ok && done < text.size()) {
      const unsigned chunk =
          static_cast<unsigned>(std::min<std::size_t>(text.size() - done, 1u << 20));
      ok = gzwrite(f, text.data() + done, chunk) == static_cast<int>(chunk);
      done += chunk;
    }
    if (gzclose(f) != Z_OK || !ok) throw InputError(path, "", "cannot write the file");
    return;
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path, "", "cannot open the file for writing");
  out << text;
  if (!out) throw InputError(path, "", "cannot write the file");
}

std::vector<std::string> tokenizeInstruction(const std::string& text) {
  std::string s;
  for (char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    s += (c < 0x80) ? static_cast<char>(std::tolower(c)) : ch;
  }
  std::string kept;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.compare(i, 2, "'s") == 0) kept += ' ';
    if (s[i] != ',' && s[i] != '?') kept += s[i];
  }
  const auto word = [](char ch) {
    const auto c = static_cast<unsigned char>(ch);
    return c >= 0x80 || std::isalnum(c) || c == '_' || c == '-';
  };
  const auto strip = [](const std::string& t) {
    const auto b = t.find_first_not_of(" \t\n\r\f\v");
    if (b == std::string::npos) return std::string();
    return t.substr(b, t.find_last_not_of(" \t\n\r\f\v") - b + 1);
  };
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < kept.size()) {
    const bool w = word(kept[i]);
    std::size_t j = i;
    while (j < kept.size() && word(kept[j]) == w) ++j;
    std::string t = strip(kept.substr(i, j - i));
    if (!t.empty()) out.push_back(std::move(t));
    i = j;
  }
  return out;
}

Json instructionVocab(const std::vector<std::string>& texts) {
  std::set<std::string> words;
  for (const auto& t : texts) {
    for (auto& w : tokenizeInstruction(t)) words.insert(std::move(w));
  }
  std::vector<std::string> list = {"<pad>", "<unk>", "<s>", "</s>"};
  for (const auto& w : words) {
    if (w != "<pad>" && w != "<unk>" && w != "<s>" && w != "</s>") list.push_back(w);
  }
  Json index = Json::object();
  for (std::size_t k = 0; k < list.size(); ++k) index[list[k]] = k;
  Json vocab = Json::object();
  vocab["word_list"] = list;
  vocab["word2idx_dict"] = index;
  vocab["itos"] = list;
  vocab["stoi"] = index;
  vocab["num_vocab"] = list.size();
  vocab["UNK_INDEX"] = kVlnceUnkIndex;
  vocab["PAD_INDEX"] = kVlncePadIndex;
  return vocab;
}

std::vector<std::int64_t> instructionTokens(const std::string& text, const Json& vocab,
                                            std::size_t count) {
  NAVBRIDGE_CHECK(vocab.is_object() && vocab.contains("word_list"), "a vocabulary has a word_list");
  std::map<std::string, std::int64_t> index;
  const Json& list = vocab["word_list"];
  for (std::size_t k = 0; k < list.size(); ++k)
    index.emplace(list[k].get<std::string>(), static_cast<std::int64_t>(k));
  const auto unk = index.find("<unk>");
  const auto pad = index.find("<pad>");
  std::vector<std::int64_t> out;
  for (const auto& w : tokenizeInstruction(text)) {
    if (out.size() == count) break;
    const auto it = index.find(w);
    out.push_back(it != index.end() ? it->second
                                    : (unk != index.end() ? unk->second : kVlnceUnkIndex));
  }
  out.resize(count, pad != index.end() ? pad->second : kVlncePadIndex);
  return out;
}

bool isVlnceEpisodeFile(const std::string& path) {
  try {
    return !loadVlnceEpisodes(path).episodes.empty();
  } catch (const InputError&) {
    return false;
  }
}

}  // namespace navbridge::bridge
