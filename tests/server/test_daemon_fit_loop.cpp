// mocapd serving fit and loop modes: answers equal the in-process motion library, the fit stays
// within its tolerance of the raw frames, the loop travels one stride per cycle, and clips
// without a loop refuse loop requests by name.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>

#include "config.hpp"
#include "daemon_harness.hpp"
#include "demo_reference.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/clip_fitter.hpp"
#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/loop_builder.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::test {
namespace {

using protocol::ErrorCode;

constexpr double kFitTolerance = 0.01;  // mocapd's default

// The demo clip and its fit, built here independently.
struct FittedDemo : DemoReference {
  const motion::RawClip& raw = clip;
  motion::FittedClip fitted =
      motion::fit_clip(skeleton, raw, motion::FitSettings{.tolerance = kFitTolerance});

  // The double reference (FittedSampleJob + LocalToWorldJob).
  std::vector<motion::WorldPose> fitted_world(double time) const {
    std::vector<motion::LocalPose> local(skeleton.bone_count());
    EXPECT_TRUE((motion::FittedSampleJob{&fitted, time, local}.Run()));
    return to_world(local);
  }
  // The float-lane evaluator mocapd serves fit-mode world kinds with.
  std::vector<motion::WorldPose> fitted_world_fast(double time) const {
    std::vector<motion::WorldPose> world(skeleton.bone_count());
    EXPECT_TRUE((motion::FittedWorldJob{&fitted, time, world}.Run()));
    return world;
  }
  std::vector<motion::WorldPose> to_world(const std::vector<motion::LocalPose>& local) const {
    std::vector<motion::WorldPose> world(skeleton.bone_count());
    EXPECT_TRUE((motion::LocalToWorldJob{&skeleton, local, world}.Run()));
    return world;
  }
};

protocol::Poses expect_poses(const protocol::Message& reply) {
  EXPECT_TRUE(std::holds_alternative<protocol::Poses>(reply.body))
      << "expected POSES, got type " << static_cast<int>(protocol::message_type(reply.body));
  if (auto* poses = std::get_if<protocol::Poses>(&reply.body)) return *poses;
  return {};
}

protocol::Error expect_error(const protocol::Message& reply) {
  EXPECT_TRUE(std::holds_alternative<protocol::Error>(reply.body))
      << "expected ERROR, got type " << static_cast<int>(protocol::message_type(reply.body));
  if (auto* error = std::get_if<protocol::Error>(&reply.body)) return *error;
  return {};
}

protocol::ClipInfo demo_info(Client& client, std::uint32_t id) {
  client.send(id, protocol::ListClips{});
  const auto reply = client.expect_reply(id);
  EXPECT_TRUE(std::holds_alternative<protocol::Clips>(reply.body));
  if (auto* clips = std::get_if<protocol::Clips>(&reply.body); clips && !clips->clips.empty())
    return clips->clips.front();
  return {};
}

class DaemonFitLoop : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const auto started = std::chrono::steady_clock::now();
    daemon_ = std::make_unique<DaemonProcess>(std::vector<std::string>{"--listen", "127.0.0.1:0"});
    // Startup includes fitting and looping the demo clip.
    std::printf("mocapd startup (demo parse + fit + loop): %.3f s\n",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  }
  static void TearDownTestSuite() { daemon_.reset(); }
  static const std::string& tcp() { return daemon_->endpoints().at(0); }
  static std::unique_ptr<DaemonProcess> daemon_;
};
std::unique_ptr<DaemonProcess> DaemonFitLoop::daemon_;

