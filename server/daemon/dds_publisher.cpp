#include "dds_publisher.hpp"

#include <net/if.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <map>
#include <string>
#include <utility>

#include <dds/dds.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <glm/gtc/quaternion.hpp>
#include <mocap/xmltext/xml_text.hpp>

#include "config.hpp"
#include "mocap/motion/angles.hpp"
#include "mocap/motion/joint_names.hpp"
#include "pose_service.hpp"
#include "sensor_msgs.h"
#include "tf2_msgs.h"
#include "timed_output.hpp"

namespace mocap::daemon {
namespace {

using Clock = TimedOutputLoop::Clock;

// One ASF length unit is 1/`:units length` inch (docs/urdf.md "Units").
constexpr double kMetresPerInch = 0.0254;
// ROS 2's history depths: robot_state_publisher subscribes to joint_states with 10, tf2's
// TransformListener to tf with 100.
constexpr std::int32_t kJointStatesDepth = 10;
constexpr std::int32_t kTfDepth = 100;
constexpr auto kStatsInterval = std::chrono::seconds(1);

// The Cyclone configuration of a domain whose publications name an interface: whatever
// CYCLONEDDS_URI says, then this interface (later settings win).
std::string domain_config(const std::string& interface) {
  const std::string xml = fmt::format(
      "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"{}\"/>"
      "</Interfaces></General></Domain></CycloneDDS>",
      xmltext::xml_escape(interface));
  const char* environment = std::getenv("CYCLONEDDS_URI");
  if (environment != nullptr && *environment != '\0') return std::string(environment) + "," + xml;
  return xml;
}

// ROS time of a wall-clock instant: seconds and nanoseconds since the Unix epoch.
builtin_interfaces_msg_dds__Time_ ros_time(std::chrono::system_clock::time_point when) {
  const auto since_epoch =
      std::chrono::duration_cast<std::chrono::nanoseconds>(when.time_since_epoch()).count();
  return {.sec = static_cast<std::int32_t>(since_epoch / 1000000000),
          .nanosec = static_cast<std::uint32_t>(since_epoch % 1000000000)};
}

// A QoS as ROS 2's rmw makes for a publisher with this history depth: reliable, volatile,
// keep-last.
dds_qos_t* ros_qos(std::int32_t depth) {
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, depth);
  return qos;
}

std::string topic_name(const DdsSettings& settings) {
  return settings.ros_namespace.empty() ? "rt/joint_states"
                                        : "rt/" + settings.ros_namespace + "/joint_states";
}

}  // namespace

class DdsOutput {
 public:
  DdsOutput(const DdsSettings& settings, std::size_t index, const ClipSet& clips,
            ServerStats& stats)
      : settings_(settings),
        index_(index),
        counters_(stats.dds[index]),
        clip_(output_clip(clips, settings.clip, settings.clip_origin)),
        joints_sampler_(make_joints_sampler()),
        world_sampler_(output_sampler(clip_, output_mode(settings.mode),
                                      protocol::PoseKind::world_transforms, true, {}, "dds",
                                      settings.mode_origin, settings.clip_origin)),
        loop_(settings.rate_hz, counters_.slots_skipped) {
    check_interface();
    lay_out_joint_state();
    lay_out_transforms();
    joint_values_.resize(joints_sampler_.values_per_pose());
    world_values_.resize(world_sampler_.values_per_pose());
    counters_.domain_id = settings.domain_id;
  }

  ~DdsOutput() { stop(); }

