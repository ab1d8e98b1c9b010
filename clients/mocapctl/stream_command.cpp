// `mocapctl stream CLIP --rate HZ --seconds S [--format text|json|csv]`: subscribe and print one
// line per POSE frame (text), one JSON object per frame (json) or a CSV row per frame (csv).
// `--osc HOST:PORT` also forwards every frame as an OSC bundle (osc_forward.hpp).

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "arguments.hpp"
#include "command.hpp"
#include "json_text.hpp"
#if MOCAP_HAVE_OSC
#include "osc_forward.hpp"
#endif
#include "pose_formats.hpp"
#include "pose_text.hpp"

namespace mocap::ctl {

namespace {

struct StreamOptions {
  std::string clip;
  std::string mode = "raw";
  std::string kind = "world_tips";
  std::string bones;
  double rate_hz = 60.0;
  double seconds = 2.0;
  double start_time = 0.0;
  double speed = 1.0;
  bool repeat = false;
  bool catch_up = false;
  bool velocities = false;
  bool values = false;
  std::string format = "text";
  std::string osc;  // HOST:PORT to forward every frame to as OSC; empty: none
  std::string osc_prefix = "mocap";
};

#if MOCAP_HAVE_OSC
// The pose's time on this machine's wall clock, in Unix nanoseconds: its server time mapped
// through the clock sync when there is one, else the time it arrived.
std::int64_t wall_ns_of(const client::Client& client, bool synced, const protocol::Pose& pose) {
  const std::int64_t wall_now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                    std::chrono::system_clock::now().time_since_epoch())
                                    .count();
  if (!synced) return wall_now;
  return wall_now - (client::Client::local_now_ns() - client.server_to_local(pose.server_time_ns));
}
#endif

// One frame in the json or csv form (docs/clients.md, "Output formats"); `age_us` is left out
// (json) or empty (csv) without a clock sync.
std::string machine_frame(OutputFormat format, const std::string& clip, const PoseFields& fields,
                          const protocol::Pose& pose, std::optional<double> age_us) {
  if (pose.layout != fields.layout())
    throw client::ProtocolError("server changed the pose layout of subscription " +
                                std::to_string(pose.subscription_id) + " at frame " +
                                std::to_string(pose.sequence));
  const std::string sequence = std::to_string(pose.sequence);
  const std::string server_time = std::to_string(pose.server_time_ns);
  const std::string dropped = std::to_string(pose.dropped_frames);
  if (format == OutputFormat::csv)
    return csv_cell(clip) + "," + sequence + "," + server_time + "," +
           format_double(pose.clip_time) + "," + dropped + "," +
           (age_us ? format_double(*age_us) : "") + "," + fields.csv_cells(pose.values) + "\n";
  return "{\"clip\": " + json_quote(clip) + ", \"seq\": " + sequence +
         ", \"server_time_ns\": " + server_time +
         ", \"clip_time\": " + format_double(pose.clip_time) + ", \"dropped\": " + dropped +
         (age_us ? ", \"age_us\": " + format_double(*age_us) : "") +
         ", \"bones\": " + fields.json_bones(pose.values) + "}\n";
}

int run_stream(const GlobalOptions& global, const StreamOptions& options) {
  if (!(options.seconds > 0.0) || options.seconds > 86400.0)
    throw UsageError("--seconds must be in (0, 86400], got " + format_double(options.seconds));
  const OutputFormat format = parse_format(options.format);
  client::Client client = connect(global);
  const protocol::Skeleton skeleton = client.get_skeleton(options.clip);
  protocol::Subscribe request{.clip = options.clip,
                              .mode = parse_mode(options.mode),
                              .kind = parse_kind(options.kind),
                              .velocities = options.velocities,
                              .repeat = options.repeat,
                              .rate_hz = options.rate_hz,
                              .start_time = options.start_time,
                              .speed = options.speed,
                              .bones = {},
                              .catch_up = options.catch_up};
  if (!options.bones.empty()) request.bones = parse_bones(options.bones, skeleton);
#if MOCAP_HAVE_OSC
  std::unique_ptr<OscForward> osc;
  if (!options.osc.empty())
    osc = std::make_unique<OscForward>(options.osc, options.osc_prefix, options.clip, skeleton);
#else
  if (!options.osc.empty())
    throw UsageError(
        "--osc: this mocapctl was built without OSC (CMake option MOCAP_WITH_OSC, "
        "liblo)");
#endif
  // Machine formats keep stdout to the frames (the header first, so it is there even when no
  // frame comes); what the text form says around them goes to stderr.
  std::optional<PoseFields> fields;
  if (format != OutputFormat::text) {
    fields.emplace(skeleton,
                   requested_layout(skeleton, request.kind, request.velocities, request.bones));
    if (format == OutputFormat::csv)
      std::cout << "clip,seq,server_time_ns,clip_time,dropped,age_us," << fields->csv_header()
                << std::endl;
  }
  std::ostream& notes = format == OutputFormat::text ? std::cout : std::cerr;
  // Age of each frame needs the server clock mapped onto ours.
  const bool synced = client.has_capability("time");
  if (synced) client.sync_clock(8);

  bool ended = false;
  std::uint64_t frames = 0;
  const auto on_pose = [&](const protocol::Pose& pose) {
    ++frames;
#if MOCAP_HAVE_OSC
    if (osc) osc->send(pose, wall_ns_of(client, synced, pose));
#endif
    char line[256];
    const double age_us = synced
                              ? static_cast<double>(client::Client::local_now_ns() -
                                                    client.server_to_local(pose.server_time_ns)) /
                                    1e3
                              : 0.0;
    if (fields) {
      // Flushed per frame so a pipe (`| jq`) sees each one as it arrives.
      std::cout << machine_frame(format, options.clip, *fields, pose,
                                 synced ? std::optional<double>(age_us) : std::nullopt)
                << std::flush;
      return;
    }
    std::snprintf(line, sizeof line, "seq %llu  server %.9f s  clip %.6f s  dropped %u",
                  static_cast<unsigned long long>(pose.sequence),
                  static_cast<double>(pose.server_time_ns) / 1e9, pose.clip_time,
                  pose.dropped_frames);
    std::string text = line;
    if (synced) {
      std::snprintf(line, sizeof line, "  age %.1f us", age_us);
      text += line;
    }
    text += '\n';
    if (options.values) text += format_pose_lines(skeleton, pose.layout, pose.values);
    std::cout << text;
  };
  std::uint64_t server_sent = 0;
  std::uint64_t server_dropped = 0;
  const auto on_end = [&](const protocol::Unsubscribed& done) {
    ended = true;
    server_sent = done.frames_sent;
    server_dropped = done.frames_dropped;
  };
  const protocol::Subscribed subscribed = client.subscribe(request, on_pose, on_end);
  notes << "subscribed " << subscribed.subscription_id << " at "
        << format_double(subscribed.rate_hz) << " Hz\n";

  const auto stop =
      std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                             std::chrono::duration<double>(options.seconds));
  while (!ended) {
    const auto left =
        std::chrono::ceil<std::chrono::milliseconds>(stop - std::chrono::steady_clock::now());
    if (left.count() <= 0) break;
    client.poll(left);
  }
  const bool server_ended = ended;
  if (!ended) client.unsubscribe(subscribed.subscription_id);
  notes << (server_ended ? "stream ended by the server" : "unsubscribed") << ": received " << frames
        << ", server sent " << server_sent << ", server dropped " << server_dropped << '\n';
#if MOCAP_HAVE_OSC
  if (osc) {
    notes << "osc: " << osc->sent() << " bundle(s) sent to " << options.osc << ", " << osc->errors()
          << " send error(s)"
          << (osc->errors() != 0 ? " (last: " + osc->last_error() + ")" : std::string()) << '\n';
    if (osc->errors() != 0) return kExitConnection;  // the network would not take them
  }
#endif
  return kExitOk;
}

}  // namespace

