#include "progress_line.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <cstdio>

namespace mocap::cli {

namespace {

constexpr auto kRedrawInterval = std::chrono::milliseconds(100);

// "fit: checking frames, round 3: 4200/7200 (58%)"; uncounted stages are their name only.
std::string describe(const motion::ProgressStep& step) {
  std::string text(step.stage);
  if (step.pass > 0) text += ", round " + std::to_string(step.pass);
  if (step.total > 0) {
    const std::size_t percent = step.done >= step.total ? 100 : 100 * step.done / step.total;
    text += ": " + std::to_string(step.done) + "/" + std::to_string(step.total) + " (" +
            std::to_string(percent) + "%)";
  }
  return text;
}

}  // namespace

ProgressLine::ProgressLine(bool quiet) : enabled_(!quiet && ::isatty(STDERR_FILENO) == 1) {
  winsize size{};
  if (enabled_ && ::ioctl(STDERR_FILENO, TIOCGWINSZ, &size) == 0 && size.ws_col > 1)
    width_ = size.ws_col;
}

ProgressLine::~ProgressLine() { finish(); }

motion::ProgressCallback ProgressLine::callback() {
  if (!enabled_) return {};
  return [this](const motion::ProgressStep& step) { report(step); };
}

void ProgressLine::finish() {
  if (!enabled_) return;
  if (drawn_ > 0) draw("");
  enabled_ = false;
}

void ProgressLine::report(const motion::ProgressStep& step) {
  if (!enabled_) return;
  // A new stage or round is drawn at once, counting within one at most every kRedrawInterval.
  const auto now = std::chrono::steady_clock::now();
  const bool moved_on = step.stage != last_stage_ || step.pass != last_pass_;
  if (!moved_on && now - last_draw_ < kRedrawInterval) return;
  last_stage_ = step.stage;
  last_pass_ = step.pass;
  last_draw_ = now;
  draw(describe(step));
}

void ProgressLine::draw(std::string text) {
  // Spaces instead of an erase-line escape, so a dumb terminal shows it too; one column short
  // of the width, so the cursor never wraps to the next line.
  if (text.size() >= width_) text.resize(width_ - 1);
  std::string line = "\r" + text;
  if (drawn_ > text.size()) line += std::string(drawn_ - text.size(), ' ') + "\r" + text;
  drawn_ = text.size();
  std::fputs(line.c_str(), stderr);
  std::fflush(stderr);
}

}  // namespace mocap::cli
