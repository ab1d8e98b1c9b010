// World-pose evaluation speed on cmu_09/09_06-run (31 bones): a naive evaluator (Euler lerp,
// sin/cos per rotation, 4x4 float matrices) against the raw mode of motion::ClipSampler
// (RawSampleJob + LocalToWorldJob).
//
// Run: build/bin/mocap_bench_eval. "per_pose" is the CPU time for one complete world pose.

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <glm/ext/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat4x4.hpp>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/clip_builder.hpp"
#include "mocap/motion/clip_sampler.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace {

using namespace mocap::motion;

std::filesystem::path shared_data_dir() {
  if (const char* env = std::getenv("MOCAP_SHARED_DATA_DIR"); env && *env) return env;
  return MOCAP_SHARED_DATA_DIR;
}

// The textbook evaluator: per bone, lerp the Euler channels of the two neighbouring frames,
// build each rotation from sin/cos, and multiply 4x4 float matrices down the hierarchy.
class NaiveEvaluator {
 public:
  NaiveEvaluator(const Skeleton& skeleton, const AmcMotion& motion, double fps)
      : fps_(static_cast<float>(fps)),
        frame_count_(motion.frame_count),
        channels_per_frame_(motion.channels_per_frame),
        values_(motion.values.begin(), motion.values.end()),
        order_(skeleton.evaluation_order().begin(), skeleton.evaluation_order().end()) {
    angle_scale_ = motion.angle == AngleUnit::degrees ? std::numbers::pi_v<float> / 180 : 1;
    for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
      const BoneConstants& bone = skeleton.bone(b);
      Bone naive;
      naive.parent = bone.parent;
      naive.channel_offset = bone.channel_offset;
      for (const Dof dof : skeleton.bone_dofs(b)) naive.dofs.push_back(dof);
      const glm::mat4 axis = glm::mat4_cast(glm::quat(bone.axis));
      naive.parent_offset_axis =
          glm::translate(glm::mat4(1.0f), glm::vec3(bone.parent_offset)) * axis;
      naive.axis_inverse = glm::transpose(axis);
      naive.offset = glm::vec4(glm::vec3(bone.offset), 1.0f);
      bones_.push_back(naive);
    }
    root_position_ = glm::vec3(skeleton.root().position);
    root_orientation_ = glm::mat4_cast(glm::quat(skeleton.root().orientation));
    world_.resize(bones_.size());
    tips_.resize(bones_.size());
  }

  void evaluate(double time) {
    const float position =
        std::clamp(static_cast<float>(time) * fps_, 0.0f, static_cast<float>(frame_count_ - 1));
    const auto frame = std::min(static_cast<std::size_t>(position), frame_count_ - 2);
    const float u = position - static_cast<float>(frame);
    const float* a = values_.data() + frame * channels_per_frame_;
    const float* b = a + channels_per_frame_;
    for (const int index : order_) {
      const Bone& bone = bones_[static_cast<std::size_t>(index)];
      glm::mat4 rotation(1.0f);
      glm::vec3 translation(0.0f);
      for (std::size_t k = 0; k < bone.dofs.size(); ++k) {
        const std::size_t c = bone.channel_offset + k;
        const float value = a[c] + (b[c] - a[c]) * u;
        switch (bone.dofs[k]) {
          case Dof::rx:
            rotation = rotate_about(0, value * angle_scale_) * rotation;
            break;
          case Dof::ry:
            rotation = rotate_about(1, value * angle_scale_) * rotation;
            break;
          case Dof::rz:
            rotation = rotate_about(2, value * angle_scale_) * rotation;
            break;
          case Dof::tx:
          case Dof::ty:
          case Dof::tz:
            translation[static_cast<int>(bone.dofs[k]) - static_cast<int>(Dof::tx)] += value;
            break;
          case Dof::l:
            break;
        }
      }
      glm::mat4& world = world_[static_cast<std::size_t>(index)];
      if (bone.parent < 0)
        world = glm::translate(glm::mat4(1.0f), root_position_ + translation) * root_orientation_ *
                rotation;
      else
        world = world_[static_cast<std::size_t>(bone.parent)] * bone.parent_offset_axis * rotation *
                bone.axis_inverse;
      tips_[static_cast<std::size_t>(index)] = glm::vec3(world * bone.offset);
    }
  }

  const std::vector<glm::vec3>& tips() const { return tips_; }

 private:
  struct Bone {
    int parent = -1;
    std::size_t channel_offset = 0;
    std::vector<Dof> dofs;
    glm::mat4 parent_offset_axis{1.0f};  // T(d_parent) * L
    glm::mat4 axis_inverse{1.0f};
    glm::vec4 offset{0.0f};
  };

  static glm::mat4 rotate_about(int axis, float radians) {
    const float c = std::cos(radians);
    const float s = std::sin(radians);
    glm::mat4 m(1.0f);
    const int i = (axis + 1) % 3;
    const int j = (axis + 2) % 3;
    m[i][i] = c;
    m[i][j] = s;
    m[j][i] = -s;
    m[j][j] = c;
    return m;
  }

  float fps_;
  float angle_scale_ = 1.0f;
  std::size_t frame_count_;
  std::size_t channels_per_frame_;
  std::vector<float> values_;
  std::vector<int> order_;
  std::vector<Bone> bones_;
  glm::vec3 root_position_{0.0f};
  glm::mat4 root_orientation_{1.0f};
  std::vector<glm::mat4> world_;
  std::vector<glm::vec3> tips_;
};

