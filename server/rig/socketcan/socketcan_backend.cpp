#include "mocap/rig/socketcan/socketcan_backend.hpp"

#include <sys/epoll.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <map>
#include <stdexcept>
#include <utility>

#include "mocap/rig/can_protocol_driver.hpp"
#include "mocap/rig/rig_validation.hpp"
#include "mocap/rig/socketcan/can_error.hpp"
#include "mocap/rig/socketcan/can_socket.hpp"
#include "mocap/rig/socketcan/cia402_master.hpp"
#include "mocap/rig/socketcan/tx_queue.hpp"

namespace mocap::rig::socketcan {

struct SocketCanBackend::Bus {
  Bus(const RigConfig& rig, const TransportConfig* config, std::vector<std::size_t> members)
      : transport(config),
        actuators(std::move(members)),
        queue(2 * actuators.size() + 1),
        cia402(rig, *config, actuators) {}
  const TransportConfig* transport;
  std::vector<std::size_t> actuators;  // RigConfig indices on this bus
  // Slots 0..n-1: setpoints (CiA 402: RPDOs); n..2n-1: feedback requests; 2n: the CiA 402
  // SYNC. All "only the newest matters".
  TxQueue queue;
  Cia402Master cia402;
  bool cycle_sent = false;  // a CiA 402 cycle went out since the last read_feedback()
  std::optional<CanSocket> socket;
  bool faulted = false;
  bool wants_writable = false;
};

SocketCanBackend::SocketCanBackend(RigConfig config) : config_(std::move(config)) {
  validate_rig(config_);
  std::map<std::string, std::vector<std::size_t>> members;
  for (std::size_t i = 0; i < config_.actuators.size(); ++i) {
    const ActuatorConfig& actuator = config_.actuators[i];
    const TransportConfig& transport = config_.transport_of(actuator);
    if (transport.kind != TransportKind::socketcan)
      throw std::invalid_argument("socketcan backend: actuator '" + actuator.name +
                                  "' is on transport '" + transport.name + "' of kind '" +
                                  to_string(transport.kind) + "', not socketcan");
    if (!can_driver::speaks(actuator.protocol) && actuator.protocol != Protocol::cia402)
      throw std::invalid_argument("socketcan backend: actuator '" + actuator.name +
                                  "' uses protocol '" + to_string(actuator.protocol) +
                                  "'; this backend drives odrive, mit and cia402");
    members[transport.name].push_back(i);
  }
  for (auto& [name, indices] : members)
    buses_.push_back(
        std::make_unique<Bus>(config_, &config_.transports.at(name), std::move(indices)));
  feedback_.resize(config_.actuators.size());
  for (std::size_t i = 0; i < feedback_.size(); ++i) feedback_[i].actuator = i;
  feedback_time_.assign(config_.actuators.size(), std::chrono::nanoseconds{0});
}

SocketCanBackend::~SocketCanBackend() {
  try {
    close();
  } catch (...) {
    // Closing must not throw from a destructor; the drives' own timeouts take over.
  }
}

void SocketCanBackend::require_open(const char* operation) const {
  if (epoll_fd_ < 0)
    throw std::logic_error(std::string("socketcan backend: ") + operation + " before open()");
}

void SocketCanBackend::open() {
  if (epoll_fd_ >= 0) return;
  epoll_fd_ = ::epoll_create1(EPOLL_CLOEXEC);
  if (epoll_fd_ < 0)
    throw std::runtime_error(std::string("socketcan backend: epoll_create1: ") +
                             std::strerror(errno));
  try {
    for (std::size_t b = 0; b < buses_.size(); ++b) {
      Bus& bus = *buses_[b];
      bus.socket.emplace(bus.transport->interface);
      bus.faulted = false;
      bus.cycle_sent = false;
      epoll_event event{};
      event.events = EPOLLIN;
      event.data.u64 = b;
      if (::epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, bus.socket->fd(), &event) < 0)
        throw CanSocketError("CAN interface '" + bus.transport->interface +
                             "': epoll_ctl: " + std::strerror(errno));
      // CANopen nodes must be operational before PDOs flow (also to read their positions).
      send_control(bus, bus.cia402.start_frames());
      flush(bus);
    }
  } catch (...) {
    for (auto& bus : buses_) bus->socket.reset();
    ::close(epoll_fd_);
    epoll_fd_ = -1;
    throw;
  }
}

