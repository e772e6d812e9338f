#include "agent/external_agent.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>

#include "sim/core/base64.h"
#include "sim/core/error.h"
#include "sim/core/json_input.h"

namespace navbridge::agent {
namespace {

using Json = nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr std::size_t kMaxLineBytes = 64u << 20;  // a reply longer than this is garbage

// The start of a reply for an error message. The reason ends up in a JSON record, so it must be
// valid UTF-8 whatever the agent wrote: invalid bytes are escaped, and the cut at 200 bytes
// never splits a character.
std::string brief(const std::string& text) {
  std::string out;
  const std::string safe = escapeInvalidUtf8(text);
  if (safe.size() > 200) {
    std::size_t cut = 200;
    while (cut > 0 && (static_cast<unsigned char>(safe[cut]) & 0xC0) == 0x80) --cut;
    out = safe.substr(0, cut) + "...";
  } else {
    out = safe;
  }
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';
  }
  return out;
}

void ignoreSigpipe() {
  static std::once_flag once;
  std::call_once(once, [] { ::signal(SIGPIPE, SIG_IGN); });
}

}  // namespace

Action spaceAction(ActionSpace space, const std::string& action,
                   const std::function<ReplyNumber(const char* field)>& number,
                   std::string& error) {
  error.clear();
  if (action == "stop") return Action::Stop();
  // An unknown action is quoted in the error briefly (brief: at most 200 bytes, valid UTF-8).
  // A finite number of the reply, or the error naming it.
  const auto finite = [&](const char* field) {
    const ReplyNumber n = number(field);
    if (!n.present) {
      error = std::string("a ") + action + " without \"" + field + "\"";
    } else if (!n.value) {
      error = std::string("a ") + action + " whose \"" + field + "\" is not a number";
    } else if (!std::isfinite(*n.value)) {
      error = std::string("a ") + action + " whose \"" + field + "\" is not finite";
    }
    return n.value && std::isfinite(*n.value) ? *n.value : 0.0;
  };
  switch (space) {
    case ActionSpace::kLowLevel:
      if (action == "forward") return Action::Forward();
      if (action == "turn_left") return Action::TurnLeft();
      if (action == "turn_right") return Action::TurnRight();
      error = "\"" + brief(action) +
              "\", not an action of the lowlevel space (expected \"forward\", \"turn_left\", "
              "\"turn_right\" or \"stop\")";
      return Action::Stop();
    case ActionSpace::kWaypoint:
      if (action == "waypoint") {
        const double h = finite("heading_rad");
        if (!error.empty()) return Action::Stop();
        const double d = finite("distance_m");
        if (!error.empty()) return Action::Stop();
        if (d < 0.0) {
          error = "a waypoint whose \"distance_m\" is negative";
          return Action::Stop();
        }
        return Action::Waypoint(h, d);
      }
      error = "\"" + brief(action) +
              "\", not an action of the waypoint space (expected \"waypoint\" or \"stop\")";
      return Action::Stop();
    case ActionSpace::kCommand:
      if (action == "command") {
        const double t = finite("turn_rad");
        if (!error.empty()) return Action::Stop();
        const double d = finite("distance_m");
        if (!error.empty()) return Action::Stop();
        return Action::Command(t, d);
      }
      error = "\"" + brief(action) +
              "\", not an action of the command space (expected \"command\" or \"stop\")";
      return Action::Stop();
    case ActionSpace::kGraph:
      break;
  }
  error = "\"" + brief(action) + "\", not an action of the graph space";
  return Action::Stop();
}

std::vector<std::string> splitCommandLine(const std::string& text) {
  std::vector<std::string> out;
  std::string word;
  for (char c : text) {
    if (c == ' ') {
      if (!word.empty()) out.push_back(std::move(word));
      word.clear();
    } else {
      word += c;
    }
  }
  if (!word.empty()) out.push_back(std::move(word));
  return out;
}

