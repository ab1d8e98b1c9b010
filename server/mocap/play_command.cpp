// `mocap play [SKEL MOTION]`: the main job. Plays a clip (default: the embedded demo run) in
// real time, looping, and prints a one-line pose summary at a fixed rate until --seconds have
// passed or SIGINT/SIGTERM arrives.

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "clip_loading.hpp"
#include "command.hpp"
#include "json_writer.hpp"
#include "mocap/motion/bvh.hpp"
#include "play_summary.hpp"
#include "pose_sampler.hpp"

namespace mocap::cli {

namespace {

struct PlayOptions {
  std::vector<std::string> files;  // empty, or skeleton and motion
  double fps = 120.0;
  double seconds = 0.0;  // 0: until interrupted
  double rate = 10.0;
  double speed = 1.0;
};

volatile std::sig_atomic_t g_stop_requested = 0;

extern "C" void request_stop(int /*signal*/) { g_stop_requested = 1; }

// Restores the previous handlers when playback ends.
class StopSignals {
 public:
  StopSignals()
      : previous_int_(std::signal(SIGINT, request_stop)),
        previous_term_(std::signal(SIGTERM, request_stop)) {
    g_stop_requested = 0;
  }
  ~StopSignals() {
    std::signal(SIGINT, previous_int_);
    std::signal(SIGTERM, previous_term_);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  using Handler = void (*)(int);
  Handler previous_int_;
  Handler previous_term_;
};

void check_options(const PlayOptions& options) {
  if (options.files.size() == 1 && !motion::is_bvh_path(options.files[0]))
    throw UsageError(
        "play takes both SKELETON and MOTION, a BVH file, or nothing (for the demo clip)");
  if (!std::isfinite(options.seconds) || options.seconds < 0.0)
    throw UsageError("--seconds must be >= 0 (0 = until Ctrl-C), got " +
                     format_double(options.seconds));
  if (!std::isfinite(options.rate) || options.rate <= 0.0 || options.rate > 1000.0)
    throw UsageError("--rate must be in (0, 1000] Hz, got " + format_double(options.rate));
  if (!std::isfinite(options.speed) || options.speed <= 0.0 || options.speed > 1000.0)
    throw UsageError("--speed must be in (0, 1000], got " + format_double(options.speed));
}

int run_play(const PlayOptions& options) {
  check_options(options);
  const motion::Clip clip =
      options.files.empty()
          ? demo_clip(options.fps)
          : load_clip(options.files[0], options.files.size() == 2 ? options.files[1] : "",
                      options.fps);
  const std::unique_ptr<PoseSampler> sampler = make_pose_sampler("raw", clip);
  const PlaySummary summary(clip.asf);
  const bool terminal = isatty(STDOUT_FILENO) != 0;
  const double duration = clip.raw.duration();

  std::fprintf(stderr, "playing %s + %s: %zu frames, %.3f s at %g fps, speed %g, %g Hz%s\n",
               clip.origin.skeleton_file.c_str(), clip.origin.motion_file.c_str(),
               clip.raw.frame_count(), duration, clip.raw.fps(), options.speed, options.rate,
               options.seconds > 0.0 ? "" : " (Ctrl-C to stop)");

  const StopSignals signals;
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto tick = std::chrono::duration<double>(1.0 / options.rate);
  for (long long k = 0; g_stop_requested == 0; ++k) {
    const auto due =
        start + std::chrono::duration_cast<Clock::duration>(tick * static_cast<double>(k));
    // Sleep in short steps so a signal stops playback promptly.
    while (g_stop_requested == 0 && Clock::now() < due)
      std::this_thread::sleep_for(
          std::min<Clock::duration>(due - Clock::now(), std::chrono::milliseconds(20)));
    if (g_stop_requested != 0) break;
    const double wall = std::chrono::duration<double>(Clock::now() - start).count();
    if (options.seconds > 0.0 && wall > options.seconds) break;

    const double clip_time = duration > 0.0 ? std::fmod(wall * options.speed, duration) : 0.0;
    const std::size_t frame = clip.raw.locate(clip_time).frame;
    const std::string line = summary.line(wall, clip_time, frame, sampler->sample(clip_time));
    if (terminal) {
      std::printf("\r\033[K%s", line.c_str());
    } else {
      std::printf("%s\n", line.c_str());
    }
    std::fflush(stdout);
  }
  if (terminal) std::printf("\n");
  std::fprintf(stderr, "stopped after %.2f s%s\n",
               std::chrono::duration<double>(Clock::now() - start).count(),
               g_stop_requested != 0 ? " (interrupted)" : "");
  return kExitOk;
}

}  // namespace

Command add_play_command(CLI::App& parent) {
  auto options = std::make_shared<PlayOptions>();
  CLI::App* app = parent.add_subcommand(
      "play",
      "Play a clip in real time (default: the embedded demo run), printing a live pose "
      "summary");
  app->add_option("files", options->files,
                  "SKELETON.asf MOTION.amc, or FILE.bvh, or nothing for the embedded demo")
      ->expected(0, 2);
  app->add_option("--fps", options->fps, "Frame rate of the AMC")->capture_default_str();
  app->add_option("--seconds", options->seconds, "Stop after this many seconds (0: until Ctrl-C)")
      ->capture_default_str();
  app->add_option("--rate", options->rate, "Summary lines per second")->capture_default_str();
  app->add_option("--speed", options->speed, "Playback speed factor")->capture_default_str();
  return {app, [options] { return run_play(*options); }};
}

}  // namespace mocap::cli
