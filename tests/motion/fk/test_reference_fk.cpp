// FK of real clips against /work/shared/data/reference/*.fk.json, raw playback of real clips,
// and scaled CMU legs. Skipped when the shared data is absent.

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fk_test_helpers.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "shared_data.hpp"

namespace mocap::motion::test {
namespace {

struct ClipFiles {
  std::string reference;  // file stem in reference/
  std::string asf;        // relative to mocap/
  std::string amc;
};

const std::vector<ClipFiles> kReferenceClips{
    {"09_06-run", "cmu_09/09-run.asf", "cmu_09/09_06-run.amc"},
    {"02_01", "cmu_02/02.asf", "cmu_02/02_01.amc"},
    {"10_01", "cmu_10/10.asf", "cmu_10/10_01.amc"},
    {"HDM_dg_06-03_03_120", "hdm05/HDM_dg.asf", "hdm05/HDM_dg_06-03_03_120.amc"},
};

glm::dvec3 json_vec3(const nlohmann::json& value) {
  return {value.at(0).get<double>(), value.at(1).get<double>(), value.at(2).get<double>()};
}

class ReferenceFk : public ::testing::TestWithParam<ClipFiles> {};

TEST_P(ReferenceFk, RootAndEveryTipWithin1e9) {
  MOCAP_REQUIRE_SHARED_DATA();
  const ClipFiles& files = GetParam();
  const auto reference_path =
      ::mocap::test::shared_data_dir() / "reference" / (files.reference + ".fk.json");
  std::ifstream stream(reference_path);
  ASSERT_TRUE(stream) << "cannot open " << reference_path;
  const nlohmann::json reference = nlohmann::json::parse(stream);

  const AsfSkeleton asf = read_asf_file(::mocap::test::shared_mocap(files.asf));
  const AmcMotion motion = read_amc_file(::mocap::test::shared_mocap(files.amc), asf);
  const Skeleton skeleton(asf);
  const RawClip clip(skeleton, motion);

  // "bones" lists the :bonedata order, i.e. skeleton bones 1..n.
  const auto& bone_names = reference.at("bones");
  ASSERT_EQ(bone_names.size() + 1, skeleton.bone_count());
  for (std::size_t b = 0; b < bone_names.size(); ++b)
    EXPECT_EQ(bone_names[b].get<std::string>(), skeleton.bone_name(b + 1));

  double worst = 0.0;
  std::size_t checked = 0;
  for (const auto& expected : reference.at("frames")) {
    const auto frame = expected.at("frame").get<std::size_t>();
    ASSERT_LT(frame, motion.frame_count);
    const auto world = world_pose(skeleton, motion.frame(frame), motion.angle);
    // The clip path (exact frame time) must give the same numbers.
    std::vector<LocalPose> sampled(skeleton.bone_count());
    std::vector<WorldPose> sampled_world(skeleton.bone_count());
    ASSERT_TRUE((RawSampleJob{&clip, clip.frame_time(frame), sampled}.Run()));
    ASSERT_TRUE((LocalToWorldJob{&skeleton, sampled, sampled_world}.Run()));

    const glm::dvec3 root = json_vec3(expected.at("root"));
    expect_near(world[0].origin, root, 1e-9,
                files.reference + " frame " + std::to_string(frame) + " root");
    worst = std::max(worst, glm::length(world[0].origin - root));
    for (const auto& [name, tip_json] : expected.at("tips").items()) {
      const int bone = skeleton.find_bone(name);
      ASSERT_GE(bone, 0) << "reference names unknown bone " << name;
      const glm::dvec3 tip = json_vec3(tip_json);
      const auto index = static_cast<std::size_t>(bone);
      expect_near(world[index].tip, tip, 1e-9,
                  files.reference + " frame " + std::to_string(frame) + " " + name);
      EXPECT_EQ(sampled_world[index].tip, world[index].tip) << name;
      worst = std::max(worst, glm::length(world[index].tip - tip));
      ++checked;
    }
    EXPECT_EQ(expected.at("tips").size(), skeleton.bone_count() - 1) << "every tip is checked";
  }
  EXPECT_GT(checked, 0u);
  RecordProperty("max_error", std::to_string(worst));
  std::printf("[ reference ] %s: %zu tips, max |error| %.3g\n", files.reference.c_str(), checked,
              worst);
}

INSTANTIATE_TEST_SUITE_P(SharedData, ReferenceFk, ::testing::ValuesIn(kReferenceClips),
                         [](const auto& param_info) {
                           std::string name = param_info.param.reference;
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

// Raw playback at frame times is FK of that frame, for every frame of several clips.
TEST(RawClipSharedData, FrameTimesReproduceFkOfEveryFrame) {
  MOCAP_REQUIRE_SHARED_DATA();
  const std::vector<ClipFiles> clips{
      {"", "cmu_09/09-run.asf", "cmu_09/09_06-run.amc"},
      {"", "cmu_09/09-run.asf", "cmu_09/run_cyclic.amc"},
      {"", "cmu_02/02.asf", "cmu_02/02_01.amc"},
      {"", "cmu_10/10.asf", "cmu_10/10_03.amc"},
      {"", "hdm05/HDM_dg.asf", "hdm05/HDM_dg_06-03_03_120.amc"},
  };
  for (const ClipFiles& files : clips) {
    const AsfSkeleton asf = read_asf_file(::mocap::test::shared_mocap(files.asf));
    const AmcMotion motion = read_amc_file(::mocap::test::shared_mocap(files.amc), asf);
    const Skeleton skeleton(asf);
    ASSERT_EQ(std::vector<std::size_t>(skeleton.channel_offsets().begin(),
                                       skeleton.channel_offsets().end()),
              motion.channel_offset)
        << files.amc << ": skeleton channel layout differs from the parser's";
    const RawClip clip(skeleton, motion);
    std::vector<LocalPose> sampled(skeleton.bone_count());
    std::vector<WorldPose> sampled_world(skeleton.bone_count());
    std::size_t mismatches = 0;
    for (std::size_t frame = 0; frame < motion.frame_count; ++frame) {
      const auto expected = world_pose(skeleton, motion.frame(frame), motion.angle);
      ASSERT_TRUE((RawSampleJob{&clip, static_cast<double>(frame) / 120.0, sampled}.Run()));
      ASSERT_TRUE((LocalToWorldJob{&skeleton, sampled, sampled_world}.Run()));
      for (std::size_t b = 0; b < skeleton.bone_count(); ++b)
        if (sampled_world[b].tip != expected[b].tip ||
            sampled_world[b].origin != expected[b].origin)
          ++mismatches;
    }
    EXPECT_EQ(mismatches, 0u) << files.amc << " (" << motion.frame_count << " frames)";
  }
}

// Between frames the sampled pose stays between its neighbours: no tip moves further than it
// does between the two frames plus the bulge of the interpolated angles (a loose but
// failing-capable bound).
TEST(RawClipSharedData, InBetweenPosesAreCloseToNeighbours) {
  MOCAP_REQUIRE_SHARED_DATA();
  const AsfSkeleton asf = read_asf_file(::mocap::test::shared_mocap("cmu_09/09-run.asf"));
  const AmcMotion motion = read_amc_file(::mocap::test::shared_mocap("cmu_09/09_06-run.amc"), asf);
  const Skeleton skeleton(asf);
  const RawClip clip(skeleton, motion);
  std::vector<LocalPose> sampled(skeleton.bone_count());
  std::vector<WorldPose> middle(skeleton.bone_count());
  for (std::size_t frame = 0; frame + 1 < motion.frame_count; ++frame) {
    const auto a = world_pose(skeleton, motion.frame(frame), motion.angle);
    const auto b = world_pose(skeleton, motion.frame(frame + 1), motion.angle);
    ASSERT_TRUE((RawSampleJob{&clip, (static_cast<double>(frame) + 0.5) / 120.0, sampled}.Run()));
    ASSERT_TRUE((LocalToWorldJob{&skeleton, sampled, middle}.Run()));
    for (std::size_t bone = 0; bone < skeleton.bone_count(); ++bone) {
      const glm::dvec3 halfway = 0.5 * (a[bone].tip + b[bone].tip);
      EXPECT_LT(glm::distance(middle[bone].tip, halfway),
                0.05 + 0.25 * glm::distance(a[bone].tip, b[bone].tip))
          << "frame " << frame << " bone " << skeleton.bone_name(bone);
    }
  }
}

TEST(ScaledSkeletonSharedData, CmuLegsAt60And10Percent) {
  MOCAP_REQUIRE_SHARED_DATA();
  const AsfSkeleton asf = read_asf_file(::mocap::test::shared_mocap("cmu_09/09-run.asf"));
  const AmcMotion motion = read_amc_file(::mocap::test::shared_mocap("cmu_09/09_06-run.amc"), asf);
  const std::vector<BoneLengthScale> scales{
      {"lfemur", 0.6}, {"rfemur", 0.6}, {"ltibia", 0.1}, {"rtibia", 0.1}};
  const Skeleton original(asf);
  const Skeleton scaled(scale_bone_lengths(asf, scales));
  for (const auto& [name, factor] :
       std::map<std::string, double>{{"lfemur", 0.6}, {"ltibia", 0.1}, {"lfoot", 1.0}})
    EXPECT_NEAR(scaled.bone(static_cast<std::size_t>(scaled.find_bone(name))).length,
                factor * original.bone(static_cast<std::size_t>(original.find_bone(name))).length,
                1e-12);
  std::vector<LocalPose> original_local(original.bone_count()), scaled_local(scaled.bone_count());
  for (std::size_t frame = 0; frame < motion.frame_count; frame += 7) {
    ASSERT_TRUE(
        (DofsToLocalJob{&original, motion.frame(frame), motion.angle, original_local}.Run()));
    ASSERT_TRUE((DofsToLocalJob{&scaled, motion.frame(frame), motion.angle, scaled_local}.Run()));
    const auto world = world_pose(scaled, motion.frame(frame), motion.angle);
    for (std::size_t b = 1; b < scaled.bone_count(); ++b) {
      EXPECT_NEAR(glm::distance(world[b].tip, world[b].origin),
                  scaled.bone(b).length * glm::length(scaled.bone(b).direction), 1e-9)
          << scaled.bone_name(b) << " frame " << frame;
      EXPECT_EQ(scaled_local[b].rotation, original_local[b].rotation) << scaled.bone_name(b);
    }
  }
}

}  // namespace
}  // namespace mocap::motion::test