  // Creates the participant (in a domain the caller created when it names an interface), the
  // topics and the writers, then starts the thread. False, logged, when DDS refuses.
  bool start() {
    participant_ = dds_create_participant(settings_.domain_id, nullptr, nullptr);
    if (participant_ < 0) return fail("cannot create a participant", participant_);
    joint_states_writer_ = make_writer(topic_name(settings_),
                                       &sensor_msgs_msg_dds__JointState__desc, kJointStatesDepth);
    if (joint_states_writer_ < 0) return false;
    if (settings_.tf != "off") {
      tf_writer_ = make_writer("rt/tf", &tf2_msgs_msg_dds__TFMessage__desc, kTfDepth);
      if (tf_writer_ < 0) return false;
    }
    counters_.running = 1;
    loop_.start(fmt::format("mocapd-dds-{}", index_),
                [this](const TimedOutputLoop::Tick& tick) { return publish_slot(tick); });
    spdlog::info(
        "dds[{}]: clip \"{}\" ({}, {} joint(s), {} transform(s)) at {} Hz on domain {}: {}{}",
        index_, clip_->name, settings_.mode, joint_names_.size(), transforms_.size(),
        settings_.rate_hz, settings_.domain_id, topic_name(settings_),
        settings_.tf == "off" ? "" : " and rt/tf");
    return true;
  }

  void stop() {
    loop_.stop();
    counters_.running = 0;
    if (participant_ > 0) dds_delete(participant_);
    participant_ = joint_states_writer_ = tf_writer_ = 0;
  }

  const DdsSettings& settings() const noexcept { return settings_; }

 private:
  LayoutSampler make_joints_sampler() const {
    // Bones with dofs only: a dof_values layout has nothing for the others.
    std::vector<std::uint16_t> bones;
    const motion::Skeleton& skeleton = clip_->skeleton;
    for (std::size_t b = 0; b < skeleton.bone_count(); ++b)
      if (skeleton.bone(b).channel_count > 0) bones.push_back(static_cast<std::uint16_t>(b));
    if (bones.empty()) bones.push_back(0);
    return output_sampler(clip_, output_mode(settings_.mode), protocol::PoseKind::dof_values, true,
                          bones, "dds", settings_.mode_origin, settings_.clip_origin);
  }

  void check_interface() const {
    if (settings_.interface.empty()) return;
    if (::if_nametoindex(settings_.interface.c_str()) == 0)
      throw ConfigError(fmt::format("{}: this host has no network interface \"{}\"",
                                    settings_.interface_origin,
                                    printable_text(settings_.interface)));
  }

  // The JointState's names (motion::ros_joints, as `mocap urdf` writes them), where each one's
  // value and rate are in the sampled pose, and its unit conversion.
  void lay_out_joint_state() {
    const protocol::PoseLayout& layout = joints_sampler_.layout();
    std::vector<std::size_t> first_value(clip_->skeleton.bone_count(), 0);
    std::size_t at = 0;
    for (std::size_t slot = 0; slot < layout.bones.size(); ++slot) {
      first_value[layout.bones[slot]] = at;
      at += layout.values_per_bone[slot];
    }
    const double angle_scale = motion::to_radians(1.0, clip_->raw.angle_unit());
    const double length_scale = kMetresPerInch / clip_->asf.units.length;
    for (const motion::RosJoint& joint : motion::ros_joints(clip_->asf)) {
      const std::size_t channels = clip_->skeleton.bone(joint.bone).channel_count;
      const std::size_t value = first_value[joint.bone] + joint.dof_index;
      joint_names_.push_back(joint.name);
      joint_value_index_.push_back(value);
      joint_rate_index_.push_back(value + channels);
      joint_scale_.push_back(motion::is_angle(joint.dof) ? angle_scale : length_scale);
    }
    positions_.resize(joint_names_.size());
    velocities_.resize(joint_names_.size());
    for (std::string& name : joint_names_) joint_name_pointers_.push_back(name.data());
    joint_state_ = {};
    joint_state_.header.frame_id = const_cast<char*>(settings_.frame_id.c_str());
    joint_state_.name = {._maximum = static_cast<std::uint32_t>(joint_names_.size()),
                         ._length = static_cast<std::uint32_t>(joint_names_.size()),
                         ._buffer = joint_name_pointers_.data(),
                         ._release = false};
    joint_state_.position = {._maximum = static_cast<std::uint32_t>(positions_.size()),
                             ._length = static_cast<std::uint32_t>(positions_.size()),
                             ._buffer = positions_.data(),
                             ._release = false};
    joint_state_.velocity = {._maximum = static_cast<std::uint32_t>(velocities_.size()),
                             ._length = static_cast<std::uint32_t>(velocities_.size()),
                             ._buffer = velocities_.data(),
                             ._release = false};
    joint_state_.effort = {._maximum = 0, ._length = 0, ._buffer = nullptr, ._release = false};
  }