void SocketCanBackend::close() {
  if (epoll_fd_ < 0) return;
  // Leave the drives switched off; best effort, the bus may be gone.
  for (auto& bus : buses_) {
    if (!bus->socket) continue;
    try {
      bus->queue.drop_latest();
      send_power(*bus, can_driver::disarm_frames, Cia402Master::Goal::disabled);
    } catch (const CanSocketError&) {
    }
    bus->socket.reset();
  }
  ::close(epoll_fd_);
  epoll_fd_ = -1;
}

void SocketCanBackend::flush(Bus& bus) {
  if (!bus.socket) return;
  std::size_t full = 0;
  statistics_.frames_sent += bus.queue.flush([&](const codec::CanFrame& frame) {
    const SendStatus status = bus.socket->send(frame);
    if (status == SendStatus::queue_full) ++full;
    return status;
  });
  statistics_.tx_queue_full += full;
  // EAGAIN clears when the socket becomes writable; ENOBUFS only by retrying (service()).
  const bool backlog = !bus.queue.empty();
  if (backlog != bus.wants_writable) {
    epoll_event event{};
    event.events = EPOLLIN | (backlog ? EPOLLOUT : 0u);
    for (std::size_t b = 0; b < buses_.size(); ++b)
      if (buses_[b].get() == &bus) event.data.u64 = b;
    if (::epoll_ctl(epoll_fd_, EPOLL_CTL_MOD, bus.socket->fd(), &event) == 0)
      bus.wants_writable = backlog;
  }
}

void SocketCanBackend::send_control(Bus& bus, const std::vector<codec::CanFrame>& frames) {
  for (const codec::CanFrame& frame : frames) bus.queue.push_control(frame);
}

void SocketCanBackend::send_power(Bus& bus, PowerFrames frames,
                                  codec::cia402::PowerStateMachine::Goal goal) {
  for (std::size_t index : bus.actuators)
    if (can_driver::speaks(config_.actuators[index].protocol))
      send_control(bus, frames(config_.actuators[index]));
  // CiA 402 drives get one cycle toward the goal now (as control frames, so nothing can drop
  // it) and walk on over the following cycles, holding position.
  bus.cia402.set_goal(goal);
  send_control(bus, bus.cia402.cycle({}));
  bus.cycle_sent = !bus.cia402.empty();
  flush(bus);
}

void SocketCanBackend::put_cycle(Bus& bus, const std::vector<codec::CanFrame>& frames) {
  // RPDOs go into their nodes' setpoint slots, SYNC into the last slot; the RPDO slots are
  // flushed first so the SYNC follows them (under a full TX queue the order is not kept: a
  // drive then applies its RPDO on the next SYNC).
  std::size_t rpdo = 0;
  for (std::size_t slot = 0; slot < bus.actuators.size() && rpdo + 1 < frames.size(); ++slot)
    if (config_.actuators[bus.actuators[slot]].protocol == Protocol::cia402)
      bus.queue.put_latest(slot, frames[rpdo++]);
  flush(bus);
  bus.queue.put_latest(2 * bus.actuators.size(), frames.back());
  bus.cycle_sent = true;
}

void SocketCanBackend::arm() {
  require_open("arm");
  for (auto& bus : buses_) {
    if (bus->faulted) {
      report_fault({BackendFault::kWholeRig, "CAN interface '" + bus->transport->interface +
                                                 "': not arming a faulted bus (reopen it)"});
      continue;
    }
    // CiA 402 drives walk 0x06 -> 0x07 -> 0x0F.
    send_power(*bus, can_driver::arm_frames, Cia402Master::Goal::operation_enabled);
  }
}

void SocketCanBackend::disarm() {
  require_open("disarm");
  for (auto& bus : buses_) {
    bus->queue.drop_latest();
    send_power(*bus, can_driver::disarm_frames, Cia402Master::Goal::disabled);
  }
}

void SocketCanBackend::estop() {
  require_open("estop");
  for (auto& bus : buses_) {
    // Stale motion must never follow a stop, and the stop goes ahead of anything queued.
    bus->queue.drop_latest();
    // CiA 402: controlword 0x02 (quick stop).
    send_power(*bus, can_driver::estop_frames, Cia402Master::Goal::quick_stop);
  }
}

