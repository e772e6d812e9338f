#include "bridge/episode/record.h"

#include <cmath>
#include <limits>
#include <ostream>

#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {

BridgeMode parseBridgeMode(const std::string& text, const std::string& source) {
  for (const auto& [mode, name] : kBridgeModeNames) {
    if (name == text) return mode;
  }
  throw InputError(source, "", "expected teleport, kinematic or physics, got " + text);
}

const char* bridgeModeName(BridgeMode mode) {
  for (const auto& [m, name] : kBridgeModeNames) {
    if (m == mode) return name.data();
  }
  NAVBRIDGE_CHECK(false, "BridgeMode without a name");
  return "";
}

std::string_view episodeEndName(EpisodeEnd end) {
  for (const auto& [e, name] : kEpisodeEndNames) {
    if (e == end) return name;
  }
  NAVBRIDGE_CHECK(false, "EpisodeEnd without a name");
  return {};
}

std::ostream& operator<<(std::ostream& os, EpisodeEnd end) { return os << episodeEndName(end); }

std::ostream& operator<<(std::ostream& os, BridgeMode mode) { return os << bridgeModeName(mode); }

std::optional<EpisodeEnd> parseEpisodeEnd(std::string_view name) {
  for (const auto& [e, n] : kEpisodeEndNames) {
    if (n == name) return e;
  }
  return std::nullopt;
}

void scoreAsFailure(EpisodeRecord& r) {
  EpisodeMetrics& d = r.discrete;
  d.success = d.oracle_success = d.spl = d.spl_ref_length = d.ndtw = d.sdtw = d.cls = 0.0;
  ContinuousMetrics& c = r.continuous;
  c.success = c.spl = c.ndtw = 0.0;
  if (c.oracle_success) c.oracle_success = 0.0;
  if (c.sdtw) c.sdtw = 0.0;
}