AgentProcess::AgentProcess(const ExternalAgentOptions& options) : options_(options) {
  if (options_.argv.empty()) throw ExternalAgentError("external agent: empty command");
  ignoreSigpipe();
  int to_child[2];
  int from_child[2];
  int exec_error[2];
  if (::pipe2(to_child, O_CLOEXEC) != 0 || ::pipe2(from_child, O_CLOEXEC) != 0 ||
      ::pipe2(exec_error, O_CLOEXEC) != 0) {
    throw ExternalAgentError(std::string("external agent: pipe: ") + std::strerror(errno));
  }
  // Everything the child needs is prepared before fork (only async-signal-safe calls after).
  std::vector<char*> args;
  for (const auto& a : options_.argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0)
    throw ExternalAgentError(std::string("external agent: fork: ") + std::strerror(errno));
  if (pid == 0) {
    // Its own process group, so that whatever it forks is ended with it (terminate()).
    ::setpgid(0, 0);
    ::dup2(to_child[0], 0);
    ::dup2(from_child[1], 1);
    ::execvp(args[0], args.data());
    const int e = errno;
    [[maybe_unused]] const ssize_t n = ::write(exec_error[1], &e, sizeof e);
    ::_exit(127);
  }
  pid_ = pid;
  ::setpgid(pid_, pid_);  // also here, so the group exists before we might kill it
  ::close(to_child[0]);
  ::close(from_child[1]);
  ::close(exec_error[1]);
  in_fd_ = to_child[1];
  out_fd_ = from_child[0];
  int e = 0;
  const ssize_t n = ::read(exec_error[0], &e, sizeof e);
  ::close(exec_error[0]);
  if (n == static_cast<ssize_t>(sizeof e)) {
    terminate();
    throw ExternalAgentError("external agent: cannot start " + escapeInvalidUtf8(options_.argv[0]) +
                             ": " + std::strerror(e));
  }
  // The handshake; on failure the process is ended here (a throwing constructor runs no
  // destructor).
  try {
    handshake();
  } catch (...) {
    terminate();
    throw;
  }
}

void AgentProcess::handshake() {
  Json hello = {{"type", "hello"}, {"protocol", kAgentProtocolVersion}, {"navbridge", "0.1.0"}};
  send(hello.dump());
  const std::string reply = receive(std::max(options_.start_timeout_s, options_.step_timeout_s));
  Json j;
  try {
    j = Json::parse(reply);
  } catch (const std::exception&) {
    fail("answered the hello with garbage: " + brief(reply));
  }
  if (!j.is_object() || j.value("type", "") != "hello" || !j.contains("protocol") ||
      !j["protocol"].is_number_integer()) {
    fail("answered the hello without {\"type\": \"hello\", \"protocol\": N}: " + brief(reply));
  }
  const int version = j["protocol"].get<int>();
  if (version < kOldestAgentProtocolVersion || version > kAgentProtocolVersion) {
    fail("speaks protocol " + j["protocol"].dump() + ", navbridge speaks " +
         std::to_string(kOldestAgentProtocolVersion) + " to " +
         std::to_string(kAgentProtocolVersion));
  }
  protocol_ = version;
  if (j.contains("name") && j["name"].is_string()) name_ = j["name"].get<std::string>();
  if (j.contains("reference") && j["reference"].is_boolean()) {
    wants_reference_ = j["reference"].get<bool>();
  }
  if (version >= 3 && j.contains("features")) {
    if (!j["features"].is_boolean()) {
      fail("answered the hello with \"features\" that is not true or false: " + brief(reply));
    }
    requests_.features = j["features"].get<bool>();
  }
  // Version 4: the action space and images. A space needs version 4 (an older agent that names
  // one would otherwise be run as a graph agent); images before version 4 stay ignored, as
  // those versions documented.
  if (j.contains("action_space")) {
    if (version < 4) {
      fail("answered the hello with \"action_space\" in protocol " + std::to_string(version) +
           ": an action space needs protocol 4");
    }
    const Json& a = j["action_space"];
    const std::string name = a.is_string() ? a.get<std::string>() : std::string();
    if (name == "graph") {
      requests_.space = ActionSpace::kGraph;
    } else if (name == "lowlevel") {
      requests_.space = ActionSpace::kLowLevel;
    } else if (name == "waypoint") {
      requests_.space = ActionSpace::kWaypoint;
    } else if (name == "command") {
      requests_.space = ActionSpace::kCommand;
    } else {
      fail("answered the hello with \"action_space\": " + brief(a.dump()) +
           ", expected \"graph\", \"lowlevel\", \"waypoint\" or \"command\"");
    }
  }
  if (version >= 4 && j.contains("images")) {
    const Json& im = j["images"];
    bool ok = im.is_array();
    for (const Json& c : ok ? im : Json::array()) {
      if (c == "rgb") {
        requests_.rgb = true;
      } else if (c == "depth") {
        requests_.depth = true;
      } else {
        ok = false;
      }
    }
    if (!ok) {
      fail("answered the hello with \"images\": " + brief(im.dump()) +
           ", expected a list of \"rgb\" and \"depth\"");
    }
  }
}

