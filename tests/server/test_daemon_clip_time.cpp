// The real mocapd on the clip-time and pose rules of SPEC.md: loop QUERYs at negative times
// repeat the loop backwards (4.4), a loop stream at negative speed never ends, a raw stream
// started outside the clip plays from the nearer end (5.10), the forward kinematics formula of
// 4.2 with non-XYZ orders, and a loop stream whose clip time overflows ends with UNSUBSCRIBED and
// ERROR `internal` instead of sending it (4.2, 5.10).

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>

#include <glm/gtc/quaternion.hpp>

#include "daemon_harness.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"

namespace mocap::test {
namespace {

using protocol::ErrorCode;
using protocol::PoseKind;
using protocol::QueryMode;

// A copy: the messages are temporaries.
template <typename T>
T body_of(const protocol::Message& message) {
  if (const T* body = std::get_if<T>(&message.body)) return *body;
  throw std::runtime_error("unexpected message type " +
                           std::to_string(static_cast<int>(protocol::message_type(message.body))));
}

struct StreamEnd {
  std::vector<protocol::Pose> poses;
  std::optional<protocol::Message> unsubscribed;
};

// Reads POSE frames until UNSUBSCRIBED or `duration`.
StreamEnd read_stream(Client& client, std::chrono::milliseconds duration) {
  StreamEnd end;
  const auto deadline = std::chrono::steady_clock::now() + duration;
  while (std::chrono::steady_clock::now() < deadline) {
    auto message = client.receive(std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now()));
    if (!message) break;
    if (const auto* pose = std::get_if<protocol::Pose>(&message->body)) {
      end.poses.push_back(*pose);
      continue;
    }
    end.unsubscribed = *message;
    break;
  }
  return end;
}

// SUBSCRIBEs (as request `id`) to the demo clip's root tip at 100 Hz in `mode` from
// `start_time` at `speed`, then reads the stream as read_stream does.
StreamEnd stream_demo_root_tip(Client& client, std::uint32_t id, QueryMode mode, double start_time,
                               double speed, std::chrono::milliseconds duration) {
  protocol::Subscribe request;
  request.clip = "demo";
  request.mode = mode;
  request.kind = PoseKind::world_tips;
  request.bones = {0};
  request.rate_hz = 100.0;
  request.start_time = start_time;
  request.speed = speed;
  client.send(id, request);
  if (!std::holds_alternative<protocol::Subscribed>(client.expect_reply(id).body)) {
    ADD_FAILURE() << "SUBSCRIBE from " << start_time << " at speed " << speed << " refused";
    return {};
  }
  return read_stream(client, duration);
}

class DaemonClipTime : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    daemon_ = std::make_unique<DaemonProcess>(std::vector<std::string>{"--listen", "127.0.0.1:0"});
  }
  static void TearDownTestSuite() { daemon_.reset(); }
  static const std::string& tcp() { return daemon_->endpoints().at(0); }
  static protocol::ClipInfo demo(Client& client) {
    client.send(2, protocol::ListClips{});
    return body_of<protocol::Clips>(client.expect_reply(2)).clips.at(0);
  }
  static std::unique_ptr<DaemonProcess> daemon_;
};
std::unique_ptr<DaemonProcess> DaemonClipTime::daemon_;

