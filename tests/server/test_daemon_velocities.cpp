// mocapd's velocities (SPEC 4.2) are exact time derivatives: in raw mode the slope of the
// segment between two frames (at a frame time, the segment that starts there), in fit and loop
// mode the splines' derivative, through forward kinematics by the chain rule. And in raw mode
// every kind at a time describes one pose: the world kinds are the forward kinematics of the
// dof_values the server sends for that time.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "daemon_harness.hpp"
#include "demo_reference.hpp"
#include "mocap/motion/clip_fitter.hpp"
#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/loop_builder.hpp"
#include "mocap/motion/pose.hpp"

namespace mocap::test {
namespace {

protocol::Poses expect_poses(const protocol::Message& reply) {
  EXPECT_TRUE(std::holds_alternative<protocol::Poses>(reply.body))
      << "expected POSES, got type " << static_cast<int>(protocol::message_type(reply.body));
  if (auto* poses = std::get_if<protocol::Poses>(&reply.body)) return *poses;
  return {};
}

// The in-process evaluation of one pose with its rates, in the SPEC's per-kind layout.
struct Reference {
  const motion::Skeleton& skeleton;
  std::vector<motion::LocalPose> local;
  std::vector<motion::LocalPoseRate> local_rates;
  std::vector<motion::WorldPose> world;
  std::vector<motion::WorldPoseRate> world_rates;

  explicit Reference(const motion::Skeleton& s)
      : skeleton(s),
        local(s.bone_count()),
        local_rates(s.bone_count()),
        world(s.bone_count()),
        world_rates(s.bone_count()) {}

  void to_world() {
    ASSERT_TRUE(
        (motion::LocalToWorldJob{&skeleton, local, world, true, local_rates, world_rates}.Run()));
  }
  // [values, rates] of bone b for `kind` (not dof_values).
  std::vector<double> block(protocol::PoseKind kind, std::size_t b) const {
    const auto q = [](const glm::dquat& r) { return std::vector<double>{r.x, r.y, r.z, r.w}; };
    const auto v = [](const glm::dvec3& p) { return std::vector<double>{p.x, p.y, p.z}; };
    std::vector<double> out;
    const auto add = [&](const std::vector<double>& part) {
      out.insert(out.end(), part.begin(), part.end());
    };
    switch (kind) {
      case protocol::PoseKind::local_quaternions:
        add(q(local[b].rotation));
        add(q(local_rates[b].rotation));
        break;
      case protocol::PoseKind::world_transforms:
        add(q(world[b].rotation));
        add(v(world[b].origin));
        add(q(world_rates[b].rotation));
        add(v(world_rates[b].origin));
        break;
      default:
        add(v(world[b].tip));
        add(v(world_rates[b].tip));
        break;
    }
    return out;
  }
};

class DaemonVelocities : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    daemon_ = std::make_unique<DaemonProcess>(std::vector<std::string>{"--listen", "127.0.0.1:0"});
  }
  static void TearDownTestSuite() { daemon_.reset(); }
  static const std::string& tcp() { return daemon_->endpoints().at(0); }

  static protocol::Poses query(Client& client, protocol::QueryMode mode, protocol::PoseKind kind,
                               std::vector<double> times, bool velocities) {
    protocol::Query request = demo_query(mode, kind);
    request.velocities = velocities;
    request.times = std::move(times);
    client.send(++next_id_, request);
    return expect_poses(client.expect_reply(next_id_));
  }

  // Every served value of `poses` (all bones, ASF order) against the reference at each
  // clip_time, to `tolerance` relative to max(1, |value|).
  template <typename Sample>
  static double worst_difference(const protocol::Poses& poses, const motion::Skeleton& skeleton,
                                 Sample&& sample) {
    double worst = 0.0;
    const std::size_t per_pose = poses.layout.values_per_pose();
    for (std::size_t i = 0; i < poses.clip_times.size(); ++i) {
      Reference reference(skeleton);
      sample(poses.clip_times[i], reference);
      std::size_t offset = i * per_pose;
      for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
        const std::vector<double> want = reference.block(poses.layout.kind, b);
        EXPECT_EQ(want.size(), poses.layout.values_per_bone[b]);
        for (std::size_t k = 0; k < want.size(); ++k)
          worst = std::max(worst, std::abs(poses.values[offset + k] - want[k]) /
                                      std::max(1.0, std::abs(want[k])));
        offset += want.size();
      }
    }
    return worst;
  }

  static std::unique_ptr<DaemonProcess> daemon_;
  static std::uint32_t next_id_;
};
std::unique_ptr<DaemonProcess> DaemonVelocities::daemon_;
std::uint32_t DaemonVelocities::next_id_ = 1;