  // One transform per bone (tf = "bones") or the root's alone (tf = "root"): the root's parent
  // is the world frame, every other bone's its parent bone's frame.
  void lay_out_transforms() {
    if (settings_.tf == "off") return;
    const std::vector<std::string> names = motion::ros_bone_names(clip_->asf);
    const motion::Skeleton& skeleton = clip_->skeleton;
    for (std::size_t b = 0; b < names.size(); ++b) {
      frame_ids_.push_back(settings_.frame_prefix + names[b]);
      if (frame_ids_.back() == settings_.world_frame)
        throw ConfigError(fmt::format(
            "{}: \"{}\" is also the frame of bone \"{}\" of clip \"{}\"; pick another world "
            "frame or a frame_prefix",
            settings_.world_frame_origin, printable_text(settings_.world_frame),
            skeleton.bone_name(b), clip_->name));
    }
    const std::size_t count = settings_.tf == "root" ? 1 : names.size();
    transforms_.resize(count);
    for (std::size_t b = 0; b < count; ++b) {
      const int parent = skeleton.bone(b).parent;
      geometry_msgs_msg_dds__TransformStamped_& t = transforms_[b];
      t = {};
      t.header.frame_id = const_cast<char*>(parent < 0 ? settings_.world_frame.c_str()
                                                       : frame_ids_[parent].c_str());
      t.child_frame_id = frame_ids_[b].data();
    }
    tf_message_.transforms = {._maximum = static_cast<std::uint32_t>(transforms_.size()),
                              ._length = static_cast<std::uint32_t>(transforms_.size()),
                              ._buffer = transforms_.data(),
                              ._release = false};
  }

  dds_entity_t make_writer(const std::string& name, const dds_topic_descriptor_t* type,
                           std::int32_t depth) {
    dds_qos_t* qos = ros_qos(depth);
    const dds_entity_t topic = dds_create_topic(participant_, type, name.c_str(), qos, nullptr);
    if (topic < 0) {
      dds_delete_qos(qos);
      fail(fmt::format("cannot create topic {}", name), topic);
      return topic;
    }
    const dds_entity_t writer = dds_create_writer(participant_, topic, qos, nullptr);
    dds_delete_qos(qos);
    if (writer < 0) fail(fmt::format("cannot create a writer for {}", name), writer);
    return writer;
  }

  bool fail(const std::string& what, dds_return_t code) {
    spdlog::error("dds[{}]: {} on domain {}: {}; this publication stays off", index_, what,
                  settings_.domain_id, dds_strretcode(code));
    if (participant_ > 0) dds_delete(participant_);
    participant_ = joint_states_writer_ = tf_writer_ = 0;
    return false;
  }