std::string recordToJson(const EpisodeRecord& r) {
  auto num = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
  Json o = Json::object();
  o["instr_id"] = r.instr_id;
  o["scan"] = r.scan;
  if (!r.split.empty()) o["split"] = r.split;
  o["mode"] = bridgeModeName(r.mode);
  o["agent"] = r.agent;
  o["end"] = episodeEndName(r.end);
  if (!r.error.empty()) o["error"] = r.error;
  if (!r.stop_reason.empty()) o["stop_reason"] = r.stop_reason;
  if (r.action_space != "graph") o["action_space"] = r.action_space;
  if (r.fell) o["fell"] = true;
  if (r.stuck) {
    o["stuck"] = true;
    o["stuck_action"] = r.stuck_action;
  }
  o["reference_path"] = r.reference_path;
  o["discrete_path"] = r.discrete_path;
  Json traj = Json::array();
  for (const auto& p : r.trajectory) {
    traj.push_back({p.t_s, p.p_W.x(), p.p_W.y(), p.p_W.z(), p.heading_rad});
  }
  o["trajectory"] = std::move(traj);  // [t_s, x, y, z, heading_rad] of the floor point
  Json actions = Json::array();
  for (const auto& a : r.actions) {
    Json j = {{"step", a.step},
              {"target", a.target},
              {"plan", a.plan},
              {"straight", a.straight},
              {"outcome", actionOutcomeName(a.outcome)},
              {"localised", a.localised},
              {"off_graph", a.off_graph},
              {"contacts", a.contacts},
              {"path_length_m", a.path_length_m},
              {"sim_time_s", a.sim_time_s},
              {"localise_distance_m", a.localise_distance_m}};
    if (!a.reason.empty()) j["reason"] = a.reason;
    if (!a.move.empty()) {
      j["move"] = a.move;
      j["move_heading_rad"] = a.move_heading_rad;
      j["move_distance_m"] = a.move_distance_m;
    }
    if (a.blocking_object >= 0) j["blocking_object"] = a.blocking_object;
    if (!a.blocking_cause.empty()) j["blocking_cause"] = a.blocking_cause;
    if (r.noisy) {
      j["noise"] = {{"along_m", a.motion_error.along_m},
                    {"across_m", a.motion_error.across_m},
                    {"yaw_rad", a.motion_error.yaw_rad},
                    {"slip_linear", a.slip_linear},
                    {"slip_angular", a.slip_angular},
                    {"localisation_error_m", a.localisation_error_m},
                    {"localisation_error_rad", a.localisation_error_rad}};
    }
    if (!a.planned_path.empty()) {
      Json plan = Json::array();
      for (const auto& p : a.planned_path) plan.push_back({p.x(), p.y(), p.z()});
      j["planned_path"] = std::move(plan);  // [x, y, z] waypoints
    }
    actions.push_back(std::move(j));
  }
  o["actions"] = std::move(actions);
  o["contacts"] = r.contacts;
  Json contact_points = Json::array();
  for (const auto& c : r.contact_points) {
    contact_points.push_back({{"t_s", c.t_s},
                              {"p", {c.p_W.x(), c.p_W.y(), c.p_W.z()}},
                              {"object_id", c.object_id >= 0 ? Json(c.object_id) : Json(nullptr)}});
  }
  o["contact_points"] = std::move(contact_points);
  o["true_path_length_m"] = r.continuous.trajectory_length;
  o["sim_time_s"] = r.sim_time_s;
  o["first_failure"] = r.first_failure;
  const EpisodeMetrics& d = r.discrete;
  o["discrete"] = {{"trajectory_length", num(d.trajectory_length)},
                   {"navigation_error", num(d.navigation_error)},
                   {"oracle_error", num(d.oracle_error)},
                   {"success", d.success},
                   {"oracle_success", d.oracle_success},
                   {"spl", d.spl},
                   {"spl_ref_length", d.spl_ref_length},
                   {"ndtw", d.ndtw},
                   {"sdtw", d.sdtw},
                   {"cls", d.cls},
                   {"steps", d.steps}};
  const ContinuousMetrics& c = r.continuous;
  o["continuous"] = {{"trajectory_length", c.trajectory_length},
                     {"navigation_error", num(c.navigation_error)},
                     {"navigation_error_euclidean", c.navigation_error_euclidean},
                     {"success", c.success},
                     {"spl", c.spl},
                     {"ndtw", c.ndtw},
                     {"collisions", c.collisions}};
  if (c.oracle_success) o["continuous"]["oracle_success"] = *c.oracle_success;
  if (c.sdtw) o["continuous"]["sdtw"] = *c.sdtw;
  return o.dump();
}

namespace {

// A metric that may be null (written for a non-finite value).
double metric(const JsonCursor& c) {
  return c.json().is_null() ? std::numeric_limits<double>::infinity() : c.asDouble();
}

Eigen::Vector3d point3(const JsonCursor& c) {
  return {c[0].asDouble(), c[1].asDouble(), c[2].asDouble()};
}

// Whether `a` is an array of `size` finite numbers. Records hold thousands of samples: they are
// read straight from the JSON, and only a malformed one goes through a cursor (for its message).
bool finiteNumbers(const Json& a, std::size_t size) {
  if (!a.is_array() || a.size() != size) return false;
  for (const Json& v : a) {
    if (!v.is_number() || !std::isfinite(v.get<double>())) return false;
  }
  return true;
}

// Calls f on each element of `c`, an array of arrays of `size` finite numbers; InputError for
// the first malformed one, which should have been `expected`.
template <typename F>
void forEachSample(const JsonCursor& c, std::size_t size, const char* expected, F&& f) {
  const std::size_t n = c.arraySize();
  const Json& a = c.json();
  for (std::size_t i = 0; i < n; ++i) {
    const Json& p = a[i];
    if (!finiteNumbers(p, size)) {
      const JsonCursor bad = c[i];
      if (bad.arraySize() != size) bad.fail(std::string("expected ") + expected);
      for (std::size_t k = 0; k < size; ++k) bad[k].asDouble();  // throws for the bad number
    }
    f(p);
  }
}

std::vector<std::string> strings(const JsonCursor& c) {
  std::vector<std::string> out;
  out.reserve(c.arraySize());
  for (std::size_t i = 0; i < c.arraySize(); ++i) out.push_back(c[i].asString());
  return out;
}

}  // namespace