AgentProcess::~AgentProcess() { terminate(); }

void AgentProcess::terminate() {
  if (in_fd_ >= 0) ::close(in_fd_);
  if (out_fd_ >= 0) ::close(out_fd_);
  in_fd_ = out_fd_ = -1;
  if (pid_ <= 1 || reaped_) return;
  // A well-behaved agent exits when its stdin closes; give it a second, then kill it.
  for (int i = 0; i < 100 && !hasExited(); ++i) ::usleep(10000);
  reap();
}

bool AgentProcess::hasExited() {
  if (reaped_) return true;
  siginfo_t info{};
  return ::waitid(P_PID, static_cast<id_t>(pid_), &info, WEXITED | WNOHANG | WNOWAIT) == 0 &&
         info.si_pid == pid_;
}

void AgentProcess::reap() {
  if (reaped_) return;
  // Whatever the agent forked (its process group, led by pid_) ends with it. The leader is
  // reaped only afterwards: until then its pid, and so the group id, cannot be reused.
  ::kill(-pid_, SIGKILL);
  ::kill(pid_, SIGKILL);  // in case it left the group
  ::waitpid(pid_, &wait_status_, 0);
  reaped_ = true;
}

std::string AgentProcess::exitDescription() {
  // Give an exiting process a moment to be reaped, so the reason names its exit.
  for (int i = 0; i < 50 && !reaped_; ++i) {
    if (hasExited()) {
      reap();
    } else {
      ::usleep(2000);
    }
  }
  if (!reaped_) return "closed its stdout";
  if (WIFEXITED(wait_status_))
    return "exited with status " + std::to_string(WEXITSTATUS(wait_status_));
  if (WIFSIGNALED(wait_status_)) {
    return std::string("was killed by signal ") + std::to_string(WTERMSIG(wait_status_)) + " (" +
           ::strsignal(WTERMSIG(wait_status_)) + ")";
  }
  return "stopped";
}

void AgentProcess::fail(const std::string& what) {
  throw ExternalAgentError("external agent " + escapeInvalidUtf8(options_.argv[0]) + " (pid " +
                           std::to_string(pid_) + ") " + what);
}

void AgentProcess::send(const std::string& line) {
  // The line, then its newline, without copying the line (a step with features is large).
  const std::size_t total = line.size() + 1;
  std::size_t done = 0;
  while (done < total) {
    iovec parts[2];
    int count = 0;
    if (done < line.size()) {
      parts[count++] = {const_cast<char*>(line.data() + done), line.size() - done};
    }
    static char newline = '\n';
    parts[count++] = {&newline, 1};
    const ssize_t n = ::writev(in_fd_, parts, count);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(exitDescription() + " (writing to it failed: " + std::strerror(errno) + ")");
    done += static_cast<std::size_t>(n);
  }
}

std::string AgentProcess::receive(double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(timeout_s));
  for (;;) {
    const std::size_t nl = buffer_.find('\n');
    if (nl != std::string::npos) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return line;
    }
    if (buffer_.size() > kMaxLineBytes) fail("sent a line longer than 64 MiB");
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) {
      char secs[32];
      std::snprintf(secs, sizeof secs, "%g", timeout_s);
      fail(std::string("did not answer within ") + secs + " s (timeout)");
    }
    pollfd p{out_fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count() + 1, 1 << 30)));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) fail(std::string("poll failed: ") + std::strerror(errno));
    if (r == 0) continue;
    char chunk[65536];
    const ssize_t n = ::read(out_fd_, chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(exitDescription());
    buffer_.append(chunk, static_cast<std::size_t>(n));
  }
}

std::string AgentProcess::unaskedOutput() {
  if (out_fd_ < 0) return buffer_;
  while (buffer_.size() <= kMaxLineBytes) {
    pollfd p{out_fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, 0);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0 || (p.revents & POLLIN) == 0) break;
    char chunk[65536];
    const ssize_t n = ::read(out_fd_, chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // end of output: reported by the next receive()
    buffer_.append(chunk, static_cast<std::size_t>(n));
  }
  return buffer_;
}