TEST_F(DaemonFitLoop, FitWorldTransformsEqualInProcessAndStayWithinToleranceOfRaw) {
  const FittedDemo demo;
  Client client(tcp());
  client.handshake();
  protocol::Query query =
      demo_query(protocol::QueryMode::fit, protocol::PoseKind::world_transforms);
  for (std::size_t frame = 0; frame < demo.raw.frame_count(); frame += 7)
    query.times.push_back(demo.raw.frame_time(frame));
  query.times.push_back(0.0123);  // between frames
  client.send(2, query);
  const protocol::Poses poses = expect_poses(client.expect_reply(2));
  const std::size_t bones = demo.skeleton.bone_count();
  ASSERT_EQ(poses.values.size(), query.times.size() * bones * 7);
  double worst_vs_library = 0.0;    // FittedWorldJob, what mocapd runs
  double worst_vs_reference = 0.0;  // the double reference, within the float lanes' 1e-4
  double worst_vs_raw = 0.0;
  const auto seven = [](const motion::WorldPose& pose) {
    return std::array<double, 7>{pose.rotation.x, pose.rotation.y, pose.rotation.z, pose.rotation.w,
                                 pose.origin.x,   pose.origin.y,   pose.origin.z};
  };
  for (std::size_t i = 0; i < query.times.size(); ++i) {
    const auto fast = demo.fitted_world_fast(query.times[i]);
    const auto reference = demo.fitted_world(query.times[i]);
    const auto raw = demo.world_at(query.times[i]);
    for (std::size_t b = 0; b < bones; ++b) {
      const double* v = &poses.values[(i * bones + b) * 7];
      const auto expected = seven(fast[b]);
      const auto exact = seven(reference[b]);
      for (std::size_t k = 0; k < 7; ++k) {
        worst_vs_library = std::max(worst_vs_library, std::abs(v[k] - expected[k]));
        worst_vs_reference = std::max(worst_vs_reference, std::abs(v[k] - exact[k]));
      }
      // Bone origins are parent tips (or the root), which the fit bounds at frame times.
      if (i + 1 < query.times.size())
        worst_vs_raw =
            std::max(worst_vs_raw, glm::length(glm::dvec3(v[4], v[5], v[6]) - raw[b].origin));
    }
  }
  EXPECT_LE(worst_vs_library, 1e-9);
  EXPECT_LE(worst_vs_reference, 1e-4);
  EXPECT_GT(worst_vs_reference, 0.0);  // the float lanes really serve it
  EXPECT_LE(worst_vs_raw, kFitTolerance + 1e-4);
  EXPECT_GT(worst_vs_raw, 0.0);  // a fit, not the raw clip served again

  // With velocities the double reference serves (FittedWorldJob has no derivatives): values
  // equal it exactly, velocities are its analytic rates (test_daemon_velocities.cpp has more).
  query.velocities = true;
  query.times = {0.5};
  client.send(4, query);
  const protocol::Poses with_velocities = expect_poses(client.expect_reply(4));
  ASSERT_EQ(with_velocities.values.size(), bones * 14);
  const auto at = demo.fitted_world(0.5);
  std::vector<motion::LocalPose> local(bones);
  std::vector<motion::LocalPoseRate> local_rates(bones);
  std::vector<motion::WorldPose> world(bones);
  std::vector<motion::WorldPoseRate> world_rates(bones);
  ASSERT_TRUE((motion::FittedSampleJob{&demo.fitted, 0.5, local, local_rates}.Run()));
  ASSERT_TRUE(
      (motion::LocalToWorldJob{&demo.skeleton, local, world, false, local_rates, world_rates}
           .Run()));
  for (std::size_t b = 0; b < bones; ++b) {
    const double* v = &with_velocities.values[b * 14];
    const auto value = seven(at[b]);
    const motion::WorldPoseRate& rate = world_rates[b];
    const std::array<double, 7> expected_rate{rate.rotation.x, rate.rotation.y, rate.rotation.z,
                                              rate.rotation.w, rate.origin.x,   rate.origin.y,
                                              rate.origin.z};
    for (std::size_t k = 0; k < 7; ++k) {
      EXPECT_NEAR(v[k], value[k], 1e-12) << "bone " << b << " value " << k;
      EXPECT_NEAR(v[7 + k], expected_rate[k], 1e-9 * (1.0 + std::abs(expected_rate[k])))
          << "bone " << b << " velocity " << k;
    }
  }
  query.velocities = false;

  // Dof values come from the fitted channels too.
  query.kind = protocol::PoseKind::dof_values;
  query.times = {0.5};
  client.send(3, query);
  const protocol::Poses dofs = expect_poses(client.expect_reply(3));
  std::vector<double> channels(demo.fitted.channel_count());
  ASSERT_TRUE((motion::FittedDofSampleJob{&demo.fitted, 0.5, channels}.Run()));
  ASSERT_EQ(dofs.values.size(), channels.size());
  for (std::size_t c = 0; c < channels.size(); ++c) EXPECT_NEAR(dofs.values[c], channels[c], 1e-9);
}