  void fill_transforms(std::span<const double> world) {
    const motion::Skeleton& skeleton = clip_->skeleton;
    const double scale = kMetresPerInch / clip_->asf.units.length;
    // world_transforms of every bone: qx qy qz qw x y z, then (with rates) their 7 rates.
    const std::size_t stride = world.size() / skeleton.bone_count();
    const auto pose_of = [&](std::size_t bone) {
      const double* v = world.data() + stride * bone;
      return std::pair{glm::dquat(v[3], v[0], v[1], v[2]), glm::dvec3(v[4], v[5], v[6])};
    };
    for (std::size_t b = 0; b < transforms_.size(); ++b) {
      auto [rotation, origin] = pose_of(b);
      const int parent = skeleton.bone(b).parent;
      if (parent >= 0) {
        const auto [parent_rotation, parent_origin] = pose_of(static_cast<std::size_t>(parent));
        const glm::dquat to_parent = glm::conjugate(parent_rotation);
        origin = to_parent * (origin - parent_origin);
        rotation = to_parent * rotation;
      }
      rotation = glm::normalize(rotation);
      geometry_msgs_msg_dds__Transform_& out = transforms_[b].transform;
      out.translation = {origin.x * scale, origin.y * scale, origin.z * scale};
      out.rotation = {rotation.x, rotation.y, rotation.z, rotation.w};
    }
  }

  // Samples slot n and writes both messages. False when the pose is not finite: it stops.
  bool publish_slot(const TimedOutputLoop::Tick& tick) {
    const double time = output_clip_time(timing(), joints_sampler_, tick.slot);
    const double joints_time = joints_sampler_.sample(time, joint_values_);
    world_sampler_.sample(time, world_values_);
    for (const auto& [sampler, values] :
         {std::pair{&joints_sampler_, &joint_values_}, std::pair{&world_sampler_, &world_values_}})
      if (const std::size_t bad = first_non_finite(*values); bad != values->size()) {
        spdlog::error("dds[{}]: {}; the publication stops", index_,
                      describe_non_finite_pose(*sampler, joints_time, bad, (*values)[bad]));
        counters_.running = 0;
        return false;
      }
    const builtin_interfaces_msg_dds__Time_ stamp = ros_time(loop_.wall_time(tick));
    for (std::size_t j = 0; j < joint_names_.size(); ++j) {
      positions_[j] = joint_values_[joint_value_index_[j]] * joint_scale_[j];
      velocities_[j] = joint_values_[joint_rate_index_[j]] * joint_scale_[j];
    }
    joint_state_.header.stamp = stamp;
    count_write(dds_write(joint_states_writer_, &joint_state_), counters_.joint_states_written);
    if (tf_writer_ > 0) {
      fill_transforms(world_values_);
      for (auto& t : transforms_) t.header.stamp = stamp;
      count_write(dds_write(tf_writer_, &tf_message_), counters_.tf_written);
    }
    ++ticks_;
    if (tick.now >= next_stats_) update_stats(tick.now);
    return true;
  }

  void count_write(dds_return_t status, std::atomic<std::uint64_t>& written) {
    if (status == DDS_RETCODE_OK) {
      ++written;
      failing_ = false;
      return;
    }
    ++counters_.write_errors;
    if (!failing_)
      spdlog::warn("dds[{}]: a write fails: {}; counted as write errors until one works", index_,
                   dds_strretcode(status));
    failing_ = true;
  }

  // Once a second: the matched subscribers and the rate achieved since the last time.
  void update_stats(Clock::time_point now) {
    dds_publication_matched_status_t matched{};
    if (dds_get_publication_matched_status(joint_states_writer_, &matched) == DDS_RETCODE_OK)
      counters_.joint_states_matched = matched.current_count;
    if (tf_writer_ > 0 &&
        dds_get_publication_matched_status(tf_writer_, &matched) == DDS_RETCODE_OK)
      counters_.tf_matched = matched.current_count;
    if (stats_since_ != Clock::time_point{}) {
      const double seconds = std::chrono::duration<double>(now - stats_since_).count();
      if (seconds > 0.0)
        counters_.rate_mhz = static_cast<std::uint64_t>(
            std::llround(1000.0 * static_cast<double>(ticks_) / seconds));
    }
    ticks_ = 0;
    stats_since_ = now;
    next_stats_ = now + kStatsInterval;
  }

  ClipTiming timing() const {
    return {.rate_hz = settings_.rate_hz,
            .speed = settings_.speed,
            .repeat = settings_.repeat,
            .start_time = settings_.start_time};
  }