namespace {

// What a hello asked for, for messages: "action_space lowlevel, images rgb+depth, features".
std::string requestsText(const AgentRequests& r) {
  std::string out = std::string("action_space ") + actionSpaceName(r.space);
  if (r.rgb || r.depth) {
    out += std::string(", images ") + (r.rgb ? "rgb" : "") + (r.rgb && r.depth ? "+" : "") +
           (r.depth ? "depth" : "");
  }
  if (r.features) out += ", features";
  return out;
}

}  // namespace

std::unique_ptr<AgentProcess> AgentProcessPool::acquire() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!idle_.empty()) {
      auto p = std::move(idle_.back());
      idle_.pop_back();
      return p;
    }
    ++started_;
  }
  std::unique_ptr<AgentProcess> p;
  try {
    p = std::make_unique<AgentProcess>(options_);
  } catch (const ExternalAgentError&) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!requests_) requests_ = AgentRequests{};
    throw;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (!requests_) {
    requests_ = p->requests();
  } else if (!(p->requests() == *requests_)) {
    throw ExternalAgentError("external agent " + escapeInvalidUtf8(options_.argv[0]) + " (pid " +
                             std::to_string(p->pid()) + ") answered the hello with " +
                             requestsText(p->requests()) +
                             ", but the run's agent was started with " + requestsText(*requests_) +
                             ": every process of an agent must answer the same hello");
  }
  return p;
}

AgentRequests AgentProcessPool::requests() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (requests_) return *requests_;
  }
  release(acquire());
  std::lock_guard<std::mutex> lock(mutex_);
  return *requests_;
}

void AgentProcessPool::release(std::unique_ptr<AgentProcess> process) {
  std::lock_guard<std::mutex> lock(mutex_);
  idle_.push_back(std::move(process));
}

int AgentProcessPool::started() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return started_;
}

ExternalAgent::ExternalAgent(std::shared_ptr<AgentProcessPool> pool,
                             std::vector<std::string> reference)
    : pool_(std::move(pool)), reference_(std::move(reference)) {}

ExternalAgent::~ExternalAgent() {
  // A process that wrote more than it was asked for is out of step: it is ended, not reused.
  if (process_ && process_->unaskedOutput().empty()) pool_->release(std::move(process_));
}

std::string ExternalAgent::name() const {
  const std::string& program = pool_->options().argv.front();
  return "cmd:" + escapeInvalidUtf8(program.substr(program.find_last_of('/') + 1));
}

ActionSpace ExternalAgent::actionSpace() const { return pool_->requests().space; }

std::string ExternalAgent::program() const {
  return escapeInvalidUtf8(pool_->options().argv.front());
}

void ExternalAgent::fail(const std::string& reason) {
  process_.reset();  // killed, never reused
  throw ExternalAgentError(reason);
}

void ExternalAgent::reset(const EpisodeStart& start) {
  episode_ = start.instr_id;
  history_.clear();
  try {
    if (!process_) process_ = pool_->acquire();
    Json j = {{"type", "reset"},
              {"episode", start.instr_id},
              {"scan", start.scan_id},
              {"instruction", start.instruction},
              {"start", start.start_viewpoint_id},
              {"heading", start.heading_rad},
              {"seed", start.seed}};
    if (process_->wantsReference()) j["reference"] = reference_;
    const std::string extra = process_->unaskedOutput();
    if (!extra.empty()) {
      fail("external agent " + program() + " wrote output nobody asked for before episode " +
           start.instr_id + " (protocol out of sync): " + brief(extra));
    }
    process_->send(j.dump());
  } catch (const ExternalAgentError& e) {
    fail(e.what());
  }
}

