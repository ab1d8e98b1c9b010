#pragma once
// Progress of the long offline jobs (fit_clip, find_loop_window, retarget): each calls a
// callback its caller passes in between units of work. The library itself prints nothing; a
// tool decides whether and how to show it (`mocap` draws one line on a terminal).

#include <cstddef>
#include <functional>
#include <string_view>

namespace mocap::motion {

struct ProgressStep {
  std::string_view stage;  // what the job is doing now, e.g. "fit: checking frames"
  // 1, 2, ... in a job that repeats its stages until it is done (the rounds of fit_clip and of
  // retarget), 0 in one that does not.
  std::size_t pass = 0;
  std::size_t done = 0;   // units of `stage` finished, 1..total
  std::size_t total = 0;  // units in `stage`; 0 for a stage that is not counted
};

// Called on the job's own thread, as often as once per frame: it should be cheap (throttle any
// drawing). An exception it throws ends the job and propagates to the job's caller.
using ProgressCallback = std::function<void(const ProgressStep&)>;

}  // namespace mocap::motion
