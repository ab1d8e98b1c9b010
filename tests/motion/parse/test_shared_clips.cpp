// Every clip and skeleton in the shared data's MANIFEST.tsv: parse, check counts, round-trip.

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "parse_test_support.hpp"
#include "shared_data.hpp"

namespace mocap::motion {
namespace {

struct ManifestRow {
  std::string relative_path;
  int count = -1;  // frames of an .amc, bones of an .asf
};

std::vector<ManifestRow> read_manifest() {
  std::ifstream in(test::shared_mocap("MANIFEST.tsv"));
  std::vector<ManifestRow> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream stream(line);
    for (std::string field; std::getline(stream, field, '\t');) fields.push_back(field);
    if (fields.size() < 4) continue;
    ManifestRow row;
    row.relative_path = fields[0];
    if (!fields[3].empty()) row.count = std::stoi(fields[3]);
    rows.push_back(row);
  }
  return rows;
}

bool ends_with(const std::string& text, std::string_view suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The skeleton each clip was recorded with (see the shared data README and manifest).
std::string skeleton_for(const std::string& clip) {
  static const std::map<std::string, std::string> kExplicit = {
      {"encadyma_motion-out/walk_03.amc", "encadyma_motion-out/walk.asf"},
      {"encadyma_motion-out/md_walk.amc", "encadyma_motion-out/moderndance.asf"},
      {"encadyma_motion-out/md_02.amc", "encadyma_motion-out/moderndance.asf"},
      {"encadyma_motion-out/golf_01.amc", "encadyma_motion-out/golf.asf"},
      {"encadyma_motion-out/null.amc", "encadyma_motion-out/golf.asf"},
      {"dm_control/zeros.amc", "cmu_09/09-run.asf"},  // any CMU 30-bone skeleton
      {"hdm05/HDM_dg_06-03_03_120.amc", "hdm05/HDM_dg.asf"},
      {"gsimchoni_mocap/lambada.amc", "gsimchoni_mocap/lambada.asf"},
      {"gsimchoni_mocap/backflip.amc", "gsimchoni_mocap/backflip.asf"},
  };
  if (const auto it = kExplicit.find(clip); it != kExplicit.end()) return it->second;
  // Otherwise the one .asf in the clip's folder.
  const std::filesystem::path folder = test::shared_mocap(clip).parent_path();
  std::string found;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (entry.path().extension() == ".asf") {
      EXPECT_TRUE(found.empty()) << "several skeletons beside " << clip;
      found = (std::filesystem::path(clip).parent_path() / entry.path().filename()).string();
    }
  }
  return found;
}

constexpr std::string_view kTruncatedClip = "encadyma_motion-out/golf_01.amc";
constexpr std::string_view kBrokenSkeleton = "encadyma_motion-out/debug.asf";

class SharedClips : public ::testing::Test {
 protected:
  void SetUp() override {
    MOCAP_REQUIRE_SHARED_DATA();
    rows_ = read_manifest();
    ASSERT_FALSE(rows_.empty()) << "MANIFEST.tsv has no rows";
  }
  std::vector<ManifestRow> rows_;
};

TEST_F(SharedClips, EverySkeletonParsesAndRoundTrips) {
  int checked = 0;
  for (const ManifestRow& row : rows_) {
    if (!ends_with(row.relative_path, ".asf") || row.relative_path == kBrokenSkeleton) continue;
    SCOPED_TRACE(row.relative_path);
    const AsfSkeleton skeleton = read_asf_file(test::shared_mocap(row.relative_path));
    EXPECT_EQ(static_cast<int>(skeleton.bones.size()), row.count + 1);  // + root
    EXPECT_EQ(skeleton.bones[0].name, "root");
    for (std::size_t b = 1; b < skeleton.bones.size(); ++b) EXPECT_GE(skeleton.bones[b].parent, 0);
    test::expect_same_skeleton(skeleton, parse_asf(write_asf(skeleton)));
    ++checked;
  }
  EXPECT_EQ(checked, 15);
}

TEST_F(SharedClips, EveryClipParsesWithManifestFrameCountAndRoundTrips) {
  int checked = 0;
  for (const ManifestRow& row : rows_) {
    if (!ends_with(row.relative_path, ".amc") || row.relative_path == kTruncatedClip) continue;
    SCOPED_TRACE(row.relative_path);
    const AsfSkeleton skeleton = read_asf_file(test::shared_mocap(skeleton_for(row.relative_path)));
    const AmcMotion motion = read_amc_file(test::shared_mocap(row.relative_path), skeleton);
    EXPECT_EQ(static_cast<int>(motion.frame_count), row.count);
    EXPECT_EQ(motion.channels_per_frame, 62u);  // all shared skeletons are CMU-style
    const std::string written = write_amc(motion, skeleton);
    test::expect_same_motion(motion, parse_amc(written, skeleton));
    ++checked;
  }
  EXPECT_EQ(checked, 24);
}

TEST_F(SharedClips, TruncatedGolfClipIsAnErrorNamingTheFrame) {
  const AsfSkeleton skeleton = read_asf_file(test::shared_mocap("encadyma_motion-out/golf.asf"));
  const std::filesystem::path clip = test::shared_mocap(std::string(kTruncatedClip));
  try {
    read_amc_file(clip, skeleton);
    FAIL() << "expected ParseError";
  } catch (const ParseError& error) {
    EXPECT_EQ(error.where().file, clip.string());
    EXPECT_EQ(error.where().line, 443 * 30 + 3 + 1 + 19);  // header, 443 frames, label, 19 bones
    EXPECT_NE(error.message().find("truncated frame 444"), std::string::npos) << error.what();
    EXPECT_NE(error.message().find("19 of 29"), std::string::npos) << error.what();
  }
  // Asked to, the reader keeps the partial frame (zeros) and says so.
  std::vector<std::string> warnings;
  const AmcMotion motion =
      read_amc_file(clip, skeleton, {MissingBonePolicy::zero_with_warning, &warnings});
  EXPECT_EQ(motion.frame_count, 444u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("lfemur"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("(10 in all)"), std::string::npos) << warnings[0];
}

TEST_F(SharedClips, DebugSkeletonReportsTheBoneMissingFromTheHierarchy) {
  const std::filesystem::path path = test::shared_mocap(std::string(kBrokenSkeleton));
  try {
    read_asf_file(path);
    FAIL() << "expected ParseError";
  } catch (const ParseError& error) {
    EXPECT_EQ(error.where().line, 21) << error.what();  // "name lhipjoint"
    EXPECT_EQ(error.where().column, 11) << error.what();
    EXPECT_NE(error.message().find("'lhipjoint' is missing from the :hierarchy"), std::string::npos)
        << error.what();
  }
}

TEST_F(SharedClips, NullClipIsOneZeroFrame) {
  const AsfSkeleton skeleton = read_asf_file(test::shared_mocap("encadyma_motion-out/golf.asf"));
  const AmcMotion motion =
      read_amc_file(test::shared_mocap("encadyma_motion-out/null.amc"), skeleton);
  ASSERT_EQ(motion.frame_count, 1u);
  for (const double value : motion.values) EXPECT_EQ(value, 0.0);
}

TEST_F(SharedClips, Forced3DofFileHasOwnBoneOrderAndSameKeyFrames) {
  const AsfSkeleton skeleton = read_asf_file(test::shared_mocap("cmu_131/131-dance.asf"));
  const AmcMotion original =
      read_amc_file(test::shared_mocap("cmu_131/131_04-dance.amc"), skeleton);
  const AmcMotion forced =
      read_amc_file(test::shared_mocap("cmu_131/131_04-dance-be-N20.amc"), skeleton);
  EXPECT_TRUE(forced.force_all_joints_3dof);
  EXPECT_FALSE(original.force_all_joints_3dof);
  EXPECT_EQ(forced.file_bone_order[1], skeleton.find_bone("lfemur"));
  EXPECT_EQ(original.file_bone_order[1], skeleton.find_bone("lowerback"));
  ASSERT_EQ(forced.frame_count, original.frame_count);
  // The interpolator keeps every 20th frame (N=20) verbatim: same values, other layout.
  for (std::size_t f = 0; f < original.frame_count; f += 21) {
    SCOPED_TRACE("frame index " + std::to_string(f));
    for (std::size_t c = 0; c < original.channels_per_frame; ++c) {
      EXPECT_EQ(forced.frame(f)[c], original.frame(f)[c]) << "channel " << c;
    }
  }
}

TEST_F(SharedClips, HeaderCommentsAndFirstLabels) {
  const AsfSkeleton skeleton = read_asf_file(test::shared_mocap("cmu_124/124.asf"));
  const AmcMotion late = read_amc_file(test::shared_mocap("cmu_124/124_03.amc"), skeleton);
  EXPECT_EQ(late.first_frame_label, 700);
  EXPECT_EQ(late.header_comment,
            "!OML:ASF E:\\CV Data\\Top Level 1\\Subject 1\\Session 1\\player.ASF");
  const AsfSkeleton hdm = read_asf_file(test::shared_mocap("hdm05/HDM_dg.asf"));
  const AmcMotion latin1 = read_amc_file(test::shared_mocap("hdm05/HDM_dg_06-03_03_120.amc"), hdm);
  EXPECT_NE(latin1.header_comment.find("f\xfcr Bonn"), std::string::npos);
}

}  // namespace
}  // namespace mocap::motion
