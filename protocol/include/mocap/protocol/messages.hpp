#pragma once
// Decoded form of every message of protocol versions 1 and 2 (field meanings: protocol/SPEC.md).
//
// Plain value types: a Message is a request id plus one alternative of Body. Angles and
// lengths are in the units named by SKELETON (the clip's own ASF units) unless a field's name
// says otherwise.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "mocap/protocol/wire.hpp"

namespace mocap::protocol {

// How a clip is sampled: raw AMC frames (linear between frames), the fitted B-spline, or the
// seamless travelling loop built from it.
enum class QueryMode : std::uint8_t { raw = 0, fit = 1, loop = 2 };

// What each bone contributes to a pose.
enum class PoseKind : std::uint8_t {
  dof_values = 0,         // the bone's channels in AMC order and units (0..7 values)
  local_quaternions = 1,  // rotation relative to the parent: x, y, z, w
  world_transforms = 2,   // world rotation x, y, z, w then world origin x, y, z
  world_tips = 3,         // world position of the bone's tip x, y, z
};

enum class Dof : std::uint8_t { rx = 0, ry = 1, rz = 2, tx = 3, ty = 4, tz = 5, l = 6 };
enum class AngleUnit : std::uint8_t { degrees = 0, radians = 1 };
enum class RigCommand : std::uint8_t {
  arm = 0,
  disarm = 1,
  estop = 2,
  start = 3,
  stop = 4,
  seek = 5,
  select = 6  // RIG_STATUS only: the answer to RIG_PLAYBACK
};
enum class RigState : std::uint8_t {
  disarmed = 0,
  armed = 1,
  running = 2,
  estopped = 3,
  fault = 4
};

std::string_view query_mode_name(QueryMode mode) noexcept;  // "raw", "fit", "loop"
std::string_view pose_kind_name(PoseKind kind) noexcept;    // "dof_values", ...
std::string_view dof_name(Dof dof) noexcept;                // "rx", ..., "l"
std::string_view angle_unit_name(AngleUnit unit) noexcept;  // "degrees", "radians"
std::string_view rig_command_name(RigCommand command) noexcept;
std::string_view rig_state_name(RigState state) noexcept;

// Values one bone contributes for `kind` (dof_values: its dof count), doubled with velocities.
std::size_t values_per_bone(PoseKind kind, std::size_t dof_count, bool velocities) noexcept;

struct Hello {
  std::vector<std::uint16_t> versions;  // offered, most preferred first
  std::string client_name;
  bool operator==(const Hello&) const = default;
};

struct Welcome {
  std::uint16_t version = kProtocolVersion;          // the one the server picked
  std::uint32_t max_payload_size = kMaxPayloadSize;  // largest payload the server accepts
  std::string server_name;
  std::vector<std::string> capabilities;  // "query", "subscribe", "rig-control", ...
  bool operator==(const Welcome&) const = default;
};

// Replies to the request whose id is in the frame header (0: not tied to a request).
struct Error {
  ErrorCode code = ErrorCode::internal;
  std::uint16_t failed_type = 0;  // type code of the offending frame, 0 if unknown
  std::string text;
  bool operator==(const Error&) const = default;
};

struct ListClips {
  bool operator==(const ListClips&) const = default;
};

struct LoopInfo {
  bool has_loop = false;  // when false the other fields are 0
  double period_s = 0.0;
  std::array<double, 3> stride{};  // root displacement per cycle, ASF length units
  double yaw_per_cycle_rad = 0.0;
  // The loop's source window (version 2; 0 on a version 1 connection): cycle time u in
  // [0, (last_frame - first_frame) / fps] plays raw frame first_frame + u * fps; the rest of the
  // cycle, transition_s long (0 for a recorded window), is a synthesised transition.
  std::uint32_t first_frame = 0;
  std::uint32_t last_frame = 0;
  double transition_s = 0.0;
  bool operator==(const LoopInfo&) const = default;
};

struct ClipInfo {
  std::string name;
  double duration_s = 0.0;
  double fps = 0.0;
  std::uint32_t frame_count = 0;
  LoopInfo loop;
  double fit_rms_error = 0.0;  // spline fit vs raw frames, channel units (degrees, lengths)
  double fit_max_error = 0.0;
  bool operator==(const ClipInfo&) const = default;
};

struct Clips {
  std::vector<ClipInfo> clips;
  bool operator==(const Clips&) const = default;
};

struct GetSkeleton {
  std::string clip;
  bool operator==(const GetSkeleton&) const = default;
};

struct DofLimit {
  double min = 0.0;  // may be -inf
  double max = 0.0;  // may be +inf
  bool operator==(const DofLimit&) const = default;
};

struct Bone {
  std::string name;
  std::int32_t parent = -1;  // index into Skeleton::bones; -1 only for the root
  std::array<double, 3> direction{};
  double length = 0.0;
  std::array<double, 3> axis{};                   // angles of the ASF `axis` line
  std::array<char, 3> axis_order{'X', 'Y', 'Z'};  // application order, a permutation of XYZ
  std::vector<Dof> dofs;
  std::vector<DofLimit> limits;  // empty, or one per dof
  bool operator==(const Bone&) const = default;
};

struct Skeleton {
  std::string clip;
  std::string name;
  double length_unit = 1.0;  // ASF `:units length`
  AngleUnit angle_unit = AngleUnit::degrees;
  std::array<double, 3> root_position{};
  std::array<double, 3> root_orientation{};
  std::vector<Bone> bones;  // ASF order, [0] is the root
  bool operator==(const Skeleton&) const = default;
};

struct Query {
  std::string clip;
  QueryMode mode = QueryMode::fit;
  PoseKind kind = PoseKind::dof_values;
  bool velocities = false;
  std::vector<std::uint16_t> bones;  // subset in output order; empty means all bones
  std::vector<double> times;         // clip seconds, at least one
  bool operator==(const Query&) const = default;
};

// How the values of one pose are laid out: for each listed bone, values_per_bone[i] doubles.
struct PoseLayout {
  PoseKind kind = PoseKind::dof_values;
  bool velocities = false;  // each bone's block is followed by its time derivative
  std::vector<std::uint16_t> bones;
  std::vector<std::uint8_t> values_per_bone;
  std::size_t values_per_pose() const noexcept;
  bool operator==(const PoseLayout&) const = default;
};

struct Poses {
  PoseLayout layout;
  std::vector<double> clip_times;  // one per queried time
  std::vector<double> values;      // clip_times.size() * layout.values_per_pose(), time-major
  bool operator==(const Poses&) const = default;
};

struct Subscribe {
  std::string clip;
  QueryMode mode = QueryMode::loop;
  PoseKind kind = PoseKind::dof_values;
  bool velocities = false;
  bool repeat = false;  // raw/fit: wrap clip time at the end instead of stopping
  double rate_hz = 60.0;
  double start_time = 0.0;  // clip seconds
  double speed = 1.0;       // clip seconds per wall second; may be 0 or negative
  std::vector<std::uint16_t> bones;
  // Slots the server missed (it ran late) are sent late instead of skipped (SPEC.md 5.12).
  bool catch_up = false;
  bool operator==(const Subscribe&) const = default;
};

struct Subscribed {
  std::uint32_t subscription_id = 0;
  double rate_hz = 0.0;  // the rate the server will actually deliver
  bool operator==(const Subscribed&) const = default;
};

struct Pose {
  std::uint32_t subscription_id = 0;
  std::uint64_t sequence = 0;        // counts produced frames, including dropped ones
  std::uint64_t server_time_ns = 0;  // server monotonic clock when the pose was sampled
  double clip_time = 0.0;
  std::uint32_t dropped_frames = 0;  // frames dropped since the previous delivered one
  PoseLayout layout;
  std::vector<double> values;
  bool operator==(const Pose&) const = default;
};

struct Unsubscribe {
  std::uint32_t subscription_id = 0;
  bool operator==(const Unsubscribe&) const = default;
};

struct Unsubscribed {
  std::uint32_t subscription_id = 0;
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_dropped = 0;
  bool operator==(const Unsubscribed&) const = default;
};

// NTP-style clock probe: t0 = client_send_ns, t1 = server_receive_ns, t2 = server_send_ns.
struct TimeRequest {
  std::uint64_t client_send_ns = 0;
  bool operator==(const TimeRequest&) const = default;
};

struct TimeReply {
  std::uint64_t client_send_ns = 0;
  std::uint64_t server_receive_ns = 0;
  std::uint64_t server_send_ns = 0;
  bool operator==(const TimeReply&) const = default;
};

struct StatsRequest {
  bool operator==(const StatsRequest&) const = default;
};

struct StatEntry {
  std::string key;
  std::variant<std::uint64_t, std::string> value;
  bool operator==(const StatEntry&) const = default;
};

struct StatsReply {
  std::vector<StatEntry> entries;  // keys unique
  bool operator==(const StatsReply&) const = default;
};

struct Reload {
  std::string token;
  bool operator==(const Reload&) const = default;
};

struct Reloaded {
  std::uint32_t clip_count = 0;
  bool operator==(const Reloaded&) const = default;
};

struct RigControl {
  std::string token;
  RigCommand command = RigCommand::stop;
  double seek_time = 0.0;  // clip seconds, used by seek
  bool operator==(const RigControl&) const = default;
};

struct RigStatus {
  RigCommand command = RigCommand::stop;  // the command being answered (select: RIG_PLAYBACK)
  RigState state = RigState::disarmed;
  bool operator==(const RigStatus&) const = default;
};

// Selects what the rig plays; answered by RIG_STATUS with command `select`.
struct RigPlayback {
  std::string token;
  std::string clip;
  QueryMode mode = QueryMode::raw;
  double speed = 1.0;  // clip seconds per second, > 0
  bool loop = true;
  bool operator==(const RigPlayback&) const = default;
};

using Body =
    std::variant<Hello, Welcome, Error, ListClips, Clips, GetSkeleton, Skeleton, Query, Poses,
                 Subscribe, Subscribed, Pose, Unsubscribe, Unsubscribed, TimeRequest, TimeReply,
                 StatsRequest, StatsReply, Reload, Reloaded, RigControl, RigStatus, RigPlayback>;

struct Message {
  std::uint32_t request_id = 0;  // responses echo the request's id
  Body body;
  bool operator==(const Message&) const = default;
};

MessageType message_type(const Body& body) noexcept;
// An empty message of `type` (what decode fills in).
Body make_body(MessageType type);

}  // namespace mocap::protocol