TEST_F(DaemonFitLoop, ListClipsReportsLoopAndFitError) {
  const FittedDemo demo;
  Client client(tcp());
  client.handshake();
  const protocol::ClipInfo info = demo_info(client, 2);
  ASSERT_TRUE(info.loop.has_loop);
  EXPECT_GT(info.loop.period_s, 0.25);
  EXPECT_LT(info.loop.period_s, demo.raw.duration());
  // A straight run: it travels forward and barely turns.
  const double stride = std::hypot(info.loop.stride[0], info.loop.stride[2]);
  EXPECT_GT(stride, 1.0);
  EXPECT_LT(std::abs(info.loop.yaw_per_cycle_rad), 0.1);
  EXPECT_GT(info.fit_max_error, 0.0);
  EXPECT_GE(info.fit_max_error, info.fit_rms_error);
  EXPECT_GT(info.fit_rms_error, 0.0);
  EXPECT_TRUE(std::isfinite(info.fit_max_error));
}

// RMS distance between the world tips of two poses of a POSES answer (poses a and b).
double tips_rms(const protocol::Poses& poses, std::size_t a, std::size_t b) {
  const std::size_t per_pose = poses.layout.values_per_pose();
  double sum = 0.0;
  for (std::size_t i = 0; i < per_pose; ++i) {
    const double d = poses.values[a * per_pose + i] - poses.values[b * per_pose + i];
    sum += d * d;
  }
  return std::sqrt(sum / static_cast<double>(per_pose / 3));
}

TEST_F(DaemonFitLoop, ListClipsLoopWindowIsWhereCycleZeroComesFrom) {
  Client client(tcp());
  client.handshake();
  const protocol::ClipInfo info = demo_info(client, 2);
  ASSERT_TRUE(info.loop.has_loop);
  const protocol::LoopInfo& loop = info.loop;
  ASSERT_LT(loop.first_frame, loop.last_frame);
  ASSERT_LT(loop.last_frame, info.frame_count);
  // The run closes through a recorded window: its frames are exactly one cycle.
  EXPECT_EQ(loop.transition_s, 0.0);
  EXPECT_NEAR((loop.last_frame - loop.first_frame) / info.fps, loop.period_s, 1e-9);

  // Cycle 0 is the recording from the window's first frame on, in its world frame (SPEC 5.5):
  // mid-cycle, away from the seam's cross-fade, the loop matches the raw frame it came from
  // and not its neighbours four frames either side.
  const double phase = 0.5 * loop.period_s;
  const double source = loop.first_frame / info.fps + phase;
  protocol::Query raw = demo_query(protocol::QueryMode::raw, protocol::PoseKind::world_tips);
  raw.times = {source, source - 4.0 / info.fps, source + 4.0 / info.fps};
  client.send(3, raw);
  protocol::Poses poses = expect_poses(client.expect_reply(3));
  protocol::Query looped = demo_query(protocol::QueryMode::loop, protocol::PoseKind::world_tips);
  looped.times = {phase};
  client.send(4, looped);
  const protocol::Poses loop_pose = expect_poses(client.expect_reply(4));
  ASSERT_EQ(loop_pose.values.size(), poses.layout.values_per_pose());
  poses.values.insert(poses.values.end(), loop_pose.values.begin(), loop_pose.values.end());
  const double right = tips_rms(poses, 3, 0);
  const double early = tips_rms(poses, 3, 1);
  const double late = tips_rms(poses, 3, 2);
  EXPECT_LT(right, 0.2 * std::min(early, late))
      << "loop vs frame " << source * info.fps << ": " << right << ", vs 4 frames earlier " << early
      << ", later " << late;
}

TEST_F(DaemonFitLoop, AVersion1SessionListsClipsWithoutTheLoopWindow) {
  Client newest(tcp());
  newest.handshake();
  const protocol::ClipInfo with_window = demo_info(newest, 2);
  ASSERT_GT(with_window.loop.last_frame, 0u);
  Client old(tcp());
  EXPECT_EQ(old.handshake(1).version, 1);
  const protocol::ClipInfo without = demo_info(old, 2);
  protocol::ClipInfo expected = with_window;
  expected.loop.first_frame = expected.loop.last_frame = 0;
  expected.loop.transition_s = 0.0;
  EXPECT_EQ(without, expected);
}