void SocketCanBackend::send_setpoints(std::span<const ActuatorSetpoint> setpoints) {
  require_open("send_setpoints");
  if (setpoints.size() != config_.actuators.size())
    throw std::invalid_argument("socketcan backend: got " + std::to_string(setpoints.size()) +
                                " setpoints for " + std::to_string(config_.actuators.size()) +
                                " actuators");
  for (auto& bus : buses_) {
    if (bus->faulted) continue;  // stopped: the fault was reported when it happened
    const std::uint64_t before = bus->queue.superseded();
    for (std::size_t slot = 0; slot < bus->actuators.size(); ++slot) {
      const std::size_t index = bus->actuators[slot];
      if (can_driver::speaks(config_.actuators[index].protocol))
        bus->queue.put_latest(
            slot, can_driver::setpoint_frame(config_, config_.actuators[index], setpoints[index]));
    }
    if (!bus->cia402.empty()) put_cycle(*bus, bus->cia402.cycle(setpoints));
    statistics_.setpoints_superseded += bus->queue.superseded() - before;
    flush(*bus);
  }
}

void SocketCanBackend::drain(Bus& bus) {
  if (!bus.socket) return;
  while (auto received = bus.socket->receive()) {
    ++statistics_.frames_received;
    if (received->kind == ReceivedFrame::Kind::error) {
      ++statistics_.error_frames;
      const CanErrorReport report = decode_error_frame(received->raw_id, received->error_data);
      report_fault({BackendFault::kWholeRig, "CAN interface '" + bus.transport->interface +
                                                 "': " + report.description +
                                                 (report.fatal ? " (motion stopped)" : "")});
      if (report.fatal) {
        bus.faulted = true;
        bus.queue.drop_latest();
      }
      continue;
    }
    if (received->kind != ReceivedFrame::Kind::data) continue;
    if (auto index = bus.cia402.receive(received->frame, feedback_)) {
      feedback_time_[*index] = received->kernel_time;
      continue;
    }
    for (std::size_t index : bus.actuators) {
      const ActuatorConfig& actuator = config_.actuators[index];
      if (!can_driver::speaks(actuator.protocol)) continue;
      auto update = can_driver::decode_feedback(config_, actuator, received->frame);
      if (!update) continue;
      can_driver::merge(feedback_[index], *update);
      // MIT replies carry no enable state: a motor answering is one in motor mode.
      if (actuator.protocol == Protocol::mit) feedback_[index].enabled = true;
      feedback_time_[index] = received->kernel_time;
    }
  }
}

void SocketCanBackend::service(std::chrono::milliseconds timeout) {
  require_open("service");
  epoll_event events[8];
  const int ready = ::epoll_wait(epoll_fd_, events, 8, static_cast<int>(timeout.count()));
  if (ready < 0 && errno != EINTR)
    throw std::runtime_error(std::string("socketcan backend: epoll_wait: ") + std::strerror(errno));
  for (auto& bus : buses_) {
    drain(*bus);
    if (!bus->queue.empty()) flush(*bus);
  }
}

std::vector<ActuatorFeedback> SocketCanBackend::read_feedback() {
  require_open("read_feedback");
  for (auto& bus : buses_) {
    drain(*bus);
    if (bus->faulted) continue;
    for (std::size_t slot = 0; slot < bus->actuators.size(); ++slot)
      if (can_driver::speaks(config_.actuators[bus->actuators[slot]].protocol))
        for (const codec::CanFrame& frame :
             can_driver::feedback_request_frames(config_.actuators[bus->actuators[slot]]))
          bus->queue.put_latest(bus->actuators.size() + slot, frame);
    // CiA 402 drives report on SYNC: without a cycle since the last call, send a holding one
    // (it also moves the power state machine on while arming).
    if (!bus->cia402.empty() && !bus->cycle_sent) put_cycle(*bus, bus->cia402.cycle({}));
    bus->cycle_sent = false;
    flush(*bus);
  }
  report_device_errors(config_, feedback_);
  return feedback_;
}

BackendStatistics SocketCanBackend::statistics() const { return statistics_; }

std::string SocketCanBackend::statistics_text() const {
  return "frames sent " + std::to_string(statistics_.frames_sent) + ", received " +
         std::to_string(statistics_.frames_received) + ", error frames " +
         std::to_string(statistics_.error_frames) + ", tx-queue-full " +
         std::to_string(statistics_.tx_queue_full) + ", superseded " +
         std::to_string(statistics_.setpoints_superseded);
}

std::chrono::nanoseconds SocketCanBackend::last_feedback_time(std::size_t actuator) const {
  return feedback_time_.at(actuator);
}

}  // namespace mocap::rig::socketcan
