#include "sim/core/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace navbridge {

std::string durationText(double s) {
  if (!std::isfinite(s) || s < 0.0) return "?";
  const long v = std::lround(s);
  if (v < 60) return fmt::format("{} s", v);
  if (v < 3600) return fmt::format("{}:{:02d}", v / 60, v % 60);
  return fmt::format("{}:{:02d}:{:02d}", v / 3600, (v / 60) % 60, v % 60);
}

ProgressBar::ProgressBar(std::size_t total, std::string unit, bool quiet)
    : total_(total),
      unit_(std::move(unit)),
      enabled_(!quiet && isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressBar::~ProgressBar() { finish(); }

std::string ProgressBar::line(std::size_t done, std::size_t total, const std::string& unit,
                              double elapsed_s, int width) {
  const std::size_t shown = total ? std::min(done, total) : done;
  const int fill = total ? static_cast<int>(static_cast<double>(width) *
                                            static_cast<double>(shown) / static_cast<double>(total))
                         : 0;
  const double rate = elapsed_s > 0.0 ? static_cast<double>(done) / elapsed_s : 0.0;
  std::string text = "[" + std::string(static_cast<std::size_t>(fill), '=') +
                     std::string(static_cast<std::size_t>(width - fill), ' ') + "] " +
                     fmt::format("{}/{} {}", done, total, unit);
  if (rate > 0.0) {
    text += rate >= 10.0 ? fmt::format("  {:.0f}/s", rate) : fmt::format("  {:.2f}/s", rate);
    if (total > done) {
      text += "  ETA " + durationText(static_cast<double>(total - done) / rate);
    } else {
      text += "  " + durationText(elapsed_s);
    }
  }
  return text;
}

void ProgressBar::drawLocked(bool force) {
  if (!enabled_ || finished_) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && drawn_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  drawn_ = true;
  drawn_done_ = done_;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  // Trailing spaces clear what a longer previous line left.
  std::fprintf(stderr, "\r%s%s%s   ", line(done_, total_, unit_, elapsed).c_str(),
               status_.empty() ? "" : "  ", status_.c_str());
  std::fflush(stderr);
}

void ProgressBar::update(std::size_t done) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (done < done_) return;
  done_ = done;
  drawLocked(done_ >= total_);
}

void ProgressBar::tick() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++done_;
  drawLocked(done_ >= total_);
}

void ProgressBar::setTotal(std::size_t total) {
  std::lock_guard<std::mutex> lock(mutex_);
  total_ = total;
  drawLocked(true);
}

void ProgressBar::setStatus(std::string status) {
  std::lock_guard<std::mutex> lock(mutex_);
  status_ = std::move(status);
}

std::size_t ProgressBar::done() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return done_;
}

void ProgressBar::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  if (!drawn_ || drawn_done_ != done_) drawLocked(true);
  if (enabled_ && drawn_) {
    std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }
  finished_ = true;
}

}  // namespace navbridge
