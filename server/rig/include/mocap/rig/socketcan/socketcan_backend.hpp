#pragma once
// The `socketcan` backend: ODrive (CAN Simple), MIT-mode and CiA 402 (cyclic synchronous
// position) actuators on Linux SocketCAN.
// One non-blocking CAN_RAW socket per transport, waited on with epoll. Frames come from the
// shared CAN protocol driver; a full kernel TX queue keeps only the newest setpoint per
// actuator; a fatal error frame (bus-off, controller problem, restart) faults the bus and
// stops motion on it until the backend is reopened.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mocap/rig/codec/can_frame.hpp"
#include "mocap/rig/codec/cia402.hpp"
#include "mocap/rig/rig_config.hpp"
#include "mocap/rig/serviced_backend.hpp"

namespace mocap::rig::socketcan {

struct BackendStatistics {
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_received = 0;
  std::uint64_t error_frames = 0;
  std::uint64_t tx_queue_full = 0;         // sends that met ENOBUFS/EAGAIN
  std::uint64_t setpoints_superseded = 0;  // stale setpoints replaced before sending
};

class SocketCanBackend final : public ServicedBackend {
 public:
  // Throws std::invalid_argument when an actuator is not odrive/mit/cia402 on a socketcan
  // transport.
  explicit SocketCanBackend(RigConfig config);
  ~SocketCanBackend() override;

  // open() throws CanSocketError naming the interface. read_feedback() sends the feedback
  // requests, drains what arrived and returns the latest known state of every actuator.
  void open() override;
  void close() override;
  void arm() override;
  void disarm() override;
  void send_setpoints(std::span<const ActuatorSetpoint> setpoints) override;
  void estop() override;
  std::vector<ActuatorFeedback> read_feedback() override;

  // Waits up to `timeout` for the sockets (epoll), then receives what is pending and retries
  // queued frames. Call between ticks.
  void service(std::chrono::milliseconds timeout) override;
  std::string statistics_text() const override;

  BackendStatistics statistics() const;
  // Kernel receive time of the newest frame from the actuator (0 when none yet).
  std::chrono::nanoseconds last_feedback_time(std::size_t actuator) const;

 private:
  struct Bus;

  // The frames one power command (arm, disarm, e-stop) sends to an ODrive or MIT actuator.
  using PowerFrames = std::vector<codec::CanFrame> (*)(const ActuatorConfig&);

  void require_open(const char* operation) const;
  void send_control(Bus& bus, const std::vector<codec::CanFrame>& frames);
  void send_power(Bus& bus, PowerFrames frames, codec::cia402::PowerStateMachine::Goal goal);
  void put_cycle(Bus& bus, const std::vector<codec::CanFrame>& frames);
  void flush(Bus& bus);
  void drain(Bus& bus);

  RigConfig config_;
  std::vector<std::unique_ptr<Bus>> buses_;
  std::vector<ActuatorFeedback> feedback_;
  std::vector<std::chrono::nanoseconds> feedback_time_;
  BackendStatistics statistics_;
  int epoll_fd_ = -1;
};

}  // namespace mocap::rig::socketcan
