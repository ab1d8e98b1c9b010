#pragma once
// One [[dds]] block of the mocapd config: a clip played at a rate and published over DDS as
// ROS 2's sensor_msgs/JointState (rt/[NS/]joint_states) and tf2_msgs/TFMessage (rt/tf)
// (config/mocapd.reference.toml documents every key, docs/clients.md "ROS 2" the topics).

#include <cstdint>
#include <string>

namespace mocap::daemon {

struct DdsSettings {
  std::string clip;                   // empty: the first served clip
  std::string mode = "raw";           // "raw", "fit" or "loop"
  double rate_hz = 60.0;              // samples per second on each topic, (0, kMaxDdsRateHz]
  double speed = 1.0;                 // clip seconds per second, (0, 100]
  bool repeat = true;                 // raw/fit: wrap at the clip end; false: hold the last pose
  double start_time = 0.0;            // clip seconds at the first sample (>= 0)
  std::uint32_t domain_id = 0;        // DDS domain (ROS_DOMAIN_ID), 0..kMaxDdsDomainId
  std::string ros_namespace;          // key `namespace`: topic rt/NS/joint_states; empty: none
  std::string world_frame = "world";  // TF parent frame of the root bone
  std::string frame_id;               // JointState header.frame_id
  std::string frame_prefix;           // put before every bone frame id on rt/tf
  std::string tf = "bones";           // "bones": every bone; "root": world -> root only; "off"
  std::string interface;              // network interface for DDS; empty: Cyclone's choice

  // Where the block was declared ("file:line:column"), and the keys checked once the clips are
  // loaded or the publication is built ("file:line:column: dds[N].key", at the block for a key
  // left out).
  std::string origin;
  std::string clip_origin, mode_origin, interface_origin, world_frame_origin, namespace_origin;
};

inline constexpr double kMaxDdsRateHz = 1000.0;
// ROS 2's largest domain id on Linux (its port mapping runs out above it).
inline constexpr std::uint32_t kMaxDdsDomainId = 232;
// [[dds]] blocks one mocapd serves (STATS keeps a fixed slot per publication).
inline constexpr std::size_t kMaxDdsPublications = 16;

}  // namespace mocap::daemon
