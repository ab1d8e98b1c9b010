#pragma once
// `mocapctl stream --osc HOST:PORT`: every POSE frame of the subscription goes on as one OSC
// bundle over UDP, in the address space of mocapd's own OSC output (docs/clients.md "OSC"):
// /PREFIX/CLIP/BONE with the bone's values, then /PREFIX/CLIP/time with the clip time. Built
// only with OSC (CMake option MOCAP_WITH_OSC, liblo).

#include <cstdint>
#include <memory>
#include <string>

#include "mocap/protocol/messages.hpp"

namespace mocap::ctl {

class OscForward {
 public:
  // `target` is HOST:PORT or [IPV6]:PORT; throws UsageError naming --osc when it is malformed
  // or its host cannot be resolved.
  OscForward(const std::string& target, const std::string& prefix, const std::string& clip,
             const protocol::Skeleton& skeleton);
  ~OscForward();
  OscForward(const OscForward&) = delete;
  OscForward& operator=(const OscForward&) = delete;

  // Sends `pose` as one bundle timestamped `wall_ns` (Unix nanoseconds on this machine's clock:
  // the time the pose is for). Per bone: world_transforms x y z qx qy qz qw, world_tips x y z,
  // local_quaternions qx qy qz qw, dof_values the bone's dofs; with velocities their rates
  // follow in the same order. Returns false when the send failed (counted in errors()).
  bool send(const protocol::Pose& pose, std::int64_t wall_ns);

  std::uint64_t sent() const noexcept { return sent_; }
  std::uint64_t errors() const noexcept { return errors_; }
  std::string last_error() const;

 private:
  struct Address;
  std::unique_ptr<Address> address_;
  std::string base_;  // "/PREFIX/CLIP/"
  const protocol::Skeleton& skeleton_;
  std::uint64_t sent_ = 0;
  std::uint64_t errors_ = 0;
};

}  // namespace mocap::ctl
