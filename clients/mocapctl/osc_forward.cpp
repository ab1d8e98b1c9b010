#include "osc_forward.hpp"

#include <netdb.h>
#include <sys/socket.h>

#include <array>
#include <span>
#include <vector>

#include <lo/lo.h>

#include "command.hpp"
#include "mocap/net/endpoint.hpp"

namespace mocap::ctl {
namespace {

// Seconds from the NTP epoch (1900, OSC timetags) to the Unix epoch.
constexpr std::uint64_t kNtpUnixOffset_s = 2208988800u;

lo_timetag timetag_of(std::int64_t wall_ns) {
  const auto ns = static_cast<std::uint64_t>(wall_ns);
  return {static_cast<std::uint32_t>(ns / 1000000000u + kNtpUnixOffset_s),
          static_cast<std::uint32_t>(((ns % 1000000000u) << 32) / 1000000000u)};
}

// The protocol's value order of one bone block (SPEC 4.2) rearranged to the OSC order.
void add_block(lo_message message, protocol::PoseKind kind, std::span<const double> block) {
  static constexpr std::array<std::size_t, 7> kWorldOrder{4, 5, 6, 0, 1, 2, 3};
  if (kind == protocol::PoseKind::world_transforms && block.size() == kWorldOrder.size()) {
    for (const std::size_t k : kWorldOrder)
      lo_message_add_float(message, static_cast<float>(block[k]));
    return;
  }
  for (const double value : block) lo_message_add_float(message, static_cast<float>(value));
}

}  // namespace

struct OscForward::Address {
  lo_address handle = nullptr;
  ~Address() {
    if (handle) lo_address_free(handle);
  }
};

OscForward::OscForward(const std::string& target, const std::string& prefix,
                       const std::string& clip, const protocol::Skeleton& skeleton)
    : address_(std::make_unique<Address>()),
      base_((prefix.empty() ? "" : "/" + prefix) + "/" + clip + "/"),
      skeleton_(skeleton) {
  net::Endpoint endpoint;
  try {
    endpoint = net::parse_endpoint(target, net::Role::connect);
  } catch (const net::EndpointError& e) {
    throw UsageError("--osc '" + target + "': " + e.what());
  }
  if (endpoint.kind != net::Endpoint::Kind::tcp)
    throw UsageError("--osc '" + target + "': OSC goes to HOST:PORT or [IPV6]:PORT over UDP");
  address_->handle = lo_address_new_with_proto(LO_UDP, endpoint.host.c_str(),
                                               std::to_string(endpoint.port).c_str());
  if (!address_->handle) throw UsageError("--osc '" + target + "': liblo refused the address");
  // liblo looks the host up at the first send: look it up now, so a bad name is a usage error.
  addrinfo hints{};
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  const int status = ::getaddrinfo(endpoint.host.c_str(), nullptr, &hints, &found);
  if (found) ::freeaddrinfo(found);
  if (status != 0)
    throw UsageError("--osc '" + target + "': cannot resolve host '" + endpoint.host +
                     "': " + ::gai_strerror(status));
}

OscForward::~OscForward() = default;

std::string OscForward::last_error() const {
  const char* text = lo_address_errstr(address_->handle);
  return text ? text : "unknown error";
}

bool OscForward::send(const protocol::Pose& pose, std::int64_t wall_ns) {
  lo_bundle bundle = lo_bundle_new(timetag_of(wall_ns));
  const protocol::PoseLayout& layout = pose.layout;
  std::size_t first = 0;
  std::vector<std::string> addresses;  // liblo keeps the pointers until the bundle is freed
  addresses.reserve(layout.bones.size() + 1);
  for (std::size_t slot = 0; slot < layout.bones.size(); ++slot) {
    const std::size_t count = layout.values_per_bone[slot];
    const std::size_t own = layout.velocities ? count / 2 : count;
    const std::span<const double> block(pose.values.data() + first, count);
    lo_message message = lo_message_new();
    add_block(message, layout.kind, block.first(own));
    if (layout.velocities) add_block(message, layout.kind, block.subspan(own));
    const std::uint16_t bone = layout.bones[slot];
    addresses.push_back(base_ + (bone < skeleton_.bones.size() ? skeleton_.bones[bone].name
                                                               : std::to_string(bone)));
    lo_bundle_add_message(bundle, addresses.back().c_str(), message);
    first += count;
  }
  lo_message time = lo_message_new();
  lo_message_add_float(time, static_cast<float>(pose.clip_time));
  addresses.push_back(base_ + "time");
  lo_bundle_add_message(bundle, addresses.back().c_str(), time);
  const bool ok = lo_send_bundle(address_->handle, bundle) >= 0;
  lo_bundle_free_recursive(bundle);
  ++(ok ? sent_ : errors_);
  return ok;
}

}  // namespace mocap::ctl
