#pragma once

// External agents: a program started directly (fork/exec, never a shell) that plays the agent
// over JSON lines on its stdin/stdout, in the versioned protocol of docs/agent-protocol.md.
//
//   navbridge -> agent   {"type":"hello","protocol":4,...}      agent -> {"type":"hello",...}
//   navbridge -> agent   {"type":"reset",...}                    (no reply)
//   navbridge -> agent   {"type":"step",...}                     agent -> {"action":"stop"|K}
//
// From version 4 the hello reply may name the agent's action space (graph, lowlevel, waypoint,
// command); a step then carries what agents of that space observe and the reply is a move of
// that space ({"action":"forward"}, {"action":"waypoint",...}, ...).
//
// Failures (the program cannot start, exits, closes its stdout, misses the per-step timeout,
// answers something that is not a valid reply — invalid UTF-8 included — or writes a line nobody
// asked for, which puts it out of step) throw ExternalAgentError with the reason; the
// process is then killed and not reused, and the next episode starts a fresh one. The bridge
// records the reason as the episode's error (end "error") and the run goes on.
//
// Each process runs in its own process group; ending it (terminate) kills the whole group, so
// helpers the agent forked do not outlive it.
//
// Processes are pooled: an ExternalAgent takes an idle process from its pool at reset (or starts
// one) and gives it back, healthy, when it is destroyed, so each worker thread keeps one process
// across episodes. The pool is thread-safe; an ExternalAgent is not (one per worker).
//
// Writing to a process that has exited raises SIGPIPE; the first process started sets SIGPIPE to
// be ignored for the whole program (write errors are then reported as failures).

#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "agent/agent.h"

namespace navbridge::agent {

/// The protocol version navbridge speaks (docs/agent-protocol.md).
constexpr int kAgentProtocolVersion = 4;
/// The oldest protocol still spoken (docs/agent-protocol.md, "Versions").
constexpr int kOldestAgentProtocolVersion = 1;

/// A failure of an external agent; what() gives the reason.
class ExternalAgentError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ExternalAgentOptions {
  std::vector<std::string> argv;  ///< program and arguments; argv[0] is looked up in PATH.
  double step_timeout_s = 30.0;   ///< the longest wait for one reply.
  double start_timeout_s = 30.0;  ///< the longest wait for the hello reply of a fresh process.
};

/// What an agent asked for in its hello reply (versions 3 and 4).
struct AgentRequests {
  bool features = false;  ///< per-view and per-candidate features in every step.
  /// Version 4: the space the agent acts in ("action_space"; graph when not given).
  ActionSpace space = ActionSpace::kGraph;
  /// Version 4 ("images"): the egocentric view's RGB and depth in every step.
  bool rgb = false;
  bool depth = false;

  bool operator==(const AgentRequests& o) const {
    return features == o.features && space == o.space && rgb == o.rgb && depth == o.depth;
  }
};

/// The `step` message (one JSON line, no newline) for an agent of `protocol` (1 to 4): version 1
/// and 2 messages are exactly what those versions always were; version 3 adds "off_graph" and,
/// when `requests.features` and the observation has views, "features" (the 36 x D views as
/// base64 of little-endian float32, row = view index) and each candidate's "feature". Version 4
/// sends a graph agent the version-3 message; an agent of another space (`requests.space`) gets
/// no candidates but its believed floor point ("position"); and, when `requests.rgb` or
/// `requests.depth` and the observation has an image, "images" (base64 of the raw arrays with
/// their shape and dtype). docs/agent-protocol.md has the layout. A features request without
/// views, or an images request without an image, is a programmer error here (ExternalAgent
/// refuses them first).
std::string stepMessage(const Observation& obs, const std::string& episode,
                        const std::vector<std::string>& history, int protocol,
                        const AgentRequests& requests);
/// The same into `out` (replaced), reusing its storage.
void stepMessage(const Observation& obs, const std::string& episode,
                 const std::vector<std::string>& history, int protocol,
                 const AgentRequests& requests, std::string& out);

/// A number field of a reply, as spaceAction reads it: absent, present but not a number
/// (value empty), or its value (non-finite values are refused by spaceAction).
struct ReplyNumber {
  bool present = false;
  std::optional<double> value;
};

/// The action `action` (the reply's "action" text) of an agent of the non-graph `space`, with
/// the numbers it needs from `number(field)`: lowlevel "forward", "turn_left", "turn_right";
/// waypoint "waypoint" with "heading_rad" and "distance_m"; command "command" with "turn_rad"
/// and "distance_m"; "stop" in each (docs/agent-protocol.md). When the reply is not one of
/// these, `error` says why, naming the field (else it is left empty) and the action is STOP.
/// Shared with the Python module, whose agents answer the same.
Action spaceAction(ActionSpace space, const std::string& action,
                   const std::function<ReplyNumber(const char* field)>& number, std::string& error);

/// Splits a command line on spaces (runs of spaces count as one). There is no quoting: an
/// argument cannot contain a space.
std::vector<std::string> splitCommandLine(const std::string& text);

/// One running agent program.
class AgentProcess {
 public:
  /// Starts the program and does the handshake; throws ExternalAgentError on failure.
  explicit AgentProcess(const ExternalAgentOptions& options);
  ~AgentProcess();  ///< closes its stdin, then kills it if it has not exited within 1 s.
  AgentProcess(const AgentProcess&) = delete;
  AgentProcess& operator=(const AgentProcess&) = delete;

