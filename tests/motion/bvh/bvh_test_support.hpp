#pragma once
// Helpers for the BVH reader tests: error capture with exact locations, world poses of a
// parsed file through the runtime Skeleton and the pose jobs, and the CMU file's path.

#include <filesystem>
#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/bvh.hpp"
#include "mocap/motion/parse_error.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"
#include "shared_data.hpp"

namespace mocap::motion::test {

// parse_bvh(text) must throw ParseError at line:column with every fragment in its message.
inline void expect_bvh_error(const std::string& text, int line, int column,
                             std::initializer_list<std::string_view> fragments,
                             const BvhReadOptions& options = {}) {
  try {
    parse_bvh(text, "shape.bvh", options);
    ADD_FAILURE() << "expected a ParseError, but parsing succeeded";
  } catch (const ParseError& error) {
    EXPECT_EQ(error.where().file, "shape.bvh");
    EXPECT_EQ(error.where().line, line) << error.what();
    EXPECT_EQ(error.where().column, column) << error.what();
    const std::string prefix = format_location({"shape.bvh", line, column}) + ": ";
    EXPECT_EQ(std::string_view(error.what()).substr(0, prefix.size()), prefix) << error.what();
    for (const std::string_view fragment : fragments) {
      EXPECT_NE(error.message().find(fragment), std::string::npos)
          << "message lacks '" << fragment << "': " << error.what();
    }
  }
}

// World poses of every bone at frame f, through Skeleton, DofsToLocalJob and LocalToWorldJob.
inline std::vector<WorldPose> bvh_world(const BvhMotion& bvh, const Skeleton& skeleton,
                                        std::size_t f) {
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  EXPECT_TRUE((DofsToLocalJob{&skeleton, bvh.motion.frame(f), bvh.motion.angle, local}.Run()));
  EXPECT_TRUE((LocalToWorldJob{&skeleton, local, world}.Run()));
  return world;
}

inline const BvhJoint& joint_named(const BvhMotion& bvh, std::string_view name) {
  for (const BvhJoint& joint : bvh.joints)
    if (joint.name == name) return joint;
  ADD_FAILURE() << "no joint '" << name << "'";
  return bvh.joints.front();
}

inline void expect_point(const glm::dvec3& actual, const glm::dvec3& expected,
                         const std::string& what, double tolerance = 1e-12) {
  EXPECT_NEAR(actual.x, expected.x, tolerance) << what << " x";
  EXPECT_NEAR(actual.y, expected.y, tolerance) << what << " y";
  EXPECT_NEAR(actual.z, expected.z, tolerance) << what << " z";
}

inline std::filesystem::path cmu_bvh_path() {
  return mocap::test::shared_data_dir() / "bvh" / "cmu_131_01.bvh";
}

}  // namespace mocap::motion::test
