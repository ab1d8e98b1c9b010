// Camera math without a display: the critically damped spring, the tracking camera and the
// orbit camera's upright, roll-free view.

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <glm/gtc/quaternion.hpp>

#include "camera_view.hpp"
#include "damped_spring.hpp"
#include "orbit_camera.hpp"
#include "tracking_camera.hpp"

namespace mocap::viewer {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(DampedSpring, ConvergesMonotonicallyWithoutOvershoot) {
  const double omega = spring_frequency_for_half_life(0.1);
  SpringState state{10.0, 0.0};
  double previous = state.value;
  for (int frame = 0; frame < 240; ++frame) {
    state = step_critically_damped(state, 0.0, omega, 1.0 / 60.0);
    EXPECT_GE(state.value, 0.0) << "overshot at frame " << frame;
    EXPECT_LE(state.value, previous) << "moved away at frame " << frame;
    previous = state.value;
  }
  EXPECT_NEAR(state.value, 0.0, 1e-6);
  EXPECT_NEAR(state.velocity, 0.0, 1e-5);
}

TEST(DampedSpring, HalfLifeHalvesTheDistanceFromRest) {
  const double omega = spring_frequency_for_half_life(0.25);
  const SpringState after = step_critically_damped({4.0, 0.0}, 0.0, omega, 0.25);
  EXPECT_NEAR(after.value, 2.0, 1e-9);
}

TEST(DampedSpring, ResultIsIndependentOfTheStepSize) {
  const double omega = spring_frequency_for_half_life(0.2);
  const SpringState start{3.0, -1.5};
  const SpringState one_step = step_critically_damped(start, 1.0, omega, 0.5);
  SpringState many = start;
  for (int i = 0; i < 50; ++i) many = step_critically_damped(many, 1.0, omega, 0.01);
  EXPECT_NEAR(one_step.value, many.value, 1e-9);
  EXPECT_NEAR(one_step.velocity, many.velocity, 1e-9);
}

TEST(DampedSpring, NonPositiveStepLeavesStateUnchanged) {
  const SpringState start{1.0, 2.0};
  const SpringState same = step_critically_damped(start, 5.0, 10.0, 0.0);
  EXPECT_EQ(same.value, 1.0);
  EXPECT_EQ(same.velocity, 2.0);
  EXPECT_EQ(step_critically_damped(start, 5.0, 10.0, -0.1).value, 1.0);
}

TEST(DampedSpring, WrapAngleStaysInHalfOpenRange) {
  EXPECT_NEAR(wrap_angle(3.0 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(-kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(0.5), 0.5, 1e-12);
  EXPECT_NEAR(wrap_angle(-2.0 * kPi - 0.25), -0.25, 1e-12);
}

// Right vector of a view matrix (first row of its rotation) and its up vector (second row).
glm::dvec3 view_right(const glm::dmat4& view) { return {view[0][0], view[1][0], view[2][0]}; }
glm::dvec3 view_up(const glm::dmat4& view) { return {view[0][1], view[1][1], view[2][1]}; }

void expect_upright(const CameraPose& pose) {
  const glm::dmat4 view = view_matrix(pose);
  EXPECT_NEAR(view_right(view).y, 0.0, 1e-9) << "camera rolled: right vector not horizontal";
  EXPECT_GT(glm::dot(view_up(view), kWorldUp), 0.0) << "camera upside down";
}

TEST(TrackingCamera, HeadingOfRotationAboutUp) {
  const glm::dquat yaw = glm::angleAxis(0.7, kWorldUp);
  EXPECT_NEAR(heading_of(yaw, 0.0), 0.7, 1e-12);
  // A pitched forward axis still has the heading of its horizontal part.
  const glm::dquat pitched = yaw * glm::angleAxis(0.4, glm::dvec3(1.0, 0.0, 0.0));
  EXPECT_NEAR(heading_of(pitched, 0.0), 0.7, 1e-12);
  const glm::dquat straight_up = glm::angleAxis(-kPi / 2.0, glm::dvec3(1.0, 0.0, 0.0));
  EXPECT_EQ(heading_of(straight_up, 1.25), 1.25);
}

TEST(TrackingCamera, FollowsAConstantVelocityRootWithBoundedLag) {
  TrackingSettings settings;
  settings.distance = 4.0;
  settings.position_half_life_s = 0.08;
  TrackingCamera camera(settings);
  const double speed = 3.0;  // units per second along +x, heading +x
  const double dt = 1.0 / 60.0;
  for (int frame = 0; frame <= 600; ++frame) {
    const double t = frame * dt;
    camera.update({speed * t, 0.9, 0.0}, kPi / 2.0, dt);
    expect_upright(camera.pose());
  }
  // Steady-state lag of a critically damped follower of a ramp is 2 v / omega; each step aims
  // at the end-of-step position, which is on average half a step ahead of the ramp.
  const double omega = spring_frequency_for_half_life(settings.position_half_life_s);
  const double lag = speed * 10.0 - camera.smoothed_ground_position().x;
  EXPECT_NEAR(lag, 2.0 * speed / omega - speed * dt / 2.0, 1e-3);
  EXPECT_NEAR(camera.smoothed_ground_position().y, 0.0, 1e-12);
}

TEST(TrackingCamera, SettlesOnAStoppedRootWithoutOvershoot) {
  TrackingCamera camera;
  camera.snap({0.0, 1.0, 0.0}, 0.0);
  const glm::dvec3 stop{5.0, 1.0, -2.0};
  double previous_distance = 1e9;
  for (int frame = 0; frame < 300; ++frame) {
    camera.update(stop, 0.0, 1.0 / 60.0);
    const glm::dvec2 ground = camera.smoothed_ground_position();
    EXPECT_LE(ground.x, stop.x + 1e-12) << "overshot in x at frame " << frame;
    EXPECT_GE(ground.y, stop.z - 1e-12) << "overshot in z at frame " << frame;
    const double distance = glm::length(ground - glm::dvec2(stop.x, stop.z));
    EXPECT_LE(distance, previous_distance + 1e-12);
    previous_distance = distance;
  }
  EXPECT_LT(previous_distance, 1e-6);
}

TEST(TrackingCamera, HeadingTurnsTheShortWayAcrossPi) {
  TrackingCamera camera;
  camera.snap({0.0, 1.0, 0.0}, kPi - 0.1);
  for (int frame = 0; frame < 300; ++frame) {
    camera.update({0.0, 1.0, 0.0}, -kPi + 0.1, 1.0 / 60.0);
    const double heading = camera.smoothed_heading();
    EXPECT_GE(heading, kPi - 0.1 - 1e-12) << "turned the long way at frame " << frame;
    EXPECT_LE(heading, kPi + 0.1 + 1e-9) << "overshot at frame " << frame;
    expect_upright(camera.pose());
  }
  EXPECT_NEAR(wrap_angle(camera.smoothed_heading()), wrap_angle(-kPi + 0.1), 1e-6);
}

TEST(TrackingCamera, NeverRollsWhileTheRootSpins) {
  TrackingCamera camera;
  for (int frame = 0; frame < 1000; ++frame) {
    const double t = frame / 60.0;
    camera.update({std::cos(t) * 5.0, 1.0 + 0.2 * std::sin(7.0 * t), std::sin(t) * 5.0}, 3.0 * t,
                  1.0 / 60.0);
    expect_upright(camera.pose());
  }
}

TEST(TrackingCamera, LooksAtTheTargetFromTheConfiguredOffset) {
  TrackingSettings settings;
  settings.distance = 4.0;
  settings.eye_height = 1.0;
  settings.target_height = 0.9;
  settings.azimuth_offset_rad = kPi / 2.0;
  TrackingCamera camera(settings);
  camera.snap({2.0, 0.3, -1.0}, 0.0);  // heading +z, so the eye sits on +x
  const CameraPose pose = camera.pose();
  EXPECT_NEAR(pose.target.x, 2.0, 1e-12);
  EXPECT_NEAR(pose.target.y, 0.9, 1e-12);
  EXPECT_NEAR(pose.target.z, -1.0, 1e-12);
  EXPECT_NEAR(pose.eye.x, 6.0, 1e-12);
  EXPECT_NEAR(pose.eye.y, 1.9, 1e-12);
  EXPECT_NEAR(pose.eye.z, -1.0, 1e-12);
  // The target projects to the image centre.
  const glm::dmat4 vp = projection_matrix(Lens{}, 1.5) * view_matrix(pose);
  glm::dvec2 pixel;
  ASSERT_TRUE(project_to_pixel(vp, pose.target, 300, 200, pixel));
  EXPECT_NEAR(pixel.x, 150.0, 1e-9);
  EXPECT_NEAR(pixel.y, 100.0, 1e-9);
}

TEST(OrbitCamera, StaysUprightAndClampsPitch) {
  OrbitCamera camera({0.0, 1.0, 0.0}, 5.0, 0.0, 0.2);
  for (int i = 0; i < 200; ++i) {
    camera.rotate(37.0, 23.0);
    EXPECT_LE(camera.pitch(), OrbitCamera::kMaxPitchRad);
    expect_upright(camera.pose());
    EXPECT_NEAR(glm::length(camera.pose().eye - camera.pose().target), 5.0, 1e-9);
  }
  for (int i = 0; i < 400; ++i) camera.rotate(-11.0, -29.0);
  EXPECT_GE(camera.pitch(), -OrbitCamera::kMaxPitchRad);
  expect_upright(camera.pose());
}

TEST(OrbitCamera, DollyIsClampedAndPanMovesTheTargetInTheViewPlane) {
  OrbitCamera camera({0.0, 0.0, 0.0}, 5.0, 0.0, 0.0);  // eye on +z looking down -z
  camera.dolly(0.5);
  EXPECT_NEAR(camera.distance(), 2.5, 1e-12);
  camera.dolly(1e-9);
  EXPECT_EQ(camera.distance(), OrbitCamera::kMinDistance);
  camera.dolly(1e12);
  EXPECT_EQ(camera.distance(), OrbitCamera::kMaxDistance);
  camera.dolly(-1.0);  // ignored
  EXPECT_EQ(camera.distance(), OrbitCamera::kMaxDistance);

  OrbitCamera panned({0.0, 0.0, 0.0}, 5.0, 0.0, 0.0);
  panned.pan(-100.0, 0.0, 500.0, Lens{});  // drag left: scene moves left, target moves right
  const CameraPose pose = panned.pose();
  EXPECT_GT(pose.target.x, 0.0);
  EXPECT_NEAR(pose.target.y, 0.0, 1e-12);
  EXPECT_NEAR(pose.target.z, 0.0, 1e-12);
  EXPECT_NEAR(pose.eye.z - pose.target.z, 5.0, 1e-12);
}

}  // namespace
}  // namespace mocap::viewer