struct RunClip {
  std::unique_ptr<AmcMotion> motion;
  std::unique_ptr<Clip> clip;  // raw form only
  std::string error;
};

const RunClip& run_clip() {
  static const RunClip loaded = [] {
    RunClip result;
    const auto dir = shared_data_dir() / "mocap" / "cmu_09";
    if (!std::filesystem::is_regular_file(dir / "09_06-run.amc")) {
      result.error = "shared data not found at " + dir.string() + " (set MOCAP_SHARED_DATA_DIR)";
      return result;
    }
    try {
      ClipRecipe recipe;
      recipe.source.name = "09_06-run";
      recipe.source.skeleton_file = dir / "09-run.asf";
      recipe.source.motion_file = dir / "09_06-run.amc";
      recipe.source.fps = RawClip::kDefaultFps;
      result.clip = std::make_unique<Clip>(ClipBuilder(recipe).build());
      result.motion =
          std::make_unique<AmcMotion>(read_amc_file(recipe.source.motion_file, result.clip->asf));
    } catch (const std::exception& error) {
      result.error = std::string("cannot load cmu_09/09_06-run: ") + error.what();
    }
    return result;
  }();
  return loaded;
}

std::vector<double> random_times(double duration) {
  std::mt19937 random(2024);
  std::uniform_real_distribution<double> time(0.0, duration);
  std::vector<double> times(4096);
  for (double& t : times) t = time(random);
  return times;
}

// Sequential: a 90 Hz playback loop that wraps; random: a fixed table of random times.
double next_time(bool sequential, std::size_t step, double duration,
                 const std::vector<double>& table) {
  return sequential ? std::fmod(static_cast<double>(step) / 90.0, duration)
                    : table[step % table.size()];
}

void report(benchmark::State& state) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  // Seconds of CPU per world pose, printed with an SI prefix (e.g. "514n" = 514 ns).
  state.counters["per_pose"] =
      benchmark::Counter(static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void naive_world_pose(benchmark::State& state, bool sequential) {
  const RunClip& data = run_clip();
  if (!data.error.empty()) {
    state.SkipWithError(data.error.c_str());
    return;
  }
  NaiveEvaluator naive(data.clip->skeleton, *data.motion, RawClip::kDefaultFps);
  const std::vector<double> table = random_times(data.clip->raw.duration());
  std::size_t step = 0;
  for (auto _ : state) {
    naive.evaluate(next_time(sequential, step++, data.clip->raw.duration(), table));
    benchmark::DoNotOptimize(naive.tips().data());
    benchmark::ClobberMemory();
  }
  report(state);
}

// tips = false: frames only, as mocapd evaluates the world_transforms kind.
void raw_clip_world_pose(benchmark::State& state, bool sequential, bool tips = true) {
  const RunClip& data = run_clip();
  if (!data.error.empty()) {
    state.SkipWithError(data.error.c_str());
    return;
  }
  const Skeleton& skeleton = data.clip->skeleton;
  ClipSampler sampler(*data.clip, SampleMode::raw,
                      tips ? SampleKind::world_tips : SampleKind::world_transforms, false);
  std::vector<WorldPose> world(skeleton.bone_count());
  const std::vector<double> table = random_times(data.clip->raw.duration());

  // Both evaluators must compute the same pose, or the comparison means nothing.
  NaiveEvaluator naive(skeleton, *data.motion, RawClip::kDefaultFps);
  for (const double time : {0.0, 0.123, 0.5, data.clip->raw.duration()}) {
    naive.evaluate(time);
    ClipSampler with_tips(*data.clip, SampleMode::raw, SampleKind::world_tips, false);
    with_tips.sample(time, {.world = world});
    for (std::size_t b = 0; b < world.size(); ++b)
      if (glm::distance(glm::dvec3(naive.tips()[b]), world[b].tip) > 0.05) {
        state.SkipWithError("naive evaluator and ClipSampler disagree");
        return;
      }
  }

  std::size_t step = 0;
  for (auto _ : state) {
    sampler.sample(next_time(sequential, step++, data.clip->raw.duration(), table),
                   {.world = world});
    benchmark::DoNotOptimize(world.data());
    benchmark::ClobberMemory();
  }
  report(state);
}

BENCHMARK_CAPTURE(naive_world_pose, sequential, true);
BENCHMARK_CAPTURE(naive_world_pose, random, false);
BENCHMARK_CAPTURE(raw_clip_world_pose, sequential, true);
BENCHMARK_CAPTURE(raw_clip_world_pose, random, false);
BENCHMARK_CAPTURE(raw_clip_world_pose, random_frames_only, false, false);

}  // namespace

BENCHMARK_MAIN();