TEST_F(DaemonClipTime, LoopQueryAtNegativeTimesRepeatsTheLoopBackwards) {
  Client client(tcp());
  client.handshake();
  const protocol::ClipInfo info = demo(client);
  ASSERT_TRUE(info.loop.has_loop);
  const double period = info.loop.period_s;
  protocol::Query query = demo_query(QueryMode::loop, PoseKind::world_transforms);
  query.times = {0.0, 0.4 * period, -0.6 * period, -2.6 * period, -5.0};
  client.send(3, query);
  const auto& poses = body_of<protocol::Poses>(client.expect_reply(3));
  ASSERT_EQ(poses.clip_times, query.times) << "loop times must not be clamped";
  const std::size_t per_pose = poses.layout.values_per_pose();
  const auto origin = [&](std::size_t time, std::size_t bone) {
    const double* v = &poses.values[time * per_pose + 7 * bone];
    return glm::dvec3(v[4], v[5], v[6]);
  };
  const auto rotation = [&](std::size_t time, std::size_t bone) {
    const double* v = &poses.values[time * per_pose + 7 * bone];
    return glm::dquat(v[3], v[0], v[1], v[2]);
  };
  // -0.6 T is 0.4 T one cycle back: turned back by the yaw about +Y, one stride behind
  // (SPEC 4.4: x(t + T) = p(0) + s + Ry(yaw) (x(t) - p(0))).
  const glm::dvec3 p0 = origin(0, 0);
  const glm::dvec3 stride(info.loop.stride[0], info.loop.stride[1], info.loop.stride[2]);
  const glm::dquat turn = glm::angleAxis(info.loop.yaw_per_cycle_rad, glm::dvec3(0, 1, 0));
  for (std::size_t b = 0; b < poses.layout.bones.size(); ++b) {
    const glm::dvec3 expected = p0 + stride + turn * (origin(2, b) - p0);
    EXPECT_LT(glm::length(origin(1, b) - expected), 1e-6 * std::max(1.0, glm::length(expected)))
        << "bone " << b;
    const glm::dquat turned = turn * rotation(2, b);
    EXPECT_GT(std::abs(glm::dot(rotation(1, b), turned)), 1.0 - 1e-12) << "bone " << b;
  }
  // Two cycles further back the root is two strides behind (the demo loop barely turns).
  EXPECT_NEAR(glm::length(origin(2, 0) - origin(3, 0)), 2.0 * glm::length(stride),
              1e-3 * glm::length(stride));
}

TEST_F(DaemonClipTime, LoopStreamAtNegativeSpeedNeverEnds) {
  Client client(tcp());
  client.handshake();
  const StreamEnd end =
      stream_demo_root_tip(client, 4, QueryMode::loop, 0.05, -2.0, std::chrono::milliseconds(500));
  ASSERT_FALSE(end.unsubscribed) << "the loop stream ended after " << end.poses.size() << " frames";
  ASSERT_GE(end.poses.size(), 10u);
  EXPECT_LT(end.poses.back().clip_time, -0.5);
  for (std::size_t i = 1; i < end.poses.size(); ++i)
    EXPECT_LT(end.poses[i].clip_time, end.poses[i - 1].clip_time);
}

TEST_F(DaemonClipTime, RawStreamStartedOutsideTheClipPlaysFromTheNearerEnd) {
  Client client(tcp());
  client.handshake();
  const double duration = demo(client).duration_s;
  for (const double direction : {1.0, -1.0}) {
    const double start_time = direction > 0 ? -3.0 : duration + 3.0;
    const StreamEnd end = stream_demo_root_tip(client, 5, QueryMode::raw, start_time,
                                               direction * duration / 0.3, std::chrono::seconds(3));
    ASSERT_TRUE(end.unsubscribed) << "the stream did not end";
    EXPECT_EQ(end.unsubscribed->request_id, 5u) << "the SUBSCRIBE's request id (SPEC 5.10)";
    ASSERT_GE(end.poses.size(), 10u) << "start_time " << start_time;
    EXPECT_EQ(end.poses.front().clip_time, direction > 0 ? 0.0 : duration);
    EXPECT_EQ(end.poses.back().clip_time, direction > 0 ? duration : 0.0);
  }
}

// E(a, order): the angles a about X, Y, Z applied in `order`, the first letter first.
glm::dquat euler(const glm::dvec3& degrees, const char* order) {
  glm::dquat q(1, 0, 0, 0);
  for (const char* letter = order; *letter; ++letter) {
    const int axis = *letter - 'X';
    glm::dvec3 unit(0.0);
    unit[axis] = 1.0;
    q = glm::angleAxis(degrees[axis] * std::numbers::pi / 180.0, unit) * q;
  }
  return q;
}

