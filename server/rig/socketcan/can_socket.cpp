#include "mocap/rig/socketcan/can_socket.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <utility>

#include "mocap/rig/socketcan/can_error.hpp"

namespace mocap::rig::socketcan {

namespace {

std::string errno_text(int error_number) {
  return std::string(std::strerror(error_number)) + " (errno " + std::to_string(error_number) + ")";
}

ifreq request_for(const std::string& interface) {
  ifreq request{};
  std::strncpy(request.ifr_name, interface.c_str(), IFNAMSIZ - 1);
  return request;
}

}  // namespace

void CanSocket::fail(const std::string& what, int error_number) const {
  throw CanSocketError("CAN interface '" + interface_ + "': " + what +
                       (error_number != 0 ? ": " + errno_text(error_number) : std::string()));
}

CanSocket::CanSocket(std::string interface) : interface_(std::move(interface)) {
  if (interface_.empty() || interface_.size() >= IFNAMSIZ)
    fail("invalid interface name (1.." + std::to_string(IFNAMSIZ - 1) + " characters)", 0);
  const unsigned index = if_nametoindex(interface_.c_str());
  if (index == 0) fail("no such interface", errno);

  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int error_number = errno;
    fail(error_number == EAFNOSUPPORT || error_number == EPROTONOSUPPORT
             ? "the kernel has no SocketCAN CAN_RAW support (modprobe can-raw)"
             : "cannot create a CAN_RAW socket",
         error_number);
  }
  try {
    ifreq request = request_for(interface_);
    if (::ioctl(fd_, SIOCGIFHWADDR, &request) < 0) fail("cannot read the link type", errno);
    if (request.ifr_hwaddr.sa_family != ARPHRD_CAN)
      fail("not a CAN interface (link type " + std::to_string(request.ifr_hwaddr.sa_family) +
               ", expected " + std::to_string(ARPHRD_CAN) + ")",
           0);
    request = request_for(interface_);
    if (::ioctl(fd_, SIOCGIFFLAGS, &request) < 0) fail("cannot read the link flags", errno);
    if ((request.ifr_flags & IFF_UP) == 0)
      fail("interface is down (ip link set " + interface_ + " up)", 0);
    request = request_for(interface_);
    if (::ioctl(fd_, SIOCGIFMTU, &request) < 0) fail("cannot read the MTU", errno);
    mtu_ = request.ifr_mtu;
    // Only an FD-capable interface may be asked for FD frames; a classic one would refuse.
    fd_capable_ = mtu_ == static_cast<int>(CANFD_MTU);
    if (fd_capable_) {
      const int enable = 1;
      if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &enable, sizeof enable) < 0)
        fail("cannot enable CAN FD frames", errno);
    }
    const can_err_mask_t error_mask = subscribed_error_classes();
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof error_mask) < 0)
      fail("cannot set the error-frame filter", errno);
    const int enable = 1;
    if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &enable, sizeof enable) < 0)
      fail("cannot enable kernel timestamps", errno);

    sockaddr_can address{};
    address.can_family = AF_CAN;
    address.can_ifindex = static_cast<int>(index);
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) < 0)
      fail("cannot bind", errno);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

CanSocket::~CanSocket() {
  if (fd_ >= 0) ::close(fd_);
}

CanSocket::CanSocket(CanSocket&& other) noexcept
    : interface_(std::move(other.interface_)),
      fd_(std::exchange(other.fd_, -1)),
      mtu_(other.mtu_),
      fd_capable_(other.fd_capable_) {}

CanSocket& CanSocket::operator=(CanSocket&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    interface_ = std::move(other.interface_);
    fd_ = std::exchange(other.fd_, -1);
    mtu_ = other.mtu_;
    fd_capable_ = other.fd_capable_;
  }
  return *this;
}

SendStatus CanSocket::send(const codec::CanFrame& frame) {
  can_frame raw{};
  raw.can_id = (frame.id & CAN_SFF_MASK) | (frame.remote ? CAN_RTR_FLAG : 0u);
  raw.len = frame.length;
  std::memcpy(raw.data, frame.data.data(), frame.length);
  for (;;) {
    const ssize_t written = ::write(fd_, &raw, sizeof raw);
    if (written == static_cast<ssize_t>(sizeof raw)) return SendStatus::sent;
    if (written >= 0) fail("short write of a CAN frame", 0);
    const int error_number = errno;
    if (error_number == EINTR) continue;
    // ENOBUFS: the interface queue is full; EAGAIN: the socket send buffer is.
    if (error_number == ENOBUFS || error_number == EAGAIN) return SendStatus::queue_full;
    if (error_number == ENETDOWN) fail("interface went down", error_number);
    fail("cannot send a CAN frame", error_number);
  }
}

std::optional<ReceivedFrame> CanSocket::receive() {
  canfd_frame raw{};
  iovec vector{&raw, sizeof raw};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
  msghdr message{};
  message.msg_iov = &vector;
  message.msg_iovlen = 1;
  message.msg_control = control;
  message.msg_controllen = sizeof control;
  ssize_t size = 0;
  for (;;) {
    size = ::recvmsg(fd_, &message, 0);
    if (size >= 0) break;
    const int error_number = errno;
    if (error_number == EINTR) continue;
    if (error_number == EAGAIN) return std::nullopt;
    if (error_number == ENETDOWN) fail("interface went down", error_number);
    fail("cannot receive a CAN frame", error_number);
  }
  ReceivedFrame received;
  if (size == static_cast<ssize_t>(CANFD_MTU)) {
    received.fd = true;
  } else if (size != static_cast<ssize_t>(CAN_MTU)) {
    fail("received a CAN frame of unexpected size " + std::to_string(size), 0);
  }
  for (cmsghdr* header = CMSG_FIRSTHDR(&message); header != nullptr;
       header = CMSG_NXTHDR(&message, header)) {
    if (header->cmsg_level == SOL_SOCKET && header->cmsg_type == SCM_TIMESTAMPNS) {
      timespec stamp{};
      std::memcpy(&stamp, CMSG_DATA(header), sizeof stamp);
      received.kernel_time =
          std::chrono::seconds(stamp.tv_sec) + std::chrono::nanoseconds(stamp.tv_nsec);
    }
  }
  received.raw_id = raw.can_id;
  if (raw.can_id & CAN_ERR_FLAG) {
    received.kind = ReceivedFrame::Kind::error;
    std::memcpy(received.error_data.data(), raw.data, received.error_data.size());
    return received;
  }
  if ((raw.can_id & CAN_EFF_FLAG) || raw.len > 8) {
    received.kind = ReceivedFrame::Kind::unsupported;
    return received;
  }
  received.frame.id = raw.can_id & CAN_SFF_MASK;
  received.frame.remote = (raw.can_id & CAN_RTR_FLAG) != 0;
  received.frame.length = raw.len;
  std::memcpy(received.frame.data.data(), raw.data, raw.len);
  return received;
}

}  // namespace mocap::rig::socketcan
