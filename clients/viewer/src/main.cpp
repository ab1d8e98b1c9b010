// mocap-view: OpenGL client of mocapd. Interactive window by default; --screenshot renders
// one frame off-screen and exits (used by the tests and for the README image).

#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "client_pose_source.hpp"
#include "interactive_app.hpp"
#include "mocap/subcommand/tls_options.hpp"
#include "mocap/version/version.hpp"
#include "screenshot_mode.hpp"
#include "viewer_options.hpp"

int main(int argc, char** argv) {
  using namespace mocap::viewer;
  ViewerOptions options;
  mocap::net::TlsClientOptions tls;  // only for a tls:// server
  std::string mode_text;
  std::string camera_text = "track";
  std::string size_text;
  std::string layout_text = "side";
  std::string floor_text;

  CLI::App app{"mocap-view: draws the poses a mocapd serves"};
  app.set_version_flag("--version", mocap::version::version_text("mocap-view"),
                       "Print the version, protocol version and git description, then exit");
  app.add_option("--server", options.server,
                 "Server address: HOST:PORT, [IPV6]:PORT, unix:/PATH, or tls://HOST:PORT")
      ->capture_default_str();
  mocap::subcommand::add_tls_client_options(app, tls);  // as mocapctl has them
  app.add_option("--clip", options.clip, "clip to show (default: the first one listed)");
  app.add_option("--mode", mode_text, "raw, fit or loop (default: loop if the clip has one)");
  app.add_option("--camera", camera_text, "track (follows the root) or orbit")
      ->capture_default_str();
  app.add_flag("--ghost", options.ghost,
               "draw the raw frames translucent over fit/loop (in loop mode the frame each phase "
               "came from, moved onto the cycle)");
  app.add_option("--compare", options.compare,
                 "a second clip of the same server, drawn time-locked in violet");
  app.add_option("--compare-layout", layout_text,
                 "side (the compare clip one body height to the right) or overlay")
      ->capture_default_str();
  app.add_flag("--hud", options.hud, "show clip, mode, time, frame and loop cycle (key H)");
  app.add_flag("--bone-names", options.bone_names, "label every bone with its name (key N)");
  app.add_option("--trails", options.trails_s,
                 "paths of the feet and the root over the last SECONDS (key T)")
      ->check(CLI::Range(0.0, 60.0));
  app.add_option("--floor", floor_text,
                 "floor height in world units (default: the lowest point of the raw frames); "
                 "parts below it are tinted yellow");
  app.add_option("--size", size_text, "window or image size WIDTHxHEIGHT (default 1280x720)");
  app.add_option("--screenshot", options.screenshot_path,
                 "render one frame off-screen to this PNG and exit");
  app.add_option("--time", options.time, "clip time of the screenshot, seconds");
  app.add_option("--dump-camera", options.dump_camera_path,
                 "with --screenshot: write view/projection matrices as JSON here");
  CLI11_PARSE(app, argc, argv);

  try {
    if (!mode_text.empty()) {
      options.mode = parse_sample_mode(mode_text);
      if (!options.mode)
        throw std::invalid_argument("--mode \"" + mode_text + "\": expected raw, fit or loop");
    }
    if (camera_text == "track")
      options.camera = CameraKind::track;
    else if (camera_text == "orbit")
      options.camera = CameraKind::orbit;
    else
      throw std::invalid_argument("--camera \"" + camera_text + "\": expected track or orbit");
    if (!size_text.empty()) std::tie(options.width, options.height) = parse_size(size_text);
    const std::optional<CompareLayout> layout = parse_compare_layout(layout_text);
    if (!layout)
      throw std::invalid_argument("--compare-layout \"" + layout_text +
                                  "\": expected side or overlay");
    options.compare_layout = *layout;
    if (!floor_text.empty()) options.floor_height = parse_floor_height(floor_text);
    if (!options.dump_camera_path.empty() && options.screenshot_path.empty())
      throw std::invalid_argument("--dump-camera needs --screenshot");

    const mocap::client::Endpoint endpoint = mocap::client::parse_endpoint(options.server);
    mocap::subcommand::refuse_tls_options_without_tls(
        tls, endpoint.tls, "use --server tls://HOST:PORT, not " + options.server);
    ClientPoseSource source(endpoint, tls);
    if (!options.screenshot_path.empty()) {
      take_screenshot(source, options);
      return 0;
    }
    return run_interactive(source, options);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "mocap-view: %s\n", error.what());
    return 1;
  }
}