// SPEC 4.2 with orders where the readings differ: `axis` and `root_orientation` are X, Y, Z
// components whatever the order, the root's DOFs act before its orientation.
TEST(DaemonForwardKinematics, AxisAnglesAreComponentsAndRootDofsActBeforeOrientation) {
  motion::AsfSkeleton asf;
  asf.version = "1.10";
  asf.name = "orders";
  asf.root.position = {1.0, 2.0, 3.0};
  asf.root.orientation = {10.0, 20.0, 30.0};
  motion::AsfBone root;
  root.name = "root";
  root.axis_order = {'Z', 'Y', 'X'};
  root.dofs = {motion::Dof::tx, motion::Dof::ty, motion::Dof::tz,
               motion::Dof::rz, motion::Dof::rx, motion::Dof::ry};
  asf.bones.push_back(root);
  motion::AsfBone arm;
  arm.id = 1;
  arm.name = "arm";
  arm.direction = {0.0, 1.0, 0.0};
  arm.length = 2.0;
  arm.axis = {30.0, -40.0, 50.0};
  arm.axis_order = {'Z', 'X', 'Y'};
  arm.dofs = {motion::Dof::rz, motion::Dof::rx};
  arm.parent = 0;
  asf.bones.push_back(arm);
  motion::AmcMotion amc;
  amc.channel_offset = {0, 6};
  amc.channels_per_frame = 8;
  amc.file_bone_order = {0, 1};
  const std::vector<double> frame{0.5, -0.25, 1.0, 15.0, -25.0, 35.0, 40.0, -20.0};
  for (int f = 0; f < 2; ++f) amc.values.insert(amc.values.end(), frame.begin(), frame.end());
  amc.frame_count = 2;
  const std::filesystem::path dir = make_temp_dir();
  std::ofstream(dir / "orders.asf") << motion::write_asf(asf);
  std::ofstream(dir / "orders.amc") << motion::write_amc(amc, asf);
  DaemonProcess daemon(
      {"--listen", "127.0.0.1:0", "--clip",
       "orders=" + (dir / "orders.asf").string() + ":" + (dir / "orders.amc").string()});
  Client client(daemon.endpoints().at(0));
  client.handshake();
  client.send(2, protocol::GetSkeleton{"orders"});
  const auto& skeleton = body_of<protocol::Skeleton>(client.expect_reply(2));
  EXPECT_EQ(skeleton.root_orientation, (std::array<double, 3>{10.0, 20.0, 30.0}));
  EXPECT_EQ(skeleton.bones.at(0).axis_order, (std::array<char, 3>{'Z', 'Y', 'X'}));
  EXPECT_EQ(skeleton.bones.at(1).axis, (std::array<double, 3>{30.0, -40.0, 50.0}));
  protocol::Query query;
  query.clip = "orders";
  query.mode = QueryMode::raw;
  query.kind = PoseKind::world_transforms;
  query.times = {0.0};
  client.send(3, query);
  const auto& transforms = body_of<protocol::Poses>(client.expect_reply(3));
  query.kind = PoseKind::world_tips;
  client.send(4, query);
  const auto& tips = body_of<protocol::Poses>(client.expect_reply(4));

  // The root's DOFs (rx, ry, rz) = (-25, 35, 15) act first, then the orientation, both in ZYX.
  const glm::dquat root_rotation =
      euler({10.0, 20.0, 30.0}, "ZYX") * euler({-25.0, 35.0, 15.0}, "ZYX");
  const glm::dvec3 root_origin(1.5, 1.75, 4.0);
  // The arm: L from (30, -40, 50) in ZXY; its DOFs rz then rx, rz acting first.
  const glm::dquat axis = euler({30.0, -40.0, 50.0}, "ZXY");
  const glm::dquat dofs = euler({-20.0, 0.0, 40.0}, "ZXY");  // Rx(rx) Rz(rz): Z first
  const glm::dquat arm_rotation = root_rotation * axis * dofs * glm::inverse(axis);
  const glm::dvec3 arm_tip = root_origin + arm_rotation * glm::dvec3(0.0, 2.0, 0.0);
  const auto& v = transforms.values;
  const auto same_rotation = [](const double* got, const glm::dquat& want) {
    return std::abs(got[0] * want.x + got[1] * want.y + got[2] * want.z + got[3] * want.w);
  };
  EXPECT_GT(same_rotation(&v[0], root_rotation), 1.0 - 1e-14);
  EXPECT_NEAR(v[4], root_origin.x, 1e-12);
  EXPECT_NEAR(v[5], root_origin.y, 1e-12);
  EXPECT_NEAR(v[6], root_origin.z, 1e-12);
  EXPECT_GT(same_rotation(&v[7], arm_rotation), 1.0 - 1e-14);
  EXPECT_NEAR(tips.values[3], arm_tip.x, 1e-12);
  EXPECT_NEAR(tips.values[4], arm_tip.y, 1e-12);
  EXPECT_NEAR(tips.values[5], arm_tip.z, 1e-12);
  // The other readings put the pose visibly elsewhere, so the checks above tell them apart.
  const glm::dquat orientation_after_dofs =
      euler({-25.0, 35.0, 15.0}, "ZYX") * euler({10.0, 20.0, 30.0}, "ZYX");
  EXPECT_LT(same_rotation(&v[0], orientation_after_dofs), 0.999);
  // Reading `axis` in axis_order order: Z = 30, X = -40, Y = 50.
  const glm::dquat axis_in_order = euler({-40.0, 50.0, 30.0}, "ZXY");
  EXPECT_LT(
      same_rotation(&v[7], root_rotation * axis_in_order * dofs * glm::inverse(axis_in_order)),
      0.999);
  std::filesystem::remove_all(dir);
}

