// Every invalid job input makes Validate() false, and Run() then fails without writing.

#include <cmath>
#include <functional>
#include <initializer_list>
#include <limits>
#include <utility>

#include <gtest/gtest.h>

#include "fk_test_helpers.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/raw_clip.hpp"

namespace mocap::motion::test {
namespace {

class JobValidation : public ::testing::Test {
 protected:
  JobValidation()
      : asf_(make_tiny()),
        skeleton_(asf_),
        clip_(skeleton_, make_motion(asf_, {{0, 0, 0, 0, 0, 0, 10}, {1, 1, 1, 0, 0, 0, 20}})),
        channels_(skeleton_.channel_count(), 0.0),
        local_(skeleton_.bone_count()),
        world_(skeleton_.bone_count()) {}

  static AsfSkeleton make_tiny() {
    AsfSkeleton asf = make_skeleton();
    add_bone(asf, "bone", 0, {1, 0, 0}, 1.0, {}, {Dof::rz});
    return asf;
  }

  DofsToLocalJob valid_dofs_job() { return {&skeleton_, channels_, AngleUnit::degrees, local_}; }
  LocalToWorldJob valid_world_job() { return {&skeleton_, local_, world_}; }
  RawSampleJob valid_sample_job() { return {&clip_, 0.001, local_}; }
  RawDofSampleJob valid_dof_sample_job() { return {&clip_, 0.001, channels_}; }

  // Run() on an invalid job must fail and leave the output untouched.
  template <typename Job>
  void expect_rejected(const Job& job) {
    const std::vector<LocalPose> local_before = local_;
    const std::vector<double> channels_before = channels_;
    EXPECT_FALSE(job.Validate());
    EXPECT_FALSE(job.Run());
    for (std::size_t b = 0; b < local_.size(); ++b) {
      EXPECT_EQ(local_[b].rotation, local_before[b].rotation);
      EXPECT_EQ(local_[b].translation, local_before[b].translation);
    }
    EXPECT_EQ(channels_, channels_before);
  }

  // One case a line: its name (traced on failure) and the change that breaks a valid job.
  template <typename Job>
  using BrokenBy = std::pair<const char*, std::function<void(Job&)>>;

  // Every case applied to a copy of `valid` must be rejected as expect_rejected checks.
  template <typename Job>
  void expect_each_rejected(const Job& valid, std::initializer_list<BrokenBy<Job>> cases) {
    for (const auto& [name, breaks] : cases) {
      SCOPED_TRACE(name);
      Job job = valid;
      breaks(job);
      expect_rejected(job);
    }
  }

  AsfSkeleton asf_;
  Skeleton skeleton_;
  RawClip clip_;
  std::vector<double> channels_;
  std::vector<LocalPose> local_;
  std::vector<WorldPose> world_;
};

TEST_F(JobValidation, ValidJobsValidate) {
  EXPECT_TRUE(valid_dofs_job().Validate());
  EXPECT_TRUE(valid_world_job().Validate());
  EXPECT_TRUE(valid_sample_job().Validate());
  EXPECT_TRUE(valid_dof_sample_job().Validate());
}

TEST_F(JobValidation, DofsToLocalRejectsEachBadInput) {
  const std::vector<double> longer(skeleton_.channel_count() + 1, 0.0);
  std::vector<double> nan_channel(skeleton_.channel_count(), 0.0);
  nan_channel[6] = std::nan("");
  std::vector<double> infinite_channel(skeleton_.channel_count(), 0.0);
  infinite_channel[0] = std::numeric_limits<double>::infinity();
  expect_each_rejected<DofsToLocalJob>(
      valid_dofs_job(),
      {{"null skeleton", [](DofsToLocalJob& job) { job.skeleton = nullptr; }},
       {"too few channels",
        [](DofsToLocalJob& job) { job.channels = job.channels.first(job.channels.size() - 1); }},
       {"too many channels", [&](DofsToLocalJob& job) { job.channels = longer; }},
       {"output too small", [](DofsToLocalJob& job) { job.output = job.output.first(1); }},
       {"NaN channel", [&](DofsToLocalJob& job) { job.channels = nan_channel; }},
       {"infinite channel", [&](DofsToLocalJob& job) { job.channels = infinite_channel; }},
       {"unknown angle unit",
        [](DofsToLocalJob& job) { job.angle_unit = static_cast<AngleUnit>(7); }}});
}

TEST_F(JobValidation, DofsToLocalOutputTooLarge) {
  std::vector<LocalPose> larger(skeleton_.bone_count() + 1);
  auto job = valid_dofs_job();
  job.output = larger;
  EXPECT_FALSE(job.Validate());
  EXPECT_FALSE(job.Run());
}

TEST_F(JobValidation, LocalToWorldNullSkeleton) {
  auto job = valid_world_job();
  job.skeleton = nullptr;
  EXPECT_FALSE(job.Validate());
  EXPECT_FALSE(job.Run());
}

TEST_F(JobValidation, LocalToWorldInputWrongSize) {
  auto job = valid_world_job();
  job.input = job.input.first(1);
  EXPECT_FALSE(job.Validate());
  EXPECT_FALSE(job.Run());
}

TEST_F(JobValidation, LocalToWorldOutputWrongSize) {
  std::vector<WorldPose> larger(skeleton_.bone_count() + 3);
  larger[0].origin = {5, 6, 7};
  auto job = valid_world_job();
  job.output = larger;
  EXPECT_FALSE(job.Validate());
  EXPECT_FALSE(job.Run());
  EXPECT_EQ(larger[0].origin, glm::dvec3(5, 6, 7));
}

TEST_F(JobValidation, RawSampleRejectsEachBadInput) {
  expect_each_rejected<RawSampleJob>(
      valid_sample_job(),
      {{"null clip", [](RawSampleJob& job) { job.clip = nullptr; }},
       {"NaN time", [](RawSampleJob& job) { job.time = std::nan(""); }},
       {"infinite time",
        [](RawSampleJob& job) { job.time = -std::numeric_limits<double>::infinity(); }},
       {"output wrong size", [](RawSampleJob& job) { job.output = job.output.first(1); }}});
}

TEST_F(JobValidation, RawDofSampleRejectsEachBadInput) {
  expect_each_rejected<RawDofSampleJob>(
      valid_dof_sample_job(),
      {{"null clip", [](RawDofSampleJob& job) { job.clip = nullptr; }},
       {"NaN time", [](RawDofSampleJob& job) { job.time = std::nan(""); }},
       {"output wrong size", [](RawDofSampleJob& job) { job.output = job.output.first(3); }}});
}

}  // namespace
}  // namespace mocap::motion::test
