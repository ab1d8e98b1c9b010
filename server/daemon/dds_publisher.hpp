#pragma once
// DDS output for ROS 2: every [[dds]] block (dds_settings.hpp) is one DdsOutput with a Cyclone
// DDS participant in its domain and a thread of its own ("mocapd-dds-N", timed_output.hpp) that
// samples its clip at the block's rate and writes, per tick, one sensor_msgs/JointState on
// rt/[NS/]joint_states and one tf2_msgs/TFMessage on rt/tf, both stamped with the wall-clock
// time the pose is for. Writes never wait on the network (keep-last history). docs/server.md
// "DDS output (ROS 2)", docs/clients.md "ROS 2".

#include <cstdint>
#include <memory>
#include <vector>

#include "clip_store.hpp"
#include "dds_settings.hpp"
#include "server_stats.hpp"

namespace mocap::daemon {

class DdsOutput;

class DdsPublishers {
 public:
  // Builds every publication against the clips being served: the clip, its mode, the joint and
  // frame names, the network interface. Throws ConfigError located at the block's key. The DDS
  // entities are made by start().
  DdsPublishers(const std::vector<DdsSettings>& settings, const ClipStore& clips,
                ServerStats& stats);
  ~DdsPublishers();
  DdsPublishers(const DdsPublishers&) = delete;
  DdsPublishers& operator=(const DdsPublishers&) = delete;

  // Creates each publication's participant, topics and writers and starts its thread. A
  // publication whose DDS entities cannot be made logs an error and stays off; the server goes
  // on without it.
  void start();
  void stop();  // stops and joins every thread, deletes the participants; idempotent

 private:
  std::vector<std::unique_ptr<DdsOutput>> outputs_;
  std::vector<std::int32_t> domains_;  // Cyclone domains made for an interface (dds_entity_t)
};

}  // namespace mocap::daemon
