#pragma once

// A progress bar for long commands (eval, validate, worldgen, report, ...), drawn on stderr.
//
//   ProgressBar bar(episodes.size(), "episodes", quiet);
//   for (...) { ...; bar.update(++done); }
//   bar.finish();
//
// It draws only when stderr is a terminal (isatty) and the command is not quiet, so logs, pipes
// and tests see nothing. A line is "\r[=====     ] 12/40 episodes  3.1/s  ETA 9 s"; it is redrawn
// at most ten times a second (and always at the last item), and finish() ends it with a
// newline. The rate and ETA come from the wall clock: they are display only and never reach a
// result.
//
// Thread safety: update() and finish() may be called from any thread (they lock).

#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace navbridge {

/// A duration for people: "42 s", "3:05", "1:02:03"; "?" when not finite or negative.
std::string durationText(double seconds);

class ProgressBar {
 public:
  /// A bar for `total` items called `unit` ("episodes", "edges"). `quiet`: never draw.
  ProgressBar(std::size_t total, std::string unit, bool quiet = false);
  /// Finishes the bar (see finish()).
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// `done` items are finished (monotonic; smaller values than seen before are ignored).
  void update(std::size_t done);
  /// One more item is finished.
  void tick();
  /// Draws the final state and ends the line; later calls do nothing.
  void finish();
  /// Sets the total, for work whose size is known only once it started.
  void setTotal(std::size_t total);

  /// Text drawn after the rate and ETA (a training loss, ...); redrawn with the next update.
  void setStatus(std::string status);
  /// Whether this bar draws (stderr is a terminal and not quiet).
  bool enabled() const { return enabled_; }
  std::size_t done() const;

  /// The text of one bar line, without the leading carriage return: `done` of `total` `unit`
  /// after `elapsed_s` seconds, `width` characters of bar.
  static std::string line(std::size_t done, std::size_t total, const std::string& unit,
                          double elapsed_s, int width = 30);

 private:
  void drawLocked(bool force);

  mutable std::mutex mutex_;
  std::size_t total_ = 0;
  std::size_t done_ = 0;
  std::string unit_;
  std::string status_;
  bool enabled_ = false;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  bool drawn_ = false;
  std::size_t drawn_done_ = 0;  ///< done_ when last drawn.
};

}  // namespace navbridge