EpisodeRecord recordFromJson(std::string_view line, const std::string& source) {
  const Json j = parseJson(std::string(line), source);
  const JsonCursor c(j, source);
  c.expectObject();
  EpisodeRecord r;
  r.instr_id = c["instr_id"].asString();
  r.scan = c["scan"].asString();
  if (c.has("split")) r.split = c["split"].asString();
  r.mode = parseBridgeMode(c["mode"].asString(), source + ": mode");
  r.agent = c["agent"].asString();
  const JsonCursor end = c["end"];
  if (const auto e = parseEpisodeEnd(end.asString())) {
    r.end = *e;
  } else {
    end.fail("expected stop, max-actions, fell or error, got " + end.asString());
  }
  if (c.has("error")) r.error = c["error"].asString();
  if (c.has("stop_reason")) r.stop_reason = c["stop_reason"].asString();
  if (c.has("action_space")) {
    const JsonCursor space = c["action_space"];
    r.action_space = space.asString();
    if (r.action_space != "lowlevel" && r.action_space != "waypoint" &&
        r.action_space != "command") {
      space.fail("expected lowlevel, waypoint or command, got " + r.action_space);
    }
  }
  if (c.has("fell")) r.fell = c["fell"].asBool();
  if (c.has("stuck")) {
    r.stuck = c["stuck"].asBool();
    r.stuck_action = static_cast<int>(c["stuck_action"].asInt());
  }
  // Written by every version since the field was added; older runs have none.
  if (c.has("reference_path")) r.reference_path = strings(c["reference_path"]);
  r.discrete_path = strings(c["discrete_path"]);
  const JsonCursor traj = c["trajectory"];
  r.trajectory.reserve(traj.arraySize());
  forEachSample(traj, 5, "[t_s, x, y, z, heading_rad]", [&](const Json& p) {
    r.trajectory.push_back({p[0].get<double>(),
                            {p[1].get<double>(), p[2].get<double>(), p[3].get<double>()},
                            p[4].get<double>()});
  });
  const JsonCursor actions = c["actions"];
  r.actions.reserve(actions.arraySize());
  for (std::size_t i = 0; i < actions.arraySize(); ++i) {
    const JsonCursor a = actions[i];
    ActionRecord rec;
    rec.step = static_cast<int>(a["step"].asInt());
    rec.target = a["target"].asString();
    rec.plan = a["plan"].asString();
    rec.straight = a["straight"].asBool();
    const JsonCursor outcome = a["outcome"];
    if (const auto o = parseActionOutcome(outcome.asString())) {
      rec.outcome = *o;
    } else {
      outcome.fail("expected an action outcome (docs/eval.md), got " + outcome.asString());
    }
    rec.localised = a["localised"].asString();
    rec.off_graph = a["off_graph"].asBool();
    rec.contacts = static_cast<int>(a["contacts"].asInt());
    rec.path_length_m = a["path_length_m"].asDouble();
    rec.sim_time_s = a["sim_time_s"].asDouble();
    rec.localise_distance_m = a["localise_distance_m"].asDouble();
    if (a.has("reason")) rec.reason = a["reason"].asString();
    if (a.has("move")) {
      rec.move = a["move"].asString();
      rec.move_heading_rad = a["move_heading_rad"].asDouble();
      rec.move_distance_m = a["move_distance_m"].asDouble();
    }
    if (a.has("blocking_object"))
      rec.blocking_object = static_cast<int>(a["blocking_object"].asInt());
    if (a.has("blocking_cause")) rec.blocking_cause = a["blocking_cause"].asString();
    if (a.has("noise")) {
      const JsonCursor n = a["noise"];
      r.noisy = true;
      rec.motion_error.along_m = n["along_m"].asDouble();
      rec.motion_error.across_m = n["across_m"].asDouble();
      rec.motion_error.yaw_rad = n["yaw_rad"].asDouble();
      rec.slip_linear = n["slip_linear"].asDouble();
      rec.slip_angular = n["slip_angular"].asDouble();
      rec.localisation_error_m = n["localisation_error_m"].asDouble();
      rec.localisation_error_rad = n["localisation_error_rad"].asDouble();
    }
    if (a.has("planned_path")) {
      forEachSample(a["planned_path"], 3, "[x, y, z]", [&](const Json& p) {
        rec.planned_path.emplace_back(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
      });
    }
    r.actions.push_back(std::move(rec));
  }
  r.contacts = static_cast<int>(c["contacts"].asInt());
  if (c.has("contact_points")) {
    const JsonCursor cp = c["contact_points"];
    for (std::size_t i = 0; i < cp.arraySize(); ++i) {
      ContactRecord contact;
      contact.t_s = cp[i]["t_s"].asDouble();
      contact.p_W = point3(cp[i]["p"]);
      const JsonCursor id = cp[i]["object_id"];
      contact.object_id = id.json().is_null() ? -1 : static_cast<int>(id.asInt());
      r.contact_points.push_back(contact);
    }
  }
  r.sim_time_s = c["sim_time_s"].asDouble();
  r.first_failure = c["first_failure"].asString();
  const JsonCursor d = c["discrete"];
  r.discrete.trajectory_length = metric(d["trajectory_length"]);
  r.discrete.navigation_error = metric(d["navigation_error"]);
  r.discrete.oracle_error = metric(d["oracle_error"]);
  r.discrete.success = d["success"].asDouble();
  r.discrete.oracle_success = d["oracle_success"].asDouble();
  r.discrete.spl = d["spl"].asDouble();
  r.discrete.spl_ref_length = d["spl_ref_length"].asDouble();
  r.discrete.ndtw = d["ndtw"].asDouble();
  r.discrete.sdtw = d["sdtw"].asDouble();
  r.discrete.cls = d["cls"].asDouble();
  r.discrete.steps = static_cast<int>(d["steps"].asInt());
  const JsonCursor k = c["continuous"];
  r.continuous.trajectory_length = k["trajectory_length"].asDouble();
  r.continuous.navigation_error = metric(k["navigation_error"]);
  r.continuous.navigation_error_euclidean = k["navigation_error_euclidean"].asBool();
  r.continuous.success = k["success"].asDouble();
  r.continuous.spl = k["spl"].asDouble();
  r.continuous.ndtw = k["ndtw"].asDouble();
  r.continuous.collisions = static_cast<int>(k["collisions"].asInt());
  if (k.has("oracle_success")) r.continuous.oracle_success = k["oracle_success"].asDouble();
  if (k.has("sdtw")) r.continuous.sdtw = k["sdtw"].asDouble();
  return r;
}

std::vector<EpisodeRecord> readRecordFile(const std::string& path) {
  const std::string text = readFileText(path);
  std::vector<EpisodeRecord> out;
  forEachNonBlankLine(text, [&](std::string_view line, int line_no) {
    out.push_back(recordFromJson(line, path + ": line " + std::to_string(line_no)));
  });
  return out;
}

std::vector<std::pair<std::string, double>> metricValues(const EpisodeMetrics& d) {
  return {{"trajectory_length", d.trajectory_length},
          {"navigation_error", d.navigation_error},
          {"oracle_error", d.oracle_error},
          {"success", d.success},
          {"oracle_success", d.oracle_success},
          {"spl", d.spl},
          {"spl_ref_length", d.spl_ref_length},
          {"ndtw", d.ndtw},
          {"sdtw", d.sdtw},
          {"cls", d.cls},
          {"steps", static_cast<double>(d.steps)}};
}

std::vector<std::pair<std::string, double>> metricValues(const ContinuousMetrics& c) {
  std::vector<std::pair<std::string, double>> out = {
      {"trajectory_length", c.trajectory_length},
      {"navigation_error", c.navigation_error},
      {"success", c.success},
      {"spl", c.spl},
      {"ndtw", c.ndtw},
      {"collisions", static_cast<double>(c.collisions)}};
  if (c.oracle_success) out.emplace_back("oracle_success", *c.oracle_success);
  if (c.sdtw) out.emplace_back("sdtw", *c.sdtw);
  return out;
}

}  // namespace navbridge::bridge