namespace {

// The step message's fields but the features and images, as one JSON object: byte for byte the
// message of versions 1 and 2. `graph`: the agent chooses candidates (else, version 4, it gets
// its believed floor point instead).
Json stepFields(const Observation& obs, const std::string& episode,
                const std::vector<std::string>& history, int protocol, bool graph) {
  Json j = {{"type", "step"},
            {"episode", episode},
            {"step", obs.step},
            {"viewpoint", obs.viewpoint_id},
            {"heading", obs.heading_rad},
            {"elevation", obs.elevation_rad}};
  if (graph) {
    Json cands = Json::array();
    for (const auto& c : obs.candidates) {
      cands.push_back({{"viewpoint", c.viewpoint_id},
                       {"heading", c.rel_heading_rad},
                       {"elevation", c.rel_elevation_rad},
                       {"distance", c.distance_m}});
    }
    j["candidates"] = std::move(cands);
  } else {
    j["position"] = {obs.x_m, obs.y_m, obs.z_m};
  }
  j["history"] = history;
  if (protocol >= 2 && obs.last) {
    const ActionFeedback& f = *obs.last;
    j["last"] = {{"target", f.target},     {"outcome", f.outcome},
                 {"reason", f.reason},     {"off_graph", f.off_graph},
                 {"contacts", f.contacts}, {"pose", {f.x_m, f.y_m, f.z_m, f.heading_rad}}};
    // A minor addition of version 3, only when the noise profile sends it.
    if (protocol >= 3 && f.believed) {
      const FloorPose& b = *f.believed;
      j["last"]["believed"] = {b.x_m, b.y_m, b.z_m, b.heading_rad};
    }
  }
  if (protocol >= 3) j["off_graph"] = obs.off_graph;
  return j;
}

// Appends `"name":{"dtype":...,"shape":[...],"data":"<base64>"}` of one image array.
void appendArray(const char* name, const char* dtype, const std::string& shape, std::string& out) {
  out += '"';
  out += name;
  out += "\":{\"dtype\":\"";
  out += dtype;
  out += "\",\"shape\":";
  out += shape;
  out += ",\"data\":\"";
}

}  // namespace

void stepMessage(const Observation& obs, const std::string& episode,
                 const std::vector<std::string>& history, int protocol,
                 const AgentRequests& requests, std::string& out) {
  const bool graph = protocol < 4 || requests.space == ActionSpace::kGraph;
  const bool features = protocol >= 3 && requests.features;
  const bool images = protocol >= 4 && (requests.rgb || requests.depth);
  Json j = stepFields(obs, episode, history, protocol, graph);
  out.clear();
  if (!features && !images) {
    out = j.dump();
    return;
  }
  // The base64 texts are written straight into `out` rather than handed to the JSON library,
  // whose dump validates and escapes every byte (several ms a step for 36 x 2048 floats;
  // docs/benchmarks.md): base64 needs no escaping. The candidates are dumped one by one, each
  // with its "feature" added before its closing brace.
  out += '{';
  if (features) {
    NAVBRIDGE_CHECK(obs.views.size() == 36, "features asked for without views");
    const std::size_t size = obs.views.front().feature.size();
    for (const View& v : obs.views) {
      NAVBRIDGE_CHECK(v.feature.size() == size, "views of different feature sizes");
    }
    if (graph) {
      Json cands = std::move(j["candidates"]);
      j.erase("candidates");
      out += "\"candidates\":[";
      for (std::size_t k = 0; k < cands.size(); ++k) {
        const Candidate& c = obs.candidates[k];
        NAVBRIDGE_CHECK(c.feature.size() == size, "a candidate feature of another size");
        std::string cj = cands[k].dump();
        cj.pop_back();  // its '}'
        if (k > 0) out += ',';
        out += cj;
        out += ",\"feature\":\"";
        Float32Base64Writer w(out);
        w.add(c.feature.data(), c.feature.size());
        w.finish();
        out += "\"}";
      }
      out += "],";
    }
    // The 36 rows back to back as one base64 text: one decode on the other side
    // (numpy.frombuffer(..., "<f4").reshape(36, size)).
    out += "\"features\":{\"size\":" + std::to_string(size) +
           ",\"source\":" + Json(obs.features_source).dump() + ",\"views\":\"";
    Float32Base64Writer w(out);
    for (const View& v : obs.views) w.add(v.feature.data(), v.feature.size());
    w.finish();
    out += "\"},";
  }
  if (images) {
    // numpy.frombuffer(base64.b64decode(data), dtype).reshape(shape).
    const EgocentricImage& im = obs.image;
    const auto pixels = static_cast<std::size_t>(im.width) * static_cast<std::size_t>(im.height);
    NAVBRIDGE_CHECK(im.width > 0 && (!requests.rgb || im.rgb.size() == 3 * pixels) &&
                        (!requests.depth || im.depth_m.size() == pixels),
                    "images asked for without an image of the asked channels");
    const std::string hw = std::to_string(im.height) + "," + std::to_string(im.width);
    out += "\"images\":{";
    if (requests.rgb) {
      appendArray("rgb", "uint8", "[" + hw + ",3]", out);
      appendBase64(im.rgb.data(), im.rgb.size(), out);
      out += "\"}";
    }
    if (requests.depth) {
      if (requests.rgb) out += ',';
      appendArray("depth", "<f4", "[" + hw + "]", out);
      Float32Base64Writer w(out);
      w.add(im.depth_m.data(), im.depth_m.size());
      w.finish();
      out += "\"}";
    }
    out += "},";
  }
  const std::string rest = j.dump();  // "{...}": the other fields, never empty
  out.append(rest, 1, std::string::npos);
}