TEST_F(DaemonFitLoop, LoopRootAdvancesOneStridePerCycle) {
  Client client(tcp());
  client.handshake();
  const protocol::ClipInfo info = demo_info(client, 2);
  ASSERT_TRUE(info.loop.has_loop);
  protocol::Query query =
      demo_query(protocol::QueryMode::loop, protocol::PoseKind::world_transforms);
  query.bones = {0};
  for (int k = 0; k <= 5; ++k) query.times.push_back(k * info.loop.period_s);
  client.send(3, query);
  const protocol::Poses poses = expect_poses(client.expect_reply(3));
  ASSERT_EQ(poses.values.size(), query.times.size() * 7);
  // Clip time is not clamped to the raw duration: cycle 5 lies far beyond it.
  EXPECT_DOUBLE_EQ(poses.clip_times.back(), 5.0 * info.loop.period_s);
  const double stride = std::hypot(info.loop.stride[0], info.loop.stride[2]);
  for (int k = 1; k <= 5; ++k) {
    const double* previous = &poses.values[(k - 1) * 7];
    const double* current = &poses.values[k * 7];
    const double advance = std::hypot(current[4] - previous[4], current[6] - previous[6]);
    EXPECT_NEAR(advance, stride, 1e-6 * stride) << "cycle " << k;
    EXPECT_NEAR(current[5], previous[5], 1e-6) << "root height, cycle " << k;
  }
}

TEST_F(DaemonFitLoop, LoopDofValuesMatchTheLoopSampler) {
  const FittedDemo demo;
  const motion::LoopClip loop =
      motion::build_loop_clip(demo.skeleton, demo.raw, motion::LoopSettings{});
  Client client(tcp());
  client.handshake();
  protocol::Query query = demo_query(protocol::QueryMode::loop, protocol::PoseKind::dof_values);
  query.times = {0.0, 0.37, 9.5};  // 9.5 s: many cycles past the clip's end
  client.send(3, query);
  const protocol::Poses dofs = expect_poses(client.expect_reply(3));
  std::vector<double> channels(demo.skeleton.channel_count());
  ASSERT_EQ(dofs.values.size(), channels.size() * query.times.size());
  for (std::size_t i = 0; i < query.times.size(); ++i) {
    ASSERT_TRUE((motion::LoopDofSampleJob{&loop, query.times[i], channels}.Run()));
    for (std::size_t c = 0; c < channels.size(); ++c)
      EXPECT_NEAR(dofs.values[i * channels.size() + c], channels[c], 1e-6) << i << " " << c;
  }
}

TEST_F(DaemonFitLoop, LoopSubscriptionRunsPastTheClipEnd) {
  Client client(tcp());
  client.handshake();
  protocol::Subscribe request;
  request.clip = "demo";
  request.mode = protocol::QueryMode::loop;
  request.kind = protocol::PoseKind::world_tips;
  request.bones = {0};
  request.rate_hz = 100.0;
  request.start_time = 2.85;  // the raw clip ends at 2.875 s
  client.send(2, request);
  ASSERT_TRUE(std::holds_alternative<protocol::Subscribed>(client.expect_reply(2).body));
  double last_time = 0.0;
  for (int frames = 0; frames < 20;) {
    auto message = client.receive(std::chrono::seconds(3));
    ASSERT_TRUE(message) << "the loop stream stopped";
    ASSERT_TRUE(std::holds_alternative<protocol::Pose>(message->body))
        << "type " << static_cast<int>(protocol::message_type(message->body));
    last_time = std::get<protocol::Pose>(message->body).clip_time;
    ++frames;
  }
  EXPECT_GT(last_time, 2.9);
}