  /// Sends one line (a newline is appended).
  void send(const std::string& line);
  /// Reads one line, waiting at most `timeout_s`; throws ExternalAgentError on exit, EOF or
  /// timeout.
  std::string receive(double timeout_s);
  /// What the process has written that no receive() has taken yet (reads what is ready, never
  /// waits). Anything here before a request means the process is out of step with the protocol.
  std::string unaskedOutput();

  /// From the hello reply.
  const std::string& agentName() const { return name_; }
  bool wantsReference() const { return wants_reference_; }
  /// The protocol the agent answered the hello with (1 to 4).
  int protocol() const { return protocol_; }
  /// What it asked for in the hello (versions 3 and 4; nothing for older versions).
  const AgentRequests& requests() const { return requests_; }
  int pid() const { return pid_; }

 private:
  [[noreturn]] void fail(const std::string& what);
  std::string exitDescription();
  void handshake();
  void terminate();  // closes the pipes, then ends and reaps the process
  bool hasExited();  // without reaping: an exited leader keeps its process group id taken
  void reap();       // kills the process group, then reaps the leader

  ExternalAgentOptions options_;
  int pid_ = -1;
  int in_fd_ = -1;   // our end of the child's stdin
  int out_fd_ = -1;  // our end of the child's stdout
  bool reaped_ = false;
  int wait_status_ = 0;
  std::string buffer_;
  std::string name_;
  bool wants_reference_ = false;
  int protocol_ = kAgentProtocolVersion;
  AgentRequests requests_;
};

/// Idle processes of one command, shared by every ExternalAgent made from it.
///
/// The first process's hello decides what the agents of the pool are (requests(): their action
/// space, features and images); a later process whose hello asks otherwise is refused
/// (ExternalAgentError). When the first process cannot start or answers no valid hello, the
/// pool's agents are graph agents asking for nothing (and their episodes fail as that process
/// did).
class AgentProcessPool {
 public:
  explicit AgentProcessPool(ExternalAgentOptions options) : options_(std::move(options)) {}
  /// An idle process, or a fresh one (throws ExternalAgentError when it cannot start, or when
  /// its hello asks otherwise than the first process's).
  std::unique_ptr<AgentProcess> acquire();
  /// What the agents of the pool asked for in their hello; starts the first process (kept idle
  /// for the first episode) when none has been started. Rethrows that start's failure.
  AgentRequests requests();
  /// Gives a healthy process back for the next episode.
  void release(std::unique_ptr<AgentProcess> process);
  const ExternalAgentOptions& options() const { return options_; }
  /// Processes started so far (restarts included).
  int started() const;

 private:
  ExternalAgentOptions options_;
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<AgentProcess>> idle_;
  int started_ = 0;
  std::optional<AgentRequests> requests_;  // the first hello's (default when it failed)
};

/// The Agent that forwards to a pooled process. `reference` is sent in reset only to agents
/// that ask for it in their hello (debugging agents such as docs/examples/oracle_agent.py).
class ExternalAgent : public Agent {
 public:
  ExternalAgent(std::shared_ptr<AgentProcessPool> pool, std::vector<std::string> reference);
  ~ExternalAgent() override;
  std::string name() const override;
  void reset(const EpisodeStart& start) override;
  Action act(const Observation& obs) override;
  /// The space of the pool's hello (AgentProcessPool::requests); throws ExternalAgentError when
  /// the first process cannot start.
  ActionSpace actionSpace() const override;

 private:
  [[noreturn]] void fail(const std::string& reason);
  std::string program() const;  // argv[0], escaped for messages

  std::shared_ptr<AgentProcessPool> pool_;
  std::vector<std::string> reference_;
  std::unique_ptr<AgentProcess> process_;
  std::string episode_;
  std::vector<std::string> history_;
};

}  // namespace navbridge::agent