std::string stepMessage(const Observation& obs, const std::string& episode,
                        const std::vector<std::string>& history, int protocol,
                        const AgentRequests& requests) {
  std::string out;
  stepMessage(obs, episode, history, protocol, requests, out);
  return out;
}

Action ExternalAgent::act(const Observation& obs) {
  if (!process_) fail("external agent: act before reset");
  if (process_->protocol() >= 3 && process_->requests().features && obs.views.empty()) {
    fail("external agent " + program() +
         " asked for features in its hello, but this run has none (--observations none): run "
         "it with --observations rendered or --observations lookup --feature-file PATH");
  }
  const AgentRequests& requests = process_->requests();
  if (process_->protocol() >= 4 && (requests.rgb || requests.depth) && obs.image.width == 0) {
    fail("external agent " + program() +
         " asked for \"images\" in its hello, but this run renders none: run it with "
         "--observations rendered (or --render)");
  }
  // One buffer a worker thread (an ExternalAgent is used by one), kept across steps: a message
  // with features is tens to hundreds of kB, and a fresh one each step costs more in page
  // faults than its encoding (bench/agent_protocol_bench.cpp).
  static thread_local std::string message;
  stepMessage(obs, episode_, history_, process_->protocol(), process_->requests(), message);
  std::string reply;
  const std::string extra = process_->unaskedOutput();
  if (!extra.empty()) {
    fail("external agent " + program() + " wrote output nobody asked for before step " +
         std::to_string(obs.step) + " (protocol out of sync): " + brief(extra));
  }
  try {
    process_->send(message);
    reply = process_->receive(pool_->options().step_timeout_s);
  } catch (const ExternalAgentError& e) {
    fail(std::string(e.what()) + " at step " + std::to_string(obs.step));
  }
  history_.push_back(obs.viewpoint_id);
  const std::string where =
      "external agent " + program() + " answered step " + std::to_string(obs.step) + " with ";
  Json r;
  try {
    r = Json::parse(reply);
  } catch (const std::exception&) {
    fail(where + "garbage (not JSON): " + brief(reply));
  }
  if (!r.is_object() || !r.contains("action")) {
    fail(where + "no \"action\" (garbage): " + brief(reply));
  }
  // The optional "step" of a reply names the step it answers (docs/agent-protocol.md).
  if (r.contains("step") &&
      !(r["step"].is_number_integer() && r["step"].get<long long>() == obs.step)) {
    fail(where + "a reply for step " + brief(r["step"].dump()) + " (protocol out of sync)");
  }
  const Json& a = r["action"];
  if (a.is_string() && a.get<std::string>() == "stop") return Action::Stop();
  if (const ActionSpace space = process_->requests().space; space != ActionSpace::kGraph) {
    if (!a.is_string()) {
      fail(where + "an \"action\" that is not a " + actionSpaceName(space) +
           " action (the agent's action_space; garbage): " + brief(reply));
    }
    std::string error;
    const Action action = spaceAction(
        space, a.get<std::string>(),
        [&r](const char* field) {
          ReplyNumber n;
          n.present = r.contains(field);
          if (n.present && r[field].is_number()) n.value = r[field].get<double>();
          return n;
        },
        error);
    if (!error.empty()) fail(where + error + " (garbage): " + brief(reply));
    return action;
  }
  if (a.is_number_integer()) {
    const auto k = a.get<long long>();
    if (k >= 0 && k < static_cast<long long>(obs.candidates.size())) {
      return Action::MoveTo(static_cast<int>(k));
    }
    fail(where + "candidate " + std::to_string(k) + " of " + std::to_string(obs.candidates.size()) +
         " (garbage)");
  }
  fail(where +
       "an action that is neither \"stop\" nor a candidate index (garbage): " + brief(reply));
}

}  // namespace navbridge::agent