  DdsSettings settings_;
  std::size_t index_;
  ServerStats::DdsPublication& counters_;
  std::shared_ptr<const motion::Clip> clip_;
  LayoutSampler joints_sampler_;  // dof_values with rates of the bones with dofs
  LayoutSampler world_sampler_;   // world_transforms (with rates: the double-precision jobs)
  std::vector<double> joint_values_, world_values_;

  std::vector<std::string> joint_names_;
  std::vector<char*> joint_name_pointers_;
  std::vector<std::size_t> joint_value_index_, joint_rate_index_;
  std::vector<double> joint_scale_;  // radians per angle unit, metres per length unit
  std::vector<double> positions_, velocities_;
  sensor_msgs_msg_dds__JointState_ joint_state_{};
  std::vector<std::string> frame_ids_;  // per bone
  std::vector<geometry_msgs_msg_dds__TransformStamped_> transforms_;
  tf2_msgs_msg_dds__TFMessage_ tf_message_{};

  dds_entity_t participant_ = 0, joint_states_writer_ = 0, tf_writer_ = 0;
  bool failing_ = false;
  std::uint64_t ticks_ = 0;
  Clock::time_point stats_since_{}, next_stats_{};

  TimedOutputLoop loop_;  // last: its thread stops before the members it uses go
};

DdsPublishers::DdsPublishers(const std::vector<DdsSettings>& settings, const ClipStore& clips,
                             ServerStats& stats) {
  const auto set = clips.load();
  std::map<std::uint32_t, const DdsSettings*> domains;
  std::map<std::pair<std::uint32_t, std::string>, std::size_t> topics;
  for (std::size_t i = 0; i < settings.size(); ++i) {
    const DdsSettings& block = settings[i];
    // Cyclone configures a domain once per process: its publications share the interface.
    if (const auto [at, added] = domains.emplace(block.domain_id, &block);
        !added && at->second->interface != block.interface)
      throw ConfigError(fmt::format(
          "{}: \"{}\" differs from the interface \"{}\" of another [[dds]] block on domain {} "
          "({}); one process uses one interface per domain",
          block.interface_origin, printable_text(block.interface),
          printable_text(at->second->interface), block.domain_id, at->second->origin));
    if (const auto [at, added] = topics.emplace(std::pair{block.domain_id, block.ros_namespace}, i);
        !added)
      throw ConfigError(fmt::format(
          "{}: dds[{}] already publishes {} on domain {}; give this block another namespace or "
          "domain_id",
          block.namespace_origin, at->second, topic_name(block), block.domain_id));
    outputs_.push_back(std::make_unique<DdsOutput>(block, i, *set, stats));
  }
  stats.dds_publications = outputs_.size();
}

DdsPublishers::~DdsPublishers() { stop(); }

void DdsPublishers::start() {
  // Per domain with an interface: whether Cyclone took its configuration.
  std::map<std::uint32_t, bool> configured;
  for (auto& output : outputs_) {
    const DdsSettings& settings = output->settings();
    if (!settings.interface.empty()) {
      if (!configured.contains(settings.domain_id)) {
        const std::string config = domain_config(settings.interface);
        const dds_entity_t domain = dds_create_domain(settings.domain_id, config.c_str());
        configured[settings.domain_id] = domain >= 0;
        if (domain >= 0) {
          domains_.push_back(domain);
        } else {
          spdlog::error(
              "dds: cannot configure domain {} for interface \"{}\": {}; its publications "
              "stay off",
              settings.domain_id, settings.interface, dds_strretcode(domain));
        }
      }
      if (!configured[settings.domain_id]) continue;
    }
    output->start();
  }
}

void DdsPublishers::stop() {
  for (auto& output : outputs_) output->stop();
  for (const dds_entity_t domain : domains_) dds_delete(domain);
  domains_.clear();
}

}  // namespace mocap::daemon