TEST_F(DaemonVelocities, RawDofVelocitiesAreTheSlopeOfTheSegmentStartingThere) {
  const DemoReference demo;
  const motion::RawClip& clip = demo.clip;
  Client client(tcp());
  client.handshake();
  const std::size_t last = clip.frame_count() - 1;
  // On frames 0, 120 and the last, and between frames 120 and 121.
  const std::vector<double> times{0.0, clip.frame_time(120), 120.3 / clip.fps(),
                                  clip.frame_time(last)};
  const std::vector<std::size_t> segments{0, 120, 120, last - 1};
  const protocol::Poses poses =
      query(client, protocol::QueryMode::raw, protocol::PoseKind::dof_values, times, true);
  const std::size_t n = clip.channel_count();
  ASSERT_EQ(poses.values.size(), times.size() * 2 * n);
  for (std::size_t i = 0; i < times.size(); ++i) {
    const std::span<const double> deltas = clip.segment_deltas(segments[i]);
    std::size_t offset = i * 2 * n;
    for (std::size_t b = 0; b < demo.skeleton.bone_count(); ++b) {
      const motion::BoneConstants& bone = demo.skeleton.bone(b);
      for (std::size_t k = 0; k < bone.channel_count; ++k)
        EXPECT_NEAR(poses.values[offset + bone.channel_count + k],
                    deltas[bone.channel_offset + k] * clip.fps(), 1e-9)
            << "t " << times[i] << " bone " << demo.skeleton.bone_name(b) << " dof " << k;
      offset += 2 * bone.channel_count;
    }
  }
}

TEST_F(DaemonVelocities, RawPoseVelocitiesAreTheAnalyticSlope) {
  const DemoReference demo;
  Client client(tcp());
  client.handshake();
  const std::vector<double> times{0.0, demo.clip.frame_time(120), 120.3 / demo.clip.fps(), 1.777,
                                  demo.clip.duration()};
  const auto raw = [&](double t, Reference& reference) {
    ASSERT_TRUE(
        (motion::RawSampleJob{&demo.clip, t, reference.local, reference.local_rates}.Run()));
    reference.to_world();
  };
  for (const protocol::PoseKind kind :
       {protocol::PoseKind::local_quaternions, protocol::PoseKind::world_transforms,
        protocol::PoseKind::world_tips}) {
    const protocol::Poses poses = query(client, protocol::QueryMode::raw, kind, times, true);
    EXPECT_LE(worst_difference(poses, demo.skeleton, raw), 1e-9) << protocol::pose_kind_name(kind);
  }
}

TEST_F(DaemonVelocities, FitAndLoopVelocitiesAreTheSplineDerivative) {
  const DemoReference demo;
  const motion::FittedClip fitted =
      motion::fit_clip(demo.skeleton, demo.clip, motion::FitSettings{.tolerance = 0.01});
  const motion::LoopClip loop =
      motion::build_loop_clip(demo.skeleton, demo.clip, motion::LoopSettings{});
  Client client(tcp());
  client.handshake();
  const auto fit = [&](double t, Reference& reference) {
    ASSERT_TRUE(
        (motion::FittedSampleJob{&fitted, t, reference.local, reference.local_rates}.Run()));
    reference.to_world();
  };
  const auto looped = [&](double t, Reference& reference) {
    ASSERT_TRUE((motion::LoopSampleJob{&loop, t, reference.local, reference.local_rates}.Run()));
    reference.to_world();
  };
  for (const protocol::PoseKind kind :
       {protocol::PoseKind::local_quaternions, protocol::PoseKind::world_transforms,
        protocol::PoseKind::world_tips}) {
    const protocol::Poses fit_poses =
        query(client, protocol::QueryMode::fit, kind, {0.0, 0.5, 1.2345, 2.8}, true);
    EXPECT_LE(worst_difference(fit_poses, demo.skeleton, fit), 1e-9)
        << "fit " << protocol::pose_kind_name(kind);
    const protocol::Poses loop_poses =
        query(client, protocol::QueryMode::loop, kind, {0.0, 0.37, 9.5}, true);
    EXPECT_LE(worst_difference(loop_poses, demo.skeleton, looped), 1e-9)
        << "loop " << protocol::pose_kind_name(kind);
  }
  // dof_values: the splines' own derivatives (loop: the root's Euler angle rates).
  const protocol::Poses dofs =
      query(client, protocol::QueryMode::loop, protocol::PoseKind::dof_values, {0.37, 9.5}, true);
  const std::size_t n = demo.skeleton.channel_count();
  std::vector<double> values(n), rates(n);
  for (std::size_t i = 0; i < dofs.clip_times.size(); ++i) {
    ASSERT_TRUE((motion::LoopDofSampleJob{&loop, dofs.clip_times[i], values, rates}.Run()));
    std::size_t offset = i * 2 * n;
    for (std::size_t b = 0; b < demo.skeleton.bone_count(); ++b) {
      const motion::BoneConstants& bone = demo.skeleton.bone(b);
      for (std::size_t k = 0; k < bone.channel_count; ++k)
        EXPECT_NEAR(dofs.values[offset + bone.channel_count + k], rates[bone.channel_offset + k],
                    1e-9 * (1.0 + std::abs(rates[bone.channel_offset + k])))
            << "loop t " << dofs.clip_times[i] << " channel " << bone.channel_offset + k;
      offset += 2 * bone.channel_count;
    }
  }
}

