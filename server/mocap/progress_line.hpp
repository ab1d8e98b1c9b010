#pragma once
// The progress line of long `mocap` jobs (retarget, fit, loop --loop auto): one line on stderr,
// drawn only when stderr is a terminal and --quiet was not given, so pipes and logs stay clean.
// It is redrawn in place at most every 100 ms and erased when the job ends, before the results
// are printed. The jobs report through motion::ProgressCallback (mocap/motion/progress.hpp).

#include <chrono>
#include <cstddef>
#include <string>
#include <string_view>

#include "mocap/motion/progress.hpp"

namespace mocap::cli {

class ProgressLine {
 public:
  // `quiet`: --quiet was given. Otherwise drawn when stderr is a terminal.
  explicit ProgressLine(bool quiet);
  ~ProgressLine();  // erases the line (also when the job threw)
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  bool enabled() const noexcept { return enabled_; }
  // What to hand the job: draws on this line, or empty when the line is not drawn (the job then
  // skips its calls).
  motion::ProgressCallback callback();
  // Erases the line; later reports are ignored.
  void finish();

 private:
  void report(const motion::ProgressStep& step);
  void draw(std::string text);

  bool enabled_ = false;
  std::size_t width_ = 80;  // terminal columns: a longer line would wrap and not redraw
  std::size_t drawn_ = 0;   // characters on the line now
  std::string last_stage_;
  std::size_t last_pass_ = 0;
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace mocap::cli