Command add_stream_command(CLI::App& parent, const GlobalOptions& global) {
  auto options = std::make_shared<StreamOptions>();
  CLI::App* app = parent.add_subcommand("stream", "Subscribe to a clip and print frames");
  add_clip_argument(*app, options->clip);
  app->add_option("--rate", options->rate_hz, "Frames per second")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app->add_option("--seconds", options->seconds, "How long to stream")->capture_default_str();
  add_mode_option(*app, options->mode);
  add_kind_option(*app, options->kind);
  add_bones_option(*app, options->bones);
  app->add_option("--start", options->start_time, "Clip time of the first frame (s)")
      ->capture_default_str();
  app->add_option("--speed", options->speed, "Clip seconds per wall-clock second")
      ->capture_default_str();
  app->add_flag("--repeat", options->repeat, "raw/fit: wrap at the clip end instead of stopping");
  app->add_flag("--catch-up", options->catch_up,
                "Send slots the server missed late instead of dropping them (capability catch-up)");
  app->add_flag("--velocities", options->velocities, "Also stream time derivatives");
  app->add_flag("--values", options->values,
                "text: also print every frame's values, one bone per line (json and csv always "
                "carry them)");
  app->add_option("--format", options->format,
                  "text (one line per frame), json (one JSON object per frame per line) or csv "
                  "(a header row, then one row per frame); docs/clients.md names the fields")
      ->check(CLI::IsMember(kFormatNames))
      ->capture_default_str();
  app->add_option("--osc", options->osc,
                  "Also send every frame as an OSC bundle over UDP to HOST:PORT: /PREFIX/CLIP/BONE "
                  "and /PREFIX/CLIP/time, as mocapd's [[osc]] output (docs/clients.md \"OSC\")")
      ->type_name("HOST:PORT");
  app->add_option("--osc-prefix", options->osc_prefix,
                  "First part(s) of every OSC address (empty: none)")
      ->capture_default_str();
  return {app, [&global, options] { return run_stream(global, *options); }};
}

}  // namespace mocap::ctl
