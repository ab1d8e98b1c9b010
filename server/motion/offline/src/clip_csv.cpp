#include "mocap/motion/clip_csv.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "mocap/motion/angle_unwrap.hpp"
#include "mocap/motion/angles.hpp"

namespace mocap::motion {
namespace {

std::string channel_label(const Skeleton& skeleton, std::size_t channel) {
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
    const BoneConstants& bone = skeleton.bone(b);
    if (channel >= bone.channel_offset && channel < bone.channel_offset + bone.channel_count)
      return skeleton.bone_name(b) + "." + dof_name(skeleton.channel_dofs()[channel]);
  }
  return "channel" + std::to_string(channel);
}

double max_joint_distance(std::span<const WorldPose> a, std::span<const WorldPose> b) {
  double worst = glm::distance(a[0].origin, b[0].origin);
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, glm::distance(a[i].tip, b[i].tip));
  return worst;
}

}  // namespace

void write_fit_csv(std::ostream& out, const FittedClip& fitted, const RawClip& raw) {
  const Skeleton& skeleton = fitted.skeleton();
  const std::size_t channels = fitted.channel_count();
  if (raw.channel_count() != channels || raw.frame_count() != fitted.frame_count())
    throw std::invalid_argument(
        "write_fit_csv: the raw clip (" + std::to_string(raw.frame_count()) + " frames, " +
        std::to_string(raw.channel_count()) + " channels) is not the one that was fitted (" +
        std::to_string(fitted.frame_count()) + " frames, " + std::to_string(channels) +
        " channels)");
  // Unwrapped raw angles, as the fit saw them.
  std::vector<std::vector<double>> samples(channels, std::vector<double>(raw.frame_count()));
  for (std::size_t f = 0; f < raw.frame_count(); ++f)
    for (std::size_t c = 0; c < channels; ++c) samples[c][f] = raw.frame_channels(f)[c];
  for (std::size_t c = 0; c < channels; ++c)
    if (is_angle(skeleton.channel_dofs()[c]))
      unwrap_angles_in_place(samples[c], full_turn(raw.angle_unit()));

  const auto precision = out.precision(std::numeric_limits<double>::max_digits10);
  out << "frame,time";
  for (std::size_t c = 0; c < channels; ++c) {
    const std::string label = channel_label(skeleton, c);
    out << ',' << label << ".raw," << label << ".fit";
  }
  out << ",world_error\n";
  std::vector<double> values(channels);
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> fitted_world(skeleton.bone_count());
  std::vector<WorldPose> raw_world(skeleton.bone_count());
  for (std::size_t f = 0; f < raw.frame_count(); ++f) {
    const double time = raw.frame_time(f);
    FittedDofSampleJob{&fitted, time, values}.Run();
    FittedSampleJob{&fitted, time, local}.Run();
    LocalToWorldJob{&skeleton, local, fitted_world}.Run();
    LocalToWorldJob{&skeleton, raw.frame_pose(f), raw_world}.Run();
    out << f << ',' << time;
    for (std::size_t c = 0; c < channels; ++c) out << ',' << samples[c][f] << ',' << values[c];
    out << ',' << max_joint_distance(fitted_world, raw_world) << '\n';
  }
  out.precision(precision);
}

void write_loop_csv(std::ostream& out, const LoopClip& loop, double seconds, double rate) {
  if (!std::isfinite(seconds) || seconds < 0.0)
    throw std::invalid_argument("write_loop_csv: seconds must be finite and >= 0, got " +
                                std::to_string(seconds));
  if (!std::isfinite(rate) || rate <= 0.0)
    throw std::invalid_argument("write_loop_csv: rate must be finite and > 0, got " +
                                std::to_string(rate));
  const double rows = std::floor(seconds * rate) + 1.0;
  if (rows > 1e7)
    throw std::invalid_argument("write_loop_csv: " + std::to_string(rows) +
                                " rows requested; the limit is 10^7");
  const Skeleton& skeleton = loop.skeleton();
  const auto precision = out.precision(std::numeric_limits<double>::max_digits10);
  out << "time,cycle,phase,root.x,root.y,root.z,heading_deg";
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
    const std::string& name = skeleton.bone_name(b);
    out << ',' << name << ".tip.x," << name << ".tip.y," << name << ".tip.z";
  }
  out << '\n';
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  const auto count = static_cast<std::size_t>(rows);
  for (std::size_t i = 0; i < count; ++i) {
    const double time = static_cast<double>(i) / rate;
    const double cycles = time / loop.period();
    const double cycle = std::floor(cycles);
    LoopSampleJob{&loop, time, local}.Run();
    LocalToWorldJob{&skeleton, local, world}.Run();
    const LoopRootMotion root = loop.root_motion(time);
    out << time << ',' << cycle << ',' << cycles - cycle << ',' << root.position.x << ','
        << root.position.y << ',' << root.position.z << ','
        << root.heading * 180.0 / std::numbers::pi;
    for (const WorldPose& pose : world)
      out << ',' << pose.tip.x << ',' << pose.tip.y << ',' << pose.tip.z;
    out << '\n';
  }
  out.precision(precision);
}

}  // namespace mocap::motion
