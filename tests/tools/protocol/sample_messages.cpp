#include "sample_messages.hpp"

#include <limits>

namespace mocap::protocol {
namespace {

// Two clips: one with a loop, one without.
Clips sample_clips() {
  Clips clips;
  ClipInfo run;
  run.name = "run";
  run.duration_s = 0.75;
  run.fps = 120.0;
  run.frame_count = 91;
  run.loop = LoopInfo{true, 0.7, {0.0, 0.0, 23.5}, 0.015625, 3, 87, 0.0};
  run.fit_rms_error = 0.125;
  run.fit_max_error = 0.5;
  ClipInfo kick;
  kick.name = "kick";
  kick.duration_s = 4.0;
  kick.fps = 120.0;
  kick.frame_count = 481;
  kick.fit_rms_error = 0.0625;
  kick.fit_max_error = 0.25;
  clips.clips = {run, kick};
  return clips;
}

// `clips` as a version 1 session carries them: no loop window (SPEC.md 5.5).
Clips without_loop_window(Clips clips) {
  for (ClipInfo& clip : clips.clips) {
    clip.loop.first_frame = clip.loop.last_frame = 0;
    clip.loop.transition_s = 0.0;
  }
  return clips;
}

// A loop closed by a synthesised transition: frames 40..220 (1.5 s) as recorded, then 1 s of
// transition, a 2.5 s cycle.
Clips sample_transition_loop_clips() {
  ClipInfo kick;
  kick.name = "kick";
  kick.duration_s = 4.0;
  kick.fps = 120.0;
  kick.frame_count = 481;
  kick.loop = LoopInfo{true, 2.5, {4.0, 0.0, 0.0}, 0.5, 40, 220, 1.0};
  kick.fit_rms_error = 0.0625;
  kick.fit_max_error = 0.25;
  return Clips{{kick}};
}

// A root, a limited three-axis joint, and a bone with a length dof and unbounded limits.
Skeleton sample_skeleton() {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  Skeleton skeleton;
  skeleton.clip = "run";
  skeleton.name = "VICON";
  skeleton.length_unit = 0.45;
  skeleton.angle_unit = AngleUnit::degrees;
  skeleton.root_position = {0.0, 0.0, 0.0};
  skeleton.root_orientation = {0.0, 0.0, 0.0};
  Bone root;
  root.name = "root";
  root.parent = -1;
  root.dofs = {Dof::tx, Dof::ty, Dof::tz, Dof::rx, Dof::ry, Dof::rz};
  Bone femur;
  femur.name = "lfemur";
  femur.parent = 0;
  femur.direction = {0.34, -0.94, 0.0};
  femur.length = 7.5;
  femur.axis = {0.0, 0.0, 20.0};
  femur.axis_order = {'X', 'Y', 'Z'};
  femur.dofs = {Dof::rx, Dof::ry, Dof::rz};
  femur.limits = {{-160.0, 20.0}, {-70.0, 70.0}, {-60.0, 70.0}};
  Bone hand;
  hand.name = "lhand";
  hand.parent = 1;
  hand.direction = {1.0, 0.0, 0.0};
  hand.length = 0.5;
  hand.axis_order = {'Z', 'Y', 'X'};
  hand.dofs = {Dof::rz, Dof::l};
  hand.limits = {{-kInf, kInf}, {0.0, 1.0}};
  skeleton.bones = {root, femur, hand};
  return skeleton;
}

Poses sample_world_tip_poses() {
  Poses poses;
  poses.layout = PoseLayout{PoseKind::world_tips, false, {0, 1}, {3, 3}};
  poses.clip_times = {0.0, 0.5};
  poses.values = {0.0, 17.5,  0.0, 1.5, 10.0, 0.25,   // t = 0
                  0.5, 17.25, 2.0, 2.0, 9.75, 2.25};  // t = 0.5
  return poses;
}

Poses sample_dof_velocity_poses() {
  Poses poses;
  poses.layout = PoseLayout{PoseKind::dof_values, true, {2}, {4}};
  poses.clip_times = {1.0};
  poses.values = {-12.5, 1.0, 0.5, 0.0};  // rz, l, then d/dt rz, d/dt l
  return poses;
}

Pose sample_streamed_pose() {
  Pose pose;
  pose.subscription_id = 1;
  pose.sequence = 42;
  pose.server_time_ns = 1'000'000'000'123;
  pose.clip_time = 0.084;
  pose.dropped_frames = 2;
  pose.layout = PoseLayout{PoseKind::world_transforms, false, {1}, {7}};
  pose.values = {0.0, 0.0, 0.0, 1.0, 1.5, 10.0, 0.25};
  return pose;
}

}  // namespace

std::vector<NamedMessage> sample_messages() {
  std::vector<NamedMessage> samples;
  auto add = [&](std::string name, std::uint32_t request_id, Body body,
                 std::uint16_t version = kProtocolVersion) {
    samples.push_back({std::move(name), Message{request_id, std::move(body)}, version});
  };

  add("hello", 1, Hello{{1}, "mocap-py/0.1"});
  add("hello_two_versions", 1, Hello{{2, 1}, ""});
  add("welcome", 1,
      Welcome{1, kMaxPayloadSize, "mocapd 0.1.0", {"query", "subscribe", "time", "stats"}});
  add("error", 7, Error{ErrorCode::unknown_clip, 0x0020, "no clip named \"jog\""});
  add("list_clips", 2, ListClips{});
  add("clips", 2, sample_clips());
  add("clips_transition_loop", 2, sample_transition_loop_clips());
  // Version 1 has no loop window: the same clips in its layout, the window left out (0, as a
  // version 1 decoder gives it), so the sample round-trips in its version unchanged.
  add("clips_version_1", 2, without_loop_window(sample_clips()), 1);
  add("clips_empty", 2, Clips{});
  add("get_skeleton", 3, GetSkeleton{"run"});
  add("skeleton", 3, sample_skeleton());
  add("query", 4, Query{"run", QueryMode::fit, PoseKind::world_tips, false, {0, 1}, {0.0, 0.5}});
  add("query_all_bones_velocities", 4,
      Query{"run", QueryMode::loop, PoseKind::local_quaternions, true, {}, {10.25}});
  add("poses", 4, sample_world_tip_poses());
  add("poses_dof_velocities", 4, sample_dof_velocity_poses());
  add("subscribe", 5,
      Subscribe{
          "run", QueryMode::loop, PoseKind::world_transforms, false, false, 500.0, 0.0, 1.0, {1}});
  add("subscribe_repeat", 5,
      Subscribe{"kick", QueryMode::fit, PoseKind::dof_values, true, true, 2000.0, 1.5, -0.5, {}});
  add("subscribe_catch_up", 5,
      Subscribe{.clip = "run",
                .mode = QueryMode::raw,
                .kind = PoseKind::world_tips,
                .repeat = true,
                .rate_hz = 1000.0,
                .bones = {},
                .catch_up = true});
  add("subscribed", 5, Subscribed{1, 500.0});
  add("pose", 5, sample_streamed_pose());
  add("unsubscribe", 6, Unsubscribe{1});
  add("unsubscribed", 6, Unsubscribed{1, 500, 3});
  add("time", 8, TimeRequest{5'000'000'000});
  add("time_reply", 8, TimeReply{5'000'000'000, 7'000'100'000, 7'000'150'000});
  add("stats", 9, StatsRequest{});
  add("stats_reply", 9,
      StatsReply{{{"uptime_s", std::uint64_t{3600}},
                  {"clients", std::uint64_t{2}},
                  {"version", std::string("0.1.0")}}});
  add("reload", 10, Reload{"s3cret"});
  add("reloaded", 10, Reloaded{5});
  add("rig_control", 11, RigControl{"s3cret", RigCommand::arm, 0.0});
  add("rig_control_seek", 12, RigControl{"s3cret", RigCommand::seek, 2.5});
  add("rig_status", 11, RigStatus{RigCommand::arm, RigState::armed});
  add("rig_playback", 13, RigPlayback{"s3cret", "run", QueryMode::fit, 0.5, false});
  add("rig_status_select", 13, RigStatus{RigCommand::select, RigState::armed});
  return samples;
}

}  // namespace mocap::protocol