// No clip the server loads overflows in raw or fit mode (every file value is bounded), but the
// loop cannot be evaluated at every time: near 1e308 s its pose is NaN, and a stream's
// start_time + speed x elapsed reaches +inf. The stream ends with UNSUBSCRIBED and ERROR
// internal, both with the SUBSCRIBE's request id, naming the clip; no POSE carries the value.
TEST_F(DaemonClipTime, ALoopStreamBeyondWhatTheLoopCanEvaluateEndsWithInternal) {
  Client client(tcp());
  client.handshake();
  // Speed 1e308: the stream time is +inf 0.8 s after the first frame.
  const StreamEnd end =
      stream_demo_root_tip(client, 6, QueryMode::loop, 1e308, 1e308, std::chrono::seconds(3));
  ASSERT_TRUE(end.unsubscribed) << "no UNSUBSCRIBED";
  EXPECT_EQ(end.unsubscribed->request_id, 6u);
  const auto done = body_of<protocol::Unsubscribed>(*end.unsubscribed);
  EXPECT_EQ(done.frames_sent, end.poses.size());
  const auto stopped = body_of<protocol::Error>(client.expect_reply(6));
  EXPECT_EQ(stopped.code, ErrorCode::internal);
  EXPECT_EQ(stopped.failed_type, static_cast<std::uint16_t>(protocol::MessageType::subscribe));
  EXPECT_NE(stopped.text.find("SUBSCRIBE: subscription 1 stopped: clip \"demo\" (loop mode"),
            std::string::npos)
      << stopped.text;
  // A QUERY there is refused the same way, naming the time.
  protocol::Query query = demo_query(QueryMode::loop, PoseKind::world_tips);
  query.times = {1.0, 1.7e308};
  client.send(7, query);
  const auto refused = body_of<protocol::Error>(client.expect_reply(7));
  EXPECT_EQ(refused.code, ErrorCode::internal);
  EXPECT_NE(refused.text.find("QUERY.times[1]: clip \"demo\" (loop mode, world_tips): the pose at "
                              "clip time 1.7e+308 is not finite"),
            std::string::npos)
      << refused.text;
  client.send(8, protocol::TimeRequest{1});
  EXPECT_TRUE(std::holds_alternative<protocol::TimeReply>(client.expect_reply(8).body));
}

}  // namespace
}  // namespace mocap::test
