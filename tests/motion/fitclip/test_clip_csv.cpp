// CSV dumps: header and row counts, values that parse back to the samplers' numbers.

#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fitclip_test_support.hpp"
#include "mocap/motion/clip_csv.hpp"
#include "mocap/motion/clip_fitter.hpp"
#include "mocap/motion/loop_builder.hpp"

namespace mocap::motion::test {
namespace {

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream stream(text);
  for (std::string line; std::getline(stream, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::istringstream stream(line);
  for (std::string field; std::getline(stream, field, ',');) fields.push_back(field);
  return fields;
}

TEST(ClipCsv, FitDumpHasAColumnPairPerChannelAndTheWorldError) {
  const LoadedClip loaded = synthetic_clip(SynthKind::walk, 0.5);
  const Skeleton skeleton(loaded.asf);
  const RawClip raw(skeleton, loaded.motion);
  const FittedClip fitted = fit_clip(skeleton, raw, FitSettings{0.01, 120.0});
  std::ostringstream out;
  write_fit_csv(out, fitted, raw);
  const std::vector<std::string> lines = split_lines(out.str());
  ASSERT_EQ(lines.size(), raw.frame_count() + 1);
  const std::vector<std::string> header = split_fields(lines[0]);
  EXPECT_EQ(header.size(), 2 + 2 * skeleton.channel_count() + 1);
  EXPECT_EQ(header[2], "root.tx.raw");
  EXPECT_EQ(header.back(), "world_error");
  for (std::size_t f = 1; f < lines.size(); ++f) {
    const std::vector<std::string> row = split_fields(lines[f]);
    ASSERT_EQ(row.size(), header.size());
    EXPECT_LE(std::stod(row.back()), 0.01);
  }
}

TEST(ClipCsv, LoopDumpFollowsTheSampler) {
  const LoadedClip loaded = synthetic_clip(SynthKind::run, 2.0);
  const Skeleton skeleton(loaded.asf);
  const RawClip raw(skeleton, loaded.motion);
  const LoopClip loop = build_loop_clip(skeleton, raw, 10, 96);
  std::ostringstream out;
  write_loop_csv(out, loop, 3.0, 10.0);
  const std::vector<std::string> lines = split_lines(out.str());
  ASSERT_EQ(lines.size(), 32u);  // header + t = 0, 0.1, ..., 3.0
  const std::vector<std::string> last = split_fields(lines.back());
  EXPECT_DOUBLE_EQ(std::stod(last[0]), 3.0);
  EXPECT_DOUBLE_EQ(std::stod(last[5]), loop.root_motion(3.0).position.z);
  EXPECT_EQ(std::stod(last[1]), std::floor(3.0 / loop.period()));
  EXPECT_THROW(write_loop_csv(out, loop, -1.0, 10.0), std::invalid_argument);
  EXPECT_THROW(write_loop_csv(out, loop, 1.0, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace mocap::motion::test
