#pragma once
// Helpers for the ASF/AMC parser tests: the shared skeleton and motion texts
// (acclaim_fixtures.hpp), error capture with location checks, and bit-exact comparison of
// parsed data.

#include <bit>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>

#include <gtest/gtest.h>

#include "acclaim_fixtures.hpp"
#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/parse_error.hpp"

namespace mocap::test {

struct TextPosition {
  int line = 0;
  int column = 0;
};

// 1-based line/column of the `occurrence`-th (0-based) appearance of `needle` in `text`.
inline TextPosition position_of(std::string_view text, std::string_view needle,
                                int occurrence = 0) {
  std::size_t at = text.find(needle);
  for (int i = 0; i < occurrence && at != std::string_view::npos; ++i) {
    at = text.find(needle, at + 1);
  }
  EXPECT_NE(at, std::string_view::npos) << "test text lacks '" << needle << "'";
  if (at == std::string_view::npos) return {};
  TextPosition position{1, 1};
  for (std::size_t i = 0; i < at; ++i) {
    if (text[i] == '\n') {
      ++position.line;
      position.column = 1;
    } else {
      ++position.column;
    }
  }
  return position;
}

// Runs `parse`, which must throw ParseError at `line`:`column` with all `fragments` in its
// message (and "<memory>:line:column" in what()).
inline void expect_parse_error(const std::function<void()>& parse, int line, int column,
                               std::initializer_list<std::string_view> fragments) {
  try {
    parse();
    ADD_FAILURE() << "expected a ParseError, but parsing succeeded";
  } catch (const motion::ParseError& error) {
    EXPECT_EQ(error.where().line, line) << error.what();
    EXPECT_EQ(error.where().column, column) << error.what();
    for (const std::string_view fragment : fragments) {
      EXPECT_NE(error.message().find(fragment), std::string::npos)
          << "message lacks '" << fragment << "': " << error.what();
    }
    EXPECT_EQ(std::string_view(error.what()).substr(0, error.where().file.size()),
              error.where().file);
  }
}

// Expects parse_asf(text) to fail where `needle` starts (its `occurrence`-th appearance).
inline void expect_asf_error_at(const std::string& text, std::string_view needle,
                                std::initializer_list<std::string_view> fragments,
                                int occurrence = 0, const motion::AsfReadOptions& options = {}) {
  const TextPosition at = position_of(text, needle, occurrence);
  expect_parse_error([&] { motion::parse_asf(text, "<memory>", options); }, at.line, at.column,
                     fragments);
}

// Expects parse_amc(text, skeleton) to fail where `needle` starts (its `occurrence`-th
// appearance).
inline void expect_amc_error_at(const std::string& text, const motion::AsfSkeleton& skeleton,
                                std::string_view needle,
                                std::initializer_list<std::string_view> fragments,
                                int occurrence = 0) {
  const TextPosition at = position_of(text, needle, occurrence);
  expect_parse_error([&] { motion::parse_amc(text, skeleton); }, at.line, at.column, fragments);
}

inline bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

inline void expect_same_vector(const glm::dvec3& a, const glm::dvec3& b, const std::string& what) {
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(same_bits(a[i], b[i])) << what << "[" << i << "]";
}

inline void expect_same_skeleton(const motion::AsfSkeleton& a, const motion::AsfSkeleton& b) {
  EXPECT_EQ(a.version, b.version);
  EXPECT_EQ(a.name, b.name);
  EXPECT_TRUE(same_bits(a.units.mass, b.units.mass));
  EXPECT_TRUE(same_bits(a.units.length, b.units.length));
  EXPECT_EQ(a.units.angle, b.units.angle);
  EXPECT_EQ(a.documentation, b.documentation);
  expect_same_vector(a.root.position, b.root.position, "root.position");
  expect_same_vector(a.root.orientation, b.root.orientation, "root.orientation");
  ASSERT_EQ(a.bones.size(), b.bones.size());
  for (std::size_t i = 0; i < a.bones.size(); ++i) {
    const motion::AsfBone& x = a.bones[i];
    const motion::AsfBone& y = b.bones[i];
    SCOPED_TRACE("bone " + x.name);
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.name, y.name);
    expect_same_vector(x.direction, y.direction, "direction");
    EXPECT_TRUE(same_bits(x.length, y.length));
    expect_same_vector(x.axis, y.axis, "axis");
    EXPECT_EQ(x.axis_order, y.axis_order);
    EXPECT_EQ(x.dofs, y.dofs);
    ASSERT_EQ(x.limits.size(), y.limits.size());
    for (std::size_t k = 0; k < x.limits.size(); ++k) {
      EXPECT_TRUE(same_bits(x.limits[k].min, y.limits[k].min));
      EXPECT_TRUE(same_bits(x.limits[k].max, y.limits[k].max));
    }
    EXPECT_EQ(x.parent, y.parent);
  }
}

inline void expect_same_motion(const motion::AmcMotion& a, const motion::AmcMotion& b) {
  EXPECT_EQ(a.header_comment, b.header_comment);
  EXPECT_EQ(a.fully_specified, b.fully_specified);
  EXPECT_EQ(a.angle, b.angle);
  EXPECT_EQ(a.force_all_joints_3dof, b.force_all_joints_3dof);
  EXPECT_EQ(a.first_frame_label, b.first_frame_label);
  EXPECT_EQ(a.frame_count, b.frame_count);
  EXPECT_EQ(a.channels_per_frame, b.channels_per_frame);
  EXPECT_EQ(a.channel_offset, b.channel_offset);
  EXPECT_EQ(a.file_bone_order, b.file_bone_order);
  ASSERT_EQ(a.values.size(), b.values.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < a.values.size(); ++i) {
    if (!same_bits(a.values[i], b.values[i]) && ++differing <= 5) {
      ADD_FAILURE() << "value " << i << " differs: " << a.values[i] << " vs " << b.values[i];
    }
  }
  EXPECT_EQ(differing, 0u);
}

}  // namespace mocap::test
