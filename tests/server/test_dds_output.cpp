// The [[dds]] publisher read back with Cyclone's own reader in this process (a sanity check of
// the numbers; the cross-vendor check is tests/dds/'s Fast DDS subscriber): the ROS 2 type
// names, the JointState's names (the URDF's), positions and velocities in radians and metres,
// the TF tree whose composition is the FK's world frames, both to the bit what QUERY answers at
// that clip time, stamps 1/rate apart on the wall clock, and the matched subscribers STATS
// reports.

#include <gtest/gtest.h>

#if MOCAP_HAVE_DDS

#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <dds/dds.h>
#include <glm/gtc/quaternion.hpp>

#include "clip_store.hpp"
#include "dds_publisher.hpp"
#include "mocap/motion/angles.hpp"
#include "mocap/motion/joint_names.hpp"
#include "pose_service.hpp"
#include "sensor_msgs.h"
#include "tf2_msgs.h"
#include "timed_output.hpp"

namespace mocap::daemon {
namespace {

constexpr double kMetresPerUnit(double units_length) { return 0.0254 / units_length; }

struct Reader {
  dds_entity_t participant = 0, joint_states = 0, tf = 0;
  explicit Reader(std::uint32_t domain) {
    participant = dds_create_participant(domain, nullptr, nullptr);
    dds_qos_t* qos = dds_create_qos();
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 100);
    const dds_entity_t js_topic = dds_create_topic(
        participant, &sensor_msgs_msg_dds__JointState__desc, "rt/joint_states", qos, nullptr);
    const dds_entity_t tf_topic =
        dds_create_topic(participant, &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf", qos, nullptr);
    joint_states = dds_create_reader(participant, js_topic, qos, nullptr);
    tf = dds_create_reader(participant, tf_topic, qos, nullptr);
    dds_delete_qos(qos);
  }
  ~Reader() { dds_delete(participant); }
};

// Takes up to `wanted` samples of `reader`, waiting at most 10 s; calls `use` on each.
template <typename Sample, typename Use>
void take(dds_entity_t reader, std::size_t wanted, Use use) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  std::size_t got = 0;
  while (got < wanted && std::chrono::steady_clock::now() < give_up) {
    void* samples[1] = {nullptr};
    dds_sample_info_t info[1];
    const dds_return_t n = dds_take(reader, samples, info, 1, 1);
    if (n <= 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    if (info[0].valid_data) {
      use(*static_cast<const Sample*>(samples[0]));
      ++got;
    }
    dds_return_loan(reader, samples, n);
  }
  EXPECT_EQ(got, wanted) << "samples received in 10 s";
}

double stamp_seconds(const builtin_interfaces_msg_dds__Time_& t) {
  return static_cast<double>(t.sec) + 1e-9 * static_cast<double>(t.nanosec);
}

// Raw and fit mode (loop mode runs on without end: it has no last pose to hold).
class DdsOutputInMode : public ::testing::TestWithParam<const char*> {};

TEST_P(DdsOutputInMode, CycloneReaderGetsTheUrdfJointsAndTheFkFrames) {
  EXPECT_STREQ(sensor_msgs_msg_dds__JointState__desc.m_typename,
               "sensor_msgs::msg::dds_::JointState_");
  EXPECT_STREQ(tf2_msgs_msg_dds__TFMessage__desc.m_typename, "tf2_msgs::msg::dds_::TFMessage_");

  const auto clip = make_demo_clip();
  ClipStore store(std::make_shared<const ClipSet>(std::vector{clip}));
  // Holding the last pose: every sample is the pose at the clip's end.
  DdsSettings settings;
  settings.rate_hz = 50.0;
  settings.repeat = false;
  settings.start_time = clip->raw.duration();
  settings.domain_id = 100 + static_cast<std::uint32_t>(::getpid() % 100);
  settings.world_frame = "map";
  settings.mode = GetParam();
  const protocol::QueryMode mode = output_mode(settings.mode);
  ServerStats stats;
  Reader reader(settings.domain_id);
  DdsPublishers publishers({settings}, store, stats);
  publishers.start();
  ASSERT_EQ(stats.dds[0].running, 1u);

  // The expected numbers, from the same samplers QUERY uses.
  const double time = clip->raw.duration();
  protocol::PoseLayout layout;
  ASSERT_FALSE(make_layout(*clip, protocol::PoseKind::dof_values, true, {}, "test", layout));
  LayoutSampler dofs(clip, layout, mode);
  std::vector<double> dof_values(dofs.values_per_pose());
  dofs.sample(time, dof_values);
  std::vector<std::size_t> first(clip->skeleton.bone_count());
  for (std::size_t slot = 0, at = 0; slot < layout.bones.size(); ++slot) {
    first[layout.bones[slot]] = at;
    at += layout.values_per_bone[slot];
  }
  const double metres = kMetresPerUnit(clip->asf.units.length);
  const std::vector<motion::RosJoint> joints = motion::ros_joints(clip->asf);
  ASSERT_FALSE(joints.empty());

  std::vector<double> stamps;
  take<sensor_msgs_msg_dds__JointState_>(reader.joint_states, 5, [&](const auto& js) {
    stamps.push_back(stamp_seconds(js.header.stamp));
    EXPECT_STREQ(js.header.frame_id, "");
    ASSERT_EQ(js.name._length, joints.size());
    ASSERT_EQ(js.position._length, joints.size());
    ASSERT_EQ(js.velocity._length, joints.size());
    EXPECT_EQ(js.effort._length, 0u);
    for (std::size_t j = 0; j < joints.size(); ++j) {
      EXPECT_EQ(js.name._buffer[j], joints[j].name);
      const std::size_t channels = clip->skeleton.bone(joints[j].bone).channel_count;
      const std::size_t value = first[joints[j].bone] + joints[j].dof_index;
      const double scale = motion::is_angle(joints[j].dof)
                               ? motion::to_radians(1.0, clip->raw.angle_unit())
                               : metres;
      // To the bit: the publisher converts QUERY's own numbers, nothing else.
      EXPECT_EQ(js.position._buffer[j], dof_values[value] * scale) << joints[j].name;
      EXPECT_EQ(js.velocity._buffer[j], dof_values[value + channels] * scale) << joints[j].name;
    }
  });
  ASSERT_GE(stamps.size(), 2u);
  const double now =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  EXPECT_NEAR(stamps.back(), now, 2.0) << "stamps are wall-clock (Unix epoch) times";
  for (std::size_t i = 1; i < stamps.size(); ++i)
    EXPECT_NEAR(stamps[i] - stamps[i - 1], 1.0 / settings.rate_hz, 1e-6);

  // TF: compose each bone's transform with its parent's; the result is the FK's world frame.
  protocol::PoseLayout world_layout;
  ASSERT_FALSE(
      make_layout(*clip, protocol::PoseKind::world_transforms, true, {}, "test", world_layout));
  LayoutSampler world(clip, world_layout, mode);
  std::vector<double> world_values(world.values_per_pose());
  world.sample(time, world_values);
  const std::vector<std::string> frames = motion::ros_bone_names(clip->asf);
  take<tf2_msgs_msg_dds__TFMessage_>(reader.tf, 2, [&](const auto& message) {
    ASSERT_EQ(message.transforms._length, clip->skeleton.bone_count());
    std::map<std::string, std::pair<glm::dquat, glm::dvec3>> in_world;
    in_world["map"] = {glm::dquat(1, 0, 0, 0), glm::dvec3(0)};
    for (std::uint32_t k = 0; k < message.transforms._length; ++k) {
      const auto& t = message.transforms._buffer[k];
      EXPECT_EQ(t.child_frame_id, frames[k]);
      const int parent = clip->skeleton.bone(k).parent;
      EXPECT_EQ(t.header.frame_id, parent < 0 ? std::string("map") : frames[parent]);
      // Parents come before children in the demo skeleton's bone order.
      ASSERT_TRUE(in_world.contains(t.header.frame_id)) << t.header.frame_id;
      const auto& [pq, po] = in_world[t.header.frame_id];
      const glm::dquat q(t.transform.rotation.w, t.transform.rotation.x, t.transform.rotation.y,
                         t.transform.rotation.z);
      EXPECT_NEAR(glm::length(q), 1.0, 1e-12);
      const glm::dvec3 v(t.transform.translation.x, t.transform.translation.y,
                         t.transform.translation.z);
      in_world[t.child_frame_id] = {pq * q, po + pq * v};
      const double* expected = world_values.data() + 14 * k;
      const glm::dquat eq(expected[3], expected[0], expected[1], expected[2]);
      const glm::dvec3 eo = glm::dvec3(expected[4], expected[5], expected[6]) * metres;
      const auto& [wq, wo] = in_world[t.child_frame_id];
      EXPECT_NEAR(std::abs(glm::dot(wq, eq)), 1.0, 1e-12) << frames[k];
      EXPECT_NEAR(glm::length(wo - eo), 0.0, 1e-9) << frames[k];
      // To the bit: relative to the parent's frame of QUERY's world_transforms (with rates, the
      // double-precision evaluation), as tf wants it.
      glm::dquat local_rotation = eq;
      glm::dvec3 local_origin(expected[4], expected[5], expected[6]);
      if (parent >= 0) {
        const double* p = world_values.data() + 14 * static_cast<std::size_t>(parent);
        const glm::dquat to_parent = glm::conjugate(glm::dquat(p[3], p[0], p[1], p[2]));
        local_origin = to_parent * (local_origin - glm::dvec3(p[4], p[5], p[6]));
        local_rotation = to_parent * local_rotation;
      }
      local_rotation = glm::normalize(local_rotation);
      EXPECT_EQ(q, local_rotation) << frames[k];
      EXPECT_EQ(v, local_origin * metres) << frames[k];
    }
  });
  EXPECT_EQ(stamps.empty(), false);

  // STATS: the reader is matched on both topics once the once-a-second update has run.
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while ((stats.dds[0].joint_states_matched == 0 || stats.dds[0].tf_matched == 0) &&
         std::chrono::steady_clock::now() < give_up)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(stats.dds[0].joint_states_matched, 1u);
  EXPECT_EQ(stats.dds[0].tf_matched, 1u);
  EXPECT_GT(stats.dds[0].joint_states_written, 0u);
  publishers.stop();
  EXPECT_EQ(stats.dds[0].running, 0u);
}

INSTANTIATE_TEST_SUITE_P(Modes, DdsOutputInMode, ::testing::Values("raw", "fit"));

// DDS failing at run time (here: a Cyclone configuration naming an interface this host lacks,
// so no participant can be made) leaves the publication off, reported in STATS, and throws
// nothing: the server goes on serving.
TEST(DdsOutput, ParticipantFailureLeavesThePublicationOff) {
  ASSERT_EQ(::setenv("CYCLONEDDS_URI",
                     "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface "
                     "name=\"mocap-no-such-if\"/></Interfaces></General></Domain></CycloneDDS>",
                     1),
            0);
  ClipStore store(std::make_shared<const ClipSet>(std::vector{make_demo_clip()}));
  DdsSettings settings;
  settings.domain_id = 100 + static_cast<std::uint32_t>(::getpid() % 100);
  ServerStats stats;
  DdsPublishers publishers({settings}, store, stats);
  EXPECT_NO_THROW(publishers.start());
  ::unsetenv("CYCLONEDDS_URI");
  EXPECT_EQ(stats.dds_publications, 1u);
  EXPECT_EQ(stats.dds[0].running, 0u);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(stats.dds[0].joint_states_written, 0u);
  publishers.stop();
}

}  // namespace
}  // namespace mocap::daemon

#endif  // MOCAP_HAVE_DDS
