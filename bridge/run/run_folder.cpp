#include "bridge/run/run_folder.h"

#include <errno.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>

#include "bridge/episode/record.h"
#include "bridge/run/evaluation.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::bridge {

namespace fs = std::filesystem;

namespace {

bool isSymlink(const fs::path& p) {
  std::error_code ec;
  return fs::is_symlink(fs::symlink_status(p, ec));
}

std::string noiseSetting(const std::string& profile, double actuation, double slip, double drift,
                         double localisation, double start) {
  return fmt::format("profile {}, actuation {}, slip {}, drift {}, localisation {}, start {}",
                     profile, actuation, slip, drift, localisation, start);
}

// The settings summary.json holds, for a folder from before run.json.
RunSettings settingsOfSummary(const Json& s) {
  RunSettings out;
  auto text = [&](const char* key) {
    if (!s.contains(key)) return;
    const Json& v = s[key];
    out[key] = v.is_string() ? v.get<std::string>() : v.dump();
  };
  for (const char* key : {"mode", "agent", "robot", "seed"}) text(key);
  if (s.contains("noise") && s["noise"].is_object()) {
    const Json& n = s["noise"];
    out["noise"] =
        noiseSetting(n.value("profile", ""), n.value("actuation", 0.0), n.value("slip", 0.0),
                     n.value("drift", 0.0), n.value("localisation", 0.0), n.value("start", 0.0));
  } else {
    out["noise"] = "";
  }
  return out;
}

std::string shown(const std::string& v) { return v.empty() ? "(none)" : "'" + v + "'"; }

struct Difference {
  std::string key, a, b;  // an absent setting is ""
};

// The first setting (by name, `skip` aside) whose values differ: over the keys of `a`, and of
// `b` too when `both_keys`.
std::optional<Difference> firstDifference(const RunSettings& a, const RunSettings& b,
                                          bool both_keys, const std::string& skip) {
  std::set<std::string> keys;
  for (const auto& [k, v] : a) keys.insert(k);
  if (both_keys) {
    for (const auto& [k, v] : b) keys.insert(k);
  }
  for (const auto& k : keys) {
    if (k == skip) continue;
    const auto x = a.find(k);
    const auto y = b.find(k);
    Difference d{k, x == a.end() ? "" : x->second, y == b.end() ? "" : y->second};
    if (d.a != d.b) return d;
  }
  return std::nullopt;
}

}  // namespace

RunFolderLock::RunFolderLock(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir, "", "cannot create the run folder: " + ec.message());
  const std::string path = (fs::path(dir) / ".lock").string();
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd_ < 0) {
    const int err = errno;
    if (err == ELOOP) throw InputError(path, "", "is a symbolic link: refusing to use it");
    throw InputError(path, "",
                     std::string("cannot open the run folder's lock: ") + std::strerror(err));
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char buf[32] = {};
    const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
    ::close(fd_);
    fd_ = -1;
    if (err != EWOULDBLOCK) {
      throw InputError(path, "", std::string("cannot lock the run folder: ") + std::strerror(err));
    }
    std::string pid(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
    while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
    throw InputError(dir, "",
                     "the run folder is in use by another navbridge process" +
                         (pid.empty() ? std::string() : " (pid " + pid + ")") +
                         ": wait for it to end, or use another --out");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 ||
      ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    // The pid is only for the message of a refused process; the lock itself holds.
  }
}

RunFolderLock::~RunFolderLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the descriptor releases the flock
}

void refuseSymlinkedRunFiles(const std::string& dir) {
  for (const char* name : {"episodes.jsonl", "episodes.jsonl.tmp", "summary.json",
                           "summary.json.tmp", "run.json", "run.json.tmp", ".lock"}) {
    const fs::path p = fs::path(dir) / name;
    if (isSymlink(p)) {
      throw InputError(p.string(), "",
                       "is a symbolic link: a run writes its own files only (remove the link, or "
                       "use another --out)");
    }
  }
}

RunSettings runSettings(const EvalOptions& o) {
  RunSettings s = o.inputs;
  s["mode"] = bridgeModeName(o.bridge.mode);
  s["agent"] = o.agent;
  s["robot"] = o.robot_name;
  s["seed"] = std::to_string(o.seed);
  s["max_actions"] = std::to_string(o.bridge.max_actions);
  // Off the graph only, so that the settings of graph runs (and their resumes) are unchanged.
  if (o.action_space != "graph") {
    s["action_space"] = o.action_space;
    s["max_moves"] = std::to_string(o.bridge.max_moves);
    s["sliding"] = o.bridge.sliding ? "on" : "off";
    s["waypoint_max_m"] = fmt::format("{}", o.bridge.waypoint_max_m);
  }
  if (o.bridge.stuck.window_actions != StuckConfig{}.window_actions)
    s["stuck_window"] = std::to_string(o.bridge.stuck.window_actions);
  s["shard"] =
      o.shard.count > 1 ? std::to_string(o.shard.index) + "/" + std::to_string(o.shard.count) : "";
  const NoiseConfig& n = o.bridge.noise;
  s["noise"] =
      n.off() ? "" : noiseSetting(n.name, n.actuation, n.slip, n.drift, n.localisation, n.start);
  return s;
}

void writeRunSettings(const std::string& dir, const RunSettings& settings) {
  Json j = Json::object();
  for (const auto& [k, v] : settings) j[k] = v;
  const fs::path path = fs::path(dir) / "run.json";
  const fs::path tmp = fs::path(dir) / "run.json.tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << j.dump(2) << "\n";
    out.flush();
    if (!out) throw InputError(tmp.string(), "", "write failed");
  }
  fs::rename(tmp, path);
}

