// Cases for the clip-time rules: loop mode at negative times and its cycles turned about +Y with
// the stride (SPEC.md 4.4), loop streams that never end in either direction, the clip clock of
// a stream started outside the clip, the request id of an UNSUBSCRIBED the server sends, the
// first interval of a schedule (5.10), a non-finite RIG_CONTROL seek_time (5.21, 3), and the
// CLIPS loop window in both versions' layouts (5.5).

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec4.hpp>

#include "suite.hpp"

namespace mocap::conformance {
namespace {

using protocol::PoseKind;
using protocol::QueryMode;
using Clock = std::chrono::steady_clock;

constexpr double kPositionTolerance = 1e-6;  // relative to max(1, |p|), as SPEC 4.2
constexpr double kRotationTolerance = 1e-9;

protocol::ClipInfo require_loop_clip(Context& context) {
  const auto clip = context.loop_clip();
  if (!clip) throw CaseSkipped("the server lists no clip with a loop");
  return *clip;
}

glm::dquat rotation_about_y(double angle) { return glm::angleAxis(angle, glm::dvec3(0, 1, 0)); }

// Bone b's world rotation and origin in a world_transforms pose of all bones.
struct Placement {
  glm::dquat rotation;
  glm::dvec3 origin;
};
Placement placement(const protocol::Poses& poses, std::size_t time, std::size_t bone) {
  const double* v = poses.values.data() + time * poses.layout.values_per_pose() + 7 * bone;
  return {glm::dquat(v[3], v[0], v[1], v[2]), glm::dvec3(v[4], v[5], v[6])};
}

std::string text(const glm::dvec3& v) {
  return std::to_string(v.x) + " " + std::to_string(v.y) + " " + std::to_string(v.z);
}

double rotation_error(const glm::dquat& a, const glm::dquat& b) {
  const glm::dvec4 va(a.x, a.y, a.z, a.w), vb(b.x, b.y, b.z, b.w);
  return std::min(glm::length(va - vb), glm::length(va + vb));
}

// SPEC 4.4: the pose at t + T is the pose at t turned by the yaw about +Y around the root's
// origin at 0, and carried on by the stride.
void loop_negative_time_case(Context& context) {
  require_capability(context, "query");
  const protocol::ClipInfo clip = require_loop_clip(context);
  const double period = clip.loop.period_s;
  const glm::dvec3 stride(clip.loop.stride[0], clip.loop.stride[1], clip.loop.stride[2]);
  const glm::dquat turn = rotation_about_y(clip.loop.yaw_per_cycle_rad);
  Connection connection = context.session();
  // Pairs (t, t + T) at negative times, across zero, and forwards (for contrast).
  const std::vector<double> times{0.0,   -0.7 * period, 0.3 * period, -3.4 * period, -2.4 * period,
                                  -1e-3, period - 1e-3, 1.6 * period, 2.6 * period};
  const std::string what = "loop QUERY of " + clip.name + " at negative times";
  const std::uint32_t id = connection.send(
      protocol::Query{clip.name, QueryMode::loop, PoseKind::world_transforms, false, {}, times});
  const auto poses = require_body<protocol::Poses>(
      connection.reply_to(id, what), what + " must be answered with POSES (SPEC 5.8)");
  require(poses.clip_times.size() == times.size(), what + ": POSES time_count differs");
  for (std::size_t i = 0; i < times.size(); ++i)
    require(poses.clip_times[i] == times[i],
            what + ": clip_time " + std::to_string(poses.clip_times[i]) + " for requested " +
                std::to_string(times[i]) +
                ": loop mode takes any time, negative too, unclamped (SPEC 5.8, 5.9)");
  const std::size_t bones = poses.layout.bones.size();
  require(bones > 0 && poses.layout.values_per_pose() == 7 * bones,
          what + ": layout is not world_transforms of all bones");
  const glm::dvec3 p0 = placement(poses, 0, 0).origin;
  for (std::size_t pair = 1; pair + 1 < times.size(); pair += 2) {
    const std::string at = "t=" + std::to_string(times[pair]) + " and t+T: ";
    for (std::size_t b = 0; b < bones; ++b) {
      const Placement before = placement(poses, pair, b);
      const Placement after = placement(poses, pair + 1, b);
      const double rotation_off = rotation_error(after.rotation, turn * before.rotation);
      require(rotation_off <= kRotationTolerance,
              at + "bone " + std::to_string(b) + " world rotation at t+T is not Ry(yaw) times " +
                  "the one at t (off by " + std::to_string(rotation_off) + "; SPEC 4.4)");
      const glm::dvec3 expected = p0 + stride + turn * (before.origin - p0);
      const double off = glm::length(after.origin - expected);
      require(off <= kPositionTolerance * std::max(1.0, glm::length(expected)),
              at + "bone " + std::to_string(b) + " origin at t+T is " + text(after.origin) +
                  ", SPEC 4.4 gives p(0) + stride + Ry(yaw)(x(t) - p(0)) = " + text(expected) +
                  " (off by " + std::to_string(off) + ")");
    }
  }
}

struct Stream {
  std::uint32_t request_id = 0;
  protocol::Subscribed subscribed;
  std::vector<protocol::Pose> frames;
  std::optional<protocol::Message> ended;  // UNSUBSCRIBED
};

Stream subscribe(Connection& connection, const protocol::Subscribe& request,
                 const std::string& what) {
  Stream stream;
  stream.request_id = connection.send(request);
  stream.subscribed = require_body<protocol::Subscribed>(
      connection.reply_to(stream.request_id, what), what + ": SUBSCRIBE must get SUBSCRIBED");
  return stream;
}

// Reads the stream's frames until `duration` passed or UNSUBSCRIBED arrived.
void read(Connection& connection, Stream& stream, Millis duration, const std::string& what) {
  const auto end = Clock::now() + duration;
  while (!stream.ended && Clock::now() < end) {
    const auto left = std::chrono::duration_cast<Millis>(end - Clock::now());
    auto message = connection.receive(std::max(left, Millis(1)));
    require(!connection.eof(), what + ": the server closed the connection");
    if (!message) continue;
    if (const auto* pose = std::get_if<protocol::Pose>(&message->body)) {
      stream.frames.push_back(*pose);
    } else if (std::holds_alternative<protocol::Unsubscribed>(message->body)) {
      stream.ended = *message;
    } else {
      throw CaseFailure(what + ": unexpected " + describe(*message));
    }
  }
}

void unsubscribe(Connection& connection, Stream& stream) {
  const std::uint32_t id =
      connection.send(protocol::Unsubscribe{stream.subscribed.subscription_id});
  while (!stream.ended) {
    auto message = connection.receive();
    require(message.has_value(), "no UNSUBSCRIBED within the timeout");
    if (std::holds_alternative<protocol::Unsubscribed>(message->body) && message->request_id == id)
      stream.ended = *message;
  }
}

// c = start + speed * tau from the first frame (SPEC 5.10), within the server's clock jitter.
void require_clip_clock(const Stream& stream, double start, double speed, const std::string& what) {
  require(!stream.frames.empty(), what + ": no POSE arrived");
  const std::uint64_t first_ns = stream.frames.front().server_time_ns;
  for (const auto& pose : stream.frames) {
    const double tau = static_cast<double>(pose.server_time_ns - first_ns) * 1e-9;
    const double expected = start + speed * tau;
    require(std::abs(pose.clip_time - expected) <= 1e-6 * (1.0 + std::abs(expected)),
            what + ": clip_time " + std::to_string(pose.clip_time) + " at " + std::to_string(tau) +
                " s after the first frame, SPEC 5.10 gives start " + std::to_string(start) +
                " + speed x tau = " + std::to_string(expected));
  }
}

void loop_stream_backwards_case(Context& context) {
  require_capability(context, "subscribe");
  const protocol::ClipInfo clip = require_loop_clip(context);
  Connection connection = context.session();
  const double start = 0.05;
  const double speed = -1.5;
  const std::string what = "a loop stream at speed " + std::to_string(speed);
  Stream stream = subscribe(
      connection,
      {clip.name, QueryMode::loop, PoseKind::world_tips, false, false, 100.0, start, speed, {0}},
      what);
  read(connection, stream, Millis(600), what);
  require(!stream.ended,
          what + " ended with UNSUBSCRIBED after " + std::to_string(stream.frames.size()) +
              " frames (last clip_time " +
              (stream.frames.empty() ? std::string("none")
                                     : std::to_string(stream.frames.back().clip_time)) +
              "): a loop repeats for ever in both directions (SPEC 4.4, 5.10)");
  unsubscribe(connection, stream);
  require_clip_clock(stream, start, speed, what);
  require(stream.frames.back().clip_time < -0.5,
          what + ": clip time only reached " + std::to_string(stream.frames.back().clip_time) +
              " in 0.6 s");
}

// A raw stream that starts outside the clip starts at the nearer end and plays through it; the
// server ends it with UNSUBSCRIBED carrying the SUBSCRIBE's request id.
void stream_start_outside_case(Context& context) {
  require_capability(context, "subscribe");
  const auto& clip = context.any_clip();
  if (clip.duration_s <= 0) throw CaseSkipped("clip " + clip.name + " lasts 0 s");
  const double speed = clip.duration_s / 0.3;  // through the clip in 0.3 s
  struct Run {
    double start_time;
    double speed;
    double first;  // the clamped start
    double last;
  };
  for (const Run& run : {Run{-clip.duration_s - 1.0, speed, 0.0, clip.duration_s},
                         Run{clip.duration_s + 5.0, -speed, clip.duration_s, 0.0}}) {
    Connection connection = context.session();
    const std::string what = "a raw stream with start_time " + std::to_string(run.start_time) +
                             " (clip " + clip.name + " lasts " + std::to_string(clip.duration_s) +
                             " s) at speed " + std::to_string(run.speed);
    Stream stream = subscribe(connection,
                              {clip.name,
                               QueryMode::raw,
                               PoseKind::world_tips,
                               false,
                               false,
                               50.0,
                               run.start_time,
                               run.speed,
                               {0}},
                              what);
    read(connection, stream, Millis(300) + connection.timeout(), what);
    require(stream.ended.has_value(), what + ": no UNSUBSCRIBED at the clip end (SPEC 5.10)");
    require(stream.ended->request_id == stream.request_id,
            what + ": the server's UNSUBSCRIBED carries request id " +
                std::to_string(stream.ended->request_id) + ", not the SUBSCRIBE's " +
                std::to_string(stream.request_id) + " (SPEC 5.10, 5.13)");
    require(stream.frames.size() >= 5,
            what + ": only " + std::to_string(stream.frames.size()) +
                " frames before UNSUBSCRIBED: start_time is clamped into the clip, which then "
                "plays through (SPEC 5.10)");
    require(stream.frames.front().clip_time == run.first,
            what + ": first clip_time " + std::to_string(stream.frames.front().clip_time) +
                ", expected the clamped start " + std::to_string(run.first));
    require(stream.frames.back().clip_time == run.last,
            what + ": last clip_time " + std::to_string(stream.frames.back().clip_time) +
                ", expected the clip end " + std::to_string(run.last));
    // The clip clock runs from the clamped start; the last frame is the clamped end pose.
    Stream inside = stream;
    inside.frames.pop_back();
    require_clip_clock(inside, run.first, run.speed, what);
  }
}

// SPEC 5.10: the first frame at once, the second at most one period later.
void first_interval_case(Context& context) {
  require_capability(context, "subscribe");
  const auto& clip = context.any_clip();
  Connection connection = context.session();
  const QueryMode mode = clip.loop.has_loop ? QueryMode::loop : QueryMode::raw;
  const std::string what = "a 20 Hz stream";
  Stream stream = subscribe(
      connection, {clip.name, mode, PoseKind::world_tips, false, true, 20.0, 0.0, 1.0, {0}}, what);
  read(connection, stream, Millis(200), what);
  unsubscribe(connection, stream);
  require(stream.frames.size() >= 2, what + ": fewer than 2 frames in 200 ms");
  const auto& first = stream.frames[0];
  const auto& second = stream.frames[1];
  require(first.sequence == 0 && first.clip_time == 0.0,
          what + ": the first POSE must be sequence 0 at start_time (SPEC 5.10, 5.12)");
  if (second.sequence != 1) return;  // the server ran late and skipped slot 1: nothing to time
  const double period_ns = 1e9 / stream.subscribed.rate_hz;
  const double interval_ns = static_cast<double>(second.server_time_ns - first.server_time_ns);
  // Half a period of allowance for a server that samples a frame late.
  require(interval_ns > 0 && interval_ns <= 1.5 * period_ns,
          what + ": the first interval is " + std::to_string(interval_ns * 1e-6) +
              " ms for a period of " + std::to_string(period_ns * 1e-6) +
              " ms: the second frame is due at most one period after the first (SPEC 5.10)");
}

void rig_control_nonfinite_seek_case(Context& context) {
  Connection connection = context.session();
  for (const auto command : {protocol::RigCommand::seek, protocol::RigCommand::estop}) {
    for (const double seek :
         {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
      const std::uint32_t id = connection.next_id();
      std::vector<std::byte> frame =
          Connection::encode(id, protocol::RigControl{"token", command, 0.0});
      std::uint64_t bits = 0;
      std::memcpy(&bits, &seek, sizeof bits);
      for (std::size_t i = 0; i < 8; ++i)  // seek_time is the last field
        frame[frame.size() - 8 + i] = static_cast<std::byte>(bits >> (8 * i));
      const std::string what = "RIG_CONTROL " + std::string(protocol::rig_command_name(command)) +
                               " with seek_time " + std::to_string(seek);
      connection.send_bytes(frame);
      require_error(connection.reply_to(id, what), id, protocol::ErrorCode::malformed_payload,
                    code_of(protocol::MessageType::rig_control), "RIG_CONTROL.seek_time",
                    what + " (SPEC 3, 5.21: a non-finite f64 is malformed)");
      require_alive(connection, what);
    }
  }
}

// CLIPS's loop window (SPEC 5.5): the frames of every loop fit its period, and a version 1
// session gets the same clips without it.
void loop_window_case(Context& context) {
  require_loop_clip(context);  // skips when no clip has a loop
  for (const protocol::ClipInfo& each : context.clips()) {
    if (!each.loop.has_loop) continue;
    const protocol::LoopInfo& loop = each.loop;
    const double recorded_s = (loop.last_frame - loop.first_frame) / each.fps;
    const double period_s = recorded_s + loop.transition_s;
    require(std::abs(period_s - loop.period_s) <= 0.5 / each.fps,
            "clip \"" + each.name + "\": loop window frames " + std::to_string(loop.first_frame) +
                ".." + std::to_string(loop.last_frame) + " and transition " +
                std::to_string(loop.transition_s) + " s make a " + std::to_string(period_s) +
                " s cycle, CLIPS.loop_period_s is " + std::to_string(loop.period_s) +
                " (SPEC 5.5)");
  }
  Connection old = context.connect();
  const protocol::Welcome welcome = old.handshake(1);
  require(welcome.version == 1, "HELLO [1] answered with WELCOME.version " +
                                    std::to_string(welcome.version) + " (SPEC 5.1, 7)");
  const std::uint32_t id = old.send(protocol::ListClips{});
  auto listed = require_body<protocol::Clips>(old.reply_to(id, "LIST_CLIPS on version 1"),
                                              "LIST_CLIPS must be answered with CLIPS")
                    .clips;
  std::vector<protocol::ClipInfo> expected = context.clips();
  for (protocol::ClipInfo& each : expected) {
    each.loop.first_frame = each.loop.last_frame = 0;
    each.loop.transition_s = 0.0;
  }
  require(listed == expected,
          "a version 1 session's CLIPS differs from the version 2 clips without their loop "
          "windows (SPEC 5.5)");
}

}  // namespace

std::vector<Case> loop_time_cases() {
  return {
      {"loop_negative_time", "loop QUERY at negative times: unclamped, cycles turn about +Y",
       loop_negative_time_case},
      {"loop_stream_backwards", "a loop stream at negative speed runs on below 0, never ends",
       loop_stream_backwards_case},
      {"stream_start_outside", "a raw stream started outside the clip plays from the nearer end",
       stream_start_outside_case},
      {"first_interval", "the second POSE is due at most one period after the first",
       first_interval_case},
      {"rig_control_nonfinite_seek", "RIG_CONTROL with a NaN/inf seek_time is malformed_payload",
       rig_control_nonfinite_seek_case},
      {"loop_window", "CLIPS loop windows fit the loop period; version 1 CLIPS have none",
       loop_window_case},
  };
}

}  // namespace mocap::conformance