// Clips declared with loop = "off" and with a window too short to loop.
TEST(DaemonNoLoop, LoopRequestsAreRefusedWithTheReason) {
  const std::filesystem::path dir = make_temp_dir();
  const motion::AsfSkeleton asf = motion::make_synthetic_skeleton();
  const motion::AmcMotion run =
      motion::make_synthetic_motion(asf, motion::SynthKind::run, 1.0, 120.0);
  std::ofstream(dir / "synth.asf") << motion::write_asf(asf);
  std::ofstream(dir / "run.amc") << motion::write_amc(run, asf);
  std::ofstream(dir / "mocapd.toml")
      << "[[clip]]\nname = \"still\"\nskeleton = \"synth.asf\"\nmotion = \"run.amc\"\n"
         "loop = \"off\"\nfit_tolerance = 0.02\n"
         "[[clip]]\nname = \"short\"\nskeleton = \"synth.asf\"\nmotion = \"run.amc\"\n"
         "loop = \"0:5\"\n";
  {
    DaemonProcess daemon({"--listen", "127.0.0.1:0", "--config", (dir / "mocapd.toml").string()});
    Client client(daemon.endpoints().at(0));
    client.handshake();
    client.send(2, protocol::ListClips{});
    const auto reply = client.expect_reply(2);
    ASSERT_TRUE(std::holds_alternative<protocol::Clips>(reply.body));
    for (const auto& clip : std::get<protocol::Clips>(reply.body).clips) {
      EXPECT_FALSE(clip.loop.has_loop) << clip.name;
      EXPECT_EQ(clip.loop.period_s, 0.0) << clip.name;
    }
    protocol::Query query;
    query.mode = protocol::QueryMode::loop;
    query.kind = protocol::PoseKind::world_tips;
    query.times = {0.0};
    std::uint32_t id = 3;
    for (const char* name : {"still", "short"}) {
      query.clip = name;
      client.send(id, query);
      const protocol::Error error = expect_error(client.expect_reply(id++));
      EXPECT_EQ(error.code, ErrorCode::unsupported);
      EXPECT_NE(error.text.find("QUERY.mode"), std::string::npos) << error.text;
      EXPECT_NE(error.text.find(name), std::string::npos) << error.text;
    }
    query.clip = "still";
    query.mode = protocol::QueryMode::fit;  // the clip still serves fit
    client.send(id, query);
    EXPECT_EQ(expect_poses(client.expect_reply(id)).values.size(), asf.bones.size() * 3);
  }
  std::filesystem::remove_all(dir);
}

TEST(DaemonFitLoopConfig, LoopAndFitToleranceKeys) {
  const auto config = daemon::parse_config(
      "[[clip]]\nname = \"a\"\nskeleton = \"a.asf\"\nmotion = \"a.amc\"\nloop = \"12:140\"\n"
      "fit_tolerance = 0.05\n"
      "[[clip]]\nname = \"b\"\nskeleton = \"a.asf\"\nmotion = \"a.amc\"\n"
      "[[clip]]\nname = \"c\"\nskeleton = \"a.asf\"\nmotion = \"a.amc\"\nloop = \"auto-any\"\n",
      "test.toml");
  ASSERT_EQ(config.clips.size(), 3u);
  // "auto" looks for the clip's action, "auto-any" takes any window (loop_action.hpp).
  EXPECT_EQ(config.clips[2].loop.kind, motion::LoopChoice::Kind::automatic_any);
  EXPECT_EQ(config.clips[0].loop.kind, motion::LoopChoice::Kind::window);
  EXPECT_EQ(config.clips[0].loop.start_frame, 12u);
  EXPECT_EQ(config.clips[0].loop.end_frame, 140u);
  EXPECT_EQ(config.clips[0].fit_tolerance, 0.05);
  EXPECT_EQ(config.clips[1].loop.kind, motion::LoopChoice::Kind::automatic);
  EXPECT_EQ(config.clips[1].fit_tolerance, 0.01);
  for (const char* bad : {"\"9:3\"", "\"often\"", "\"1:x\"", "3", "\"auto-all\""}) {
    const std::string text =
        std::string("[[clip]]\nname = \"a\"\nskeleton = \"a.asf\"\nmotion = \"a.amc\"\nloop = ") +
        bad + "\n";
    try {
      (void)daemon::parse_config(text, "test.toml");
      ADD_FAILURE() << "accepted loop = " << bad;
    } catch (const daemon::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("test.toml:5"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("clip[0].loop"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(
      (void)daemon::parse_config(
          "[[clip]]\nname = \"a\"\nskeleton = \"a.asf\"\nmotion = \"a.amc\"\nfit_tolerance = 0\n",
          "test.toml"),
      daemon::ConfigError);
}

}  // namespace
}  // namespace mocap::test