// FK of the served dof_values (and their velocities, by the chain rule) is the served local,
// world and tip kinds, at random times between frames.
TEST_F(DaemonVelocities, RawKindsAtATimeDescribeOnePose) {
  const DemoReference demo;
  Client client(tcp());
  client.handshake();
  std::mt19937 random(17);
  std::uniform_real_distribution<double> time(0.0, demo.clip.duration());
  std::vector<double> times(64);
  for (double& t : times) t = time(random);
  const protocol::Poses dofs =
      query(client, protocol::QueryMode::raw, protocol::PoseKind::dof_values, times, true);
  const std::size_t n = demo.skeleton.channel_count();
  ASSERT_EQ(dofs.values.size(), times.size() * 2 * n);
  const auto from_dofs = [&](double t, Reference& reference) {
    std::size_t i = 0;
    while (dofs.clip_times[i] != t) ++i;
    std::vector<double> values(n), rates(n);
    std::size_t offset = i * 2 * n;
    for (std::size_t b = 0; b < demo.skeleton.bone_count(); ++b) {
      const motion::BoneConstants& bone = demo.skeleton.bone(b);
      for (std::size_t k = 0; k < bone.channel_count; ++k) {
        values[bone.channel_offset + k] = dofs.values[offset + k];
        rates[bone.channel_offset + k] = dofs.values[offset + bone.channel_count + k];
      }
      offset += 2 * bone.channel_count;
    }
    ASSERT_TRUE((motion::DofsToLocalJob{&demo.skeleton, values, demo.clip.angle_unit(),
                                        reference.local, rates, reference.local_rates}
                     .Run()));
    reference.to_world();
  };
  for (const protocol::PoseKind kind :
       {protocol::PoseKind::local_quaternions, protocol::PoseKind::world_transforms,
        protocol::PoseKind::world_tips}) {
    const protocol::Poses poses = query(client, protocol::QueryMode::raw, kind, times, true);
    // Quaternions may differ in sign (q and -q are one rotation): compare each block up to it.
    double worst = 0.0;
    const std::size_t per_pose = poses.layout.values_per_pose();
    for (std::size_t i = 0; i < times.size(); ++i) {
      Reference reference(demo.skeleton);
      from_dofs(poses.clip_times[i], reference);
      std::size_t offset = i * per_pose;
      for (std::size_t b = 0; b < demo.skeleton.bone_count(); ++b) {
        const std::vector<double> want = reference.block(kind, b);
        const bool quaternion = kind != protocol::PoseKind::world_tips;
        double sign = 1.0;
        if (quaternion) {
          double dot = 0.0;
          for (std::size_t k = 0; k < 4; ++k) dot += poses.values[offset + k] * want[k];
          sign = dot < 0.0 ? -1.0 : 1.0;
        }
        const std::size_t half = want.size() / 2;
        for (std::size_t k = 0; k < want.size(); ++k) {
          const bool flips = quaternion && (k < 4 || (k >= half && k < half + 4));
          const double expected = flips ? sign * want[k] : want[k];
          worst = std::max(worst, std::abs(poses.values[offset + k] - expected) /
                                      std::max(1.0, std::abs(expected)));
        }
        offset += want.size();
      }
    }
    EXPECT_LE(worst, 1e-11) << protocol::pose_kind_name(kind);
  }
}

}  // namespace
}  // namespace mocap::test