bool readRunSettings(const std::string& dir, RunSettings& settings) {
  const std::string path = (fs::path(dir) / "run.json").string();
  if (!fs::exists(path)) return false;
  const Json j = parseJson(readFileText(path), path);
  if (!j.is_object()) throw InputError(path, "", "expected the settings of a run (an object)");
  settings.clear();
  for (const auto& [k, v] : j.items()) {
    if (!v.is_string()) throw InputError(path, k, "expected a string, got " + jsonTypeName(v));
    settings[k] = v.get<std::string>();
  }
  return true;
}

void checkResumeSettings(const std::string& dir, const RunSettings& now) {
  RunSettings then;
  std::string source = (fs::path(dir) / "run.json").string();
  // From summary.json only the fields it has are compared.
  bool all = true;
  if (!readRunSettings(dir, then)) {
    all = false;
    const std::string summary = (fs::path(dir) / "summary.json").string();
    if (fs::exists(summary)) {
      then = settingsOfSummary(parseJson(readFileText(summary), summary));
      source = summary;
    } else if (std::error_code ec; fs::file_size(fs::path(dir) / "episodes.jsonl", ec) > 0 && !ec) {
      throw InputError(dir, "",
                       "has records but no run.json (a run from an older navbridge, unfinished): "
                       "its settings cannot be checked, so it cannot be resumed; start the run "
                       "again in a new --out");
    } else {
      return;  // nothing written yet: a fresh run
    }
  }
  if (const auto d = firstDifference(then, now, all, "")) {
    throw InputError(source, d->key,
                     "the run was started with " + shown(d->a) + ", this resume has " +
                         shown(d->b) + ": resume with the run's settings, or use another --out");
  }
}

void checkSameRunSettings(const std::string& run_json, const RunSettings& a,
                          const std::string& other_run_json, const RunSettings& b) {
  if (const auto d = firstDifference(a, b, true, "shard")) {
    throw InputError(run_json, d->key,
                     shown(d->a) + " differs from " + shown(d->b) + " in " + other_run_json +
                         ": runs of different settings cannot be merged");
  }
}

std::set<std::string> recoverRun(const std::string& path) {
  std::set<std::string> done;
  if (isSymlink(path)) {
    throw InputError(path, "", "is a symbolic link: a run writes its own files only");
  }
  if (!fs::exists(path)) return done;
  const std::string text = readFileText(path);
  std::size_t start = 0;
  std::size_t kept = 0;  // bytes of complete lines
  int line_no = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    const bool cut = end == std::string::npos;
    if (cut) end = text.size();
    const std::string line = text.substr(start, end - start);
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) {
      if (!cut) kept = end + 1;
      start = end + 1;
      continue;
    }
    try {
      const EpisodeRecord r = recordFromJson(line, path);
      if (cut) break;  // a whole record without its newline: dropped too, and run again
      done.insert(r.instr_id);
      kept = end + 1;
    } catch (const std::exception& e) {
      if (cut) break;  // the last line, cut short by a kill
      const auto* ie = dynamic_cast<const InputError*>(&e);
      const std::string why =
          ie ? (ie->field().empty() ? ie->message() : ie->field() + ": " + ie->message())
             : std::string(e.what());
      throw InputError(path, "line " + std::to_string(line_no),
                       "not an episode record of a navbridge run (" + why +
                           "); only a last line cut short is dropped on --resume: fix or remove "
                           "the line");
    }
    start = end + 1;
  }
  if (kept != text.size()) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text.substr(0, kept);
    out.flush();
    if (!out) throw InputError(path, "", "write failed");
  }
  return done;
}

void readRecordLines(const std::string& path, std::map<std::string, std::string>& lines) {
  const std::string text = readFileText(path);
  forEachNonBlankLine(text, [&](std::string_view line_view, int line_no) {
    const std::string line(line_view);
    // The id alone: summarizeLines reads every record whole (and names a bad one).
    std::string id;
    try {
      id = Json::parse(line).at("instr_id").get<std::string>();
    } catch (const std::exception& e) {
      throw InputError(path, "line " + std::to_string(line_no),
                       std::string("not an episode record: ") + e.what());
    }
    auto [it, added] = lines.emplace(id, line);
    if (!added && it->second != line) {
      throw InputError(path, "line " + std::to_string(line_no),
                       "episode " + id + " is already in the run with a different record");
    }
  });
}

void writeSortedRecords(const std::string& path, const std::map<std::string, std::string>& lines) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(tmp, "", "cannot open for writing");
    for (const auto& [id, line] : lines) out << line << '\n';
    out.flush();
    if (!out) throw InputError(tmp, "", "write failed");
  }
  fs::rename(tmp, path);
}

void requireNewOutputFolder(const std::string& dir, const std::string& option) {
  if (isSymlink(dir)) {
    throw InputError(option, "",
                     dir +
                         " is a symbolic link: give a new folder (nothing is written through "
                         "a link)");
  }
  if (!fs::exists(dir)) return;
  if (!fs::is_directory(dir)) {
    throw InputError(option, "", dir + " is a file: give a new folder");
  }
  if (!fs::is_empty(dir)) {
    throw InputError(option, "",
                     dir +
                         " exists and is not empty: give a new folder (or remove this one "
                         "first); nothing there is replaced");
  }
}

}  // namespace navbridge::bridge
