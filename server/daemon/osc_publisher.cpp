#include "osc_publisher.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include <fmt/format.h>
#include <lo/lo.h>
#include <spdlog/spdlog.h>

#include "config.hpp"
#include "mocap/net/endpoint.hpp"
#include "osc_config.hpp"
#include "pose_service.hpp"
#include "timed_output.hpp"

namespace mocap::daemon {
namespace {

using Clock = TimedOutputLoop::Clock;

// Seconds from the NTP epoch (1900) to the Unix epoch (1970): OSC timetags count from 1900.
constexpr std::uint64_t kNtpUnixOffset_s = 2208988800u;
// The largest UDP payload (IPv4: 65535 - 20 IP - 8 UDP bytes); a bundle must fit in one.
constexpr std::size_t kMaxDatagramBytes = 65507;
// A TCP receiver that falls behind: frames kept for it beyond what the socket takes.
constexpr std::size_t kTcpPendingFrames = 4;
constexpr auto kTcpRetryInterval = std::chrono::seconds(1);

// 64-bit NTP fixed point (32.32) of a system_clock time: what an OSC timetag holds.
std::uint64_t ntp_fixed(std::chrono::system_clock::time_point when) {
  const auto since_epoch =
      std::chrono::duration_cast<std::chrono::nanoseconds>(when.time_since_epoch()).count();
  const auto seconds = static_cast<std::uint64_t>(since_epoch / 1000000000);
  const auto nanos = static_cast<std::uint64_t>(since_epoch % 1000000000);
  return ((seconds + kNtpUnixOffset_s) << 32) + (nanos << 32) / 1000000000u;
}

void put_u32(std::byte* at, std::uint32_t value) {
  const std::uint32_t big = htonl(value);
  std::memcpy(at, &big, sizeof big);
}

// The bundle of one output, laid out once by liblo: every message's address and type tags are
// fixed, only the timetag and the float arguments change per tick, and those are written in
// place at the offsets found here. With TCP the frame starts with OSC 1.0's stream framing, the
// bundle's byte count as a big-endian int32.
class BundleFrame {
 public:
  struct Message {
    std::string address;
    std::size_t floats = 0;
  };

  BundleFrame(const std::vector<Message>& messages, bool length_prefixed) {
    const std::size_t head = length_prefixed ? 4 : 0;
    // LO_TT_IMMEDIATE spelled out: the macro is a C compound literal, which C++ lacks.
    const lo_timetag immediate{0U, 1U};
    lo_bundle bundle = lo_bundle_new(immediate);
    if (!bundle) throw std::bad_alloc();
    float marker = 1.0f;  // each argument gets its own value, to find it in the bytes below
    std::vector<std::size_t> message_bytes;
    for (const Message& message : messages) {
      lo_message m = lo_message_new();
      if (!m) throw std::bad_alloc();
      for (std::size_t k = 0; k < message.floats; ++k) lo_message_add_float(m, marker++);
      message_bytes.push_back(lo_message_length(m, message.address.c_str()));
      lo_bundle_add_message(bundle, message.address.c_str(), m);
    }
    const std::size_t bundle_bytes = lo_bundle_length(bundle);
    bytes_.resize(head + bundle_bytes);
    std::size_t written = bundle_bytes;
    const bool serialised = lo_bundle_serialise(bundle, bytes_.data() + head, &written) != nullptr;
    lo_bundle_free_recursive(bundle);
    if (!serialised || written != bundle_bytes)
      throw std::runtime_error("liblo could not serialise the OSC bundle");
    if (length_prefixed) put_u32(bytes_.data(), static_cast<std::uint32_t>(bundle_bytes));
    // "#bundle\0", the timetag, then per message its int32 size and the message, whose float
    // arguments are its last 4 x floats bytes.
    timetag_offset_ = head + 8;
    std::size_t at = head + 16;
    for (std::size_t i = 0; i < messages.size(); ++i) {
      const std::size_t first = at + 4 + message_bytes[i] - 4 * messages[i].floats;
      for (std::size_t k = 0; k < messages[i].floats; ++k) float_offsets_.push_back(first + 4 * k);
      at += 4 + message_bytes[i];
    }
    if (at != bytes_.size()) throw std::logic_error("OSC bundle layout: sizes do not add up");
    for (std::size_t k = 0; k < float_offsets_.size(); ++k) {
      std::uint32_t big = 0;
      std::memcpy(&big, bytes_.data() + float_offsets_[k], sizeof big);
      if (std::bit_cast<float>(ntohl(big)) != static_cast<float>(k + 1))
        throw std::logic_error("OSC bundle layout: an argument is not where it was expected");
    }
  }

  std::size_t size() const noexcept { return bytes_.size(); }
  std::size_t float_count() const noexcept { return float_offsets_.size(); }
  const std::byte* data() const noexcept { return bytes_.data(); }

  void set_timetag(std::uint64_t ntp) {
    put_u32(bytes_.data() + timetag_offset_, static_cast<std::uint32_t>(ntp >> 32));
    put_u32(bytes_.data() + timetag_offset_ + 4, static_cast<std::uint32_t>(ntp));
  }
  void set_float(std::size_t index, double value) {
    put_u32(bytes_.data() + float_offsets_[index],
            std::bit_cast<std::uint32_t>(static_cast<float>(value)));
  }

 private:
  std::vector<std::byte> bytes_;
  std::size_t timetag_offset_ = 0;
  std::vector<std::size_t> float_offsets_;
};

struct ResolvedTarget {
  sockaddr_storage address{};
  socklen_t length = 0;
  int family = AF_INET;
};

ResolvedTarget resolve_target(const OscSettings& settings, bool tcp) {
  const net::Endpoint endpoint = net::parse_endpoint(settings.target, net::Role::connect);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = tcp ? SOCK_STREAM : SOCK_DGRAM;
  addrinfo* found = nullptr;
  const std::string port = std::to_string(endpoint.port);
  const int status = ::getaddrinfo(endpoint.host.c_str(), port.c_str(), &hints, &found);
  if (status != 0 || found == nullptr)
    throw ConfigError(fmt::format("{}: cannot resolve host \"{}\": {}", settings.target_origin,
                                  printable_text(endpoint.host),
                                  status != 0 ? ::gai_strerror(status) : "no address"));
  ResolvedTarget target;
  std::memcpy(&target.address, found->ai_addr, found->ai_addrlen);
  target.length = found->ai_addrlen;
  target.family = found->ai_family;
  ::freeaddrinfo(found);
  return target;
}

}  // namespace

class OscOutput {
 public:
  OscOutput(const OscSettings& settings, std::size_t index, const ClipSet& clips,
            ServerStats& stats)
      : settings_(settings),
        index_(index),
        stats_(stats),
        tcp_(settings.protocol == "tcp"),
        target_(resolve_target(settings, tcp_)),
        sampler_(make_sampler(settings, clips)),
        frame_(messages(settings), tcp_),
        loop_(settings.rate_hz, stats.osc_slots_skipped) {
    values_.resize(sampler_.values_per_pose());
    map_values();
    const std::size_t bundle_bytes = frame_.size() - (tcp_ ? 4 : 0);
    if (!tcp_ && bundle_bytes > kMaxDatagramBytes)
      throw ConfigError(fmt::format(
          "{}: the bundle for {} bone(s) is {} bytes, more than one UDP datagram holds ({}); "
          "list fewer bones, a shorter prefix, or use protocol = \"tcp\"",
          settings.bones_origin, sampler_.layout().bones.size(), bundle_bytes, kMaxDatagramBytes));
    if (tcp_) {
      pending_.reserve(kTcpPendingFrames * frame_.size());
    } else {
      open_udp();
    }
  }

  ~OscOutput() {
    stop();
    close_socket();
  }

  void start() {
    loop_.start(fmt::format("mocapd-osc-{}", index_),
                [this](const TimedOutputLoop::Tick& tick) { return send_slot(tick); });
    spdlog::info("osc[{}]: clip \"{}\" ({}, {}, {} bone(s)) at {} Hz to {} over {}", index_,
                 sampler_.clip().name, settings_.mode, settings_.kind,
                 sampler_.layout().bones.size(), settings_.rate_hz, settings_.target,
                 settings_.protocol);
  }

  void stop() { loop_.stop(); }

 private:
  static LayoutSampler make_sampler(const OscSettings& settings, const ClipSet& clips) {
    std::shared_ptr<const motion::Clip> clip =
        output_clip(clips, settings.clip, settings.clip_origin);
    if (const std::string problem = osc_address_part_problem(clip->name); !problem.empty())
      throw ConfigError(fmt::format("{}: clip \"{}\" cannot be part of an OSC address: its name {}",
                                    settings.clip_origin, printable_text(clip->name), problem));
    const protocol::QueryMode mode = output_mode(settings.mode);
    const protocol::PoseKind kind = settings.kind == "dof_values"
                                        ? protocol::PoseKind::dof_values
                                        : protocol::PoseKind::world_transforms;
    const motion::Skeleton& skeleton = clip->skeleton;
    std::vector<std::uint16_t> bones;
    if (settings.bones.empty()) {
      for (std::size_t b = 0; b < skeleton.bone_count(); ++b)
        if (kind != protocol::PoseKind::dof_values || skeleton.bone(b).channel_count > 0)
          bones.push_back(static_cast<std::uint16_t>(b));
    } else {
      for (std::size_t i = 0; i < settings.bones.size(); ++i) {
        const std::string& name = settings.bones[i];
        const int bone = skeleton.find_bone(name);
        if (bone < 0)
          throw ConfigError(fmt::format("{}[{}]: clip \"{}\" has no bone named \"{}\"",
                                        settings.bones_origin, i, clip->name,
                                        printable_text(name)));
        if (kind == protocol::PoseKind::dof_values && skeleton.bone(bone).channel_count == 0)
          throw ConfigError(fmt::format(
              "{}[{}]: bone \"{}\" of clip \"{}\" has no dofs, so kind \"dof_values\" has "
              "nothing to send for it",
              settings.bones_origin, i, name, clip->name));
        bones.push_back(static_cast<std::uint16_t>(bone));
      }
    }
    for (const std::uint16_t bone : bones) {
      const std::string& name = skeleton.bone_name(bone);
      if (const std::string problem = osc_address_part_problem(name); !problem.empty())
        throw ConfigError(
            fmt::format("{}: bone \"{}\" of clip \"{}\" cannot be part of an OSC "
                        "address: its name {}",
                        settings.bones_origin, printable_text(name), clip->name, problem));
      if (name == "time")
        throw ConfigError(fmt::format(
            "{}: clip \"{}\" has a bone named \"time\", whose address would be the clip time's; "
            "leave it out with `bones`",
            settings.bones_origin, clip->name));
    }
    return output_sampler(std::move(clip), mode, kind, false, bones, "osc", settings.mode_origin,
                          settings.bones_origin);
  }

  std::vector<BundleFrame::Message> messages(const OscSettings& settings) const {
    const std::string base =
        (settings.prefix.empty() ? "" : "/" + settings.prefix) + "/" + sampler_.clip().name + "/";
    std::vector<BundleFrame::Message> list;
    const protocol::PoseLayout& layout = sampler_.layout();
    for (std::size_t slot = 0; slot < layout.bones.size(); ++slot)
      list.push_back({base + sampler_.clip().skeleton.bone_name(layout.bones[slot]),
                      layout.values_per_bone[slot]});
    list.push_back({base + "time", 1});
    return list;
  }

  // Which sampled value each float of the bundle carries. world_transforms: the sampler's
  // (qx qy qz qw x y z) per bone goes out as x y z qx qy qz qw; dof_values: as sampled.
  void map_values() {
    const protocol::PoseLayout& layout = sampler_.layout();
    std::size_t first = 0;
    for (std::size_t slot = 0; slot < layout.bones.size(); ++slot) {
      if (layout.kind == protocol::PoseKind::world_transforms) {
        for (const std::size_t k : {4, 5, 6, 0, 1, 2, 3}) value_of_float_.push_back(first + k);
      } else {
        for (std::size_t k = 0; k < layout.values_per_bone[slot]; ++k)
          value_of_float_.push_back(first + k);
      }
      first += layout.values_per_bone[slot];
    }
    if (value_of_float_.size() + 1 != frame_.float_count())
      throw std::logic_error("OSC bundle layout: argument count differs from the pose's");
  }

  // What the clip time of slot n follows (output_clip_time, timed_output.hpp).
  ClipTiming timing() const {
    return {.rate_hz = settings_.rate_hz,
            .speed = settings_.speed,
            .repeat = settings_.repeat,
            .start_time = settings_.start_time};
  }

  void open_udp() {
    fd_ = ::socket(target_.family, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (fd_ < 0)
      throw std::runtime_error(
          fmt::format("osc[{}]: cannot create a UDP socket: {}", index_, std::strerror(errno)));
    // Connected: the route is checked now, and later sends report ICMP errors (no receiver).
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&target_.address), target_.length) != 0) {
      const int error = errno;
      close_socket();
      throw ConfigError(fmt::format("{}: bundles cannot be sent to \"{}\": {}",
                                    settings_.target_origin, settings_.target,
                                    std::strerror(error)));
    }
  }

  void close_socket() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    tcp_connected_ = false;
    pending_.clear();
  }

  // TCP: a non-blocking connect, checked each tick; a broken connection is retried once a
  // second. Returns whether the socket is connected now.
  bool tcp_ready(Clock::time_point now) {
    if (fd_ >= 0 && tcp_connected_) return true;
    int wait_ms = 0;
    if (fd_ < 0) {
      if (now < next_connect_) return false;
      next_connect_ = now + kTcpRetryInterval;
      fd_ = ::socket(target_.family, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
      if (fd_ < 0) return note_failure(fmt::format("socket: {}", std::strerror(errno)));
      const int one = 1;
      ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      if (::connect(fd_, reinterpret_cast<const sockaddr*>(&target_.address), target_.length) ==
          0) {
        tcp_connected_ = true;
        return true;
      }
      if (errno != EINPROGRESS) {
        const int error = errno;
        close_socket();
        return note_failure(fmt::format("connect: {}", std::strerror(error)));
      }
      // A nearby receiver answers within a fraction of a period: then this bundle goes too.
      wait_ms = std::clamp(static_cast<int>(500.0 * loop_.period_s()), 0, 10);
    }
    pollfd waiting{.fd = fd_, .events = POLLOUT, .revents = 0};
    if (::poll(&waiting, 1, wait_ms) <= 0) return false;  // still connecting
    int error = 0;
    socklen_t length = sizeof error;
    ::getsockopt(fd_, SOL_SOCKET, SO_ERROR, &error, &length);
    if (error != 0) {
      close_socket();
      return note_failure(fmt::format("connect: {}", std::strerror(error)));
    }
    tcp_connected_ = true;
    return true;
  }

  // Sends what is left of earlier frames; false when the socket still holds them back.
  bool flush_pending() {
    while (!pending_.empty()) {
      const ssize_t n = ::send(fd_, pending_.data(), pending_.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return false;
      if (n <= 0) {
        const int error = n < 0 ? errno : ECONNRESET;
        close_socket();
        return note_failure(fmt::format("send: {}", std::strerror(error)));
      }
      pending_.erase(pending_.begin(), pending_.begin() + n);
    }
    return true;
  }

  // Hands the frame to the socket without waiting. False (and counted) when it is not sent.
  bool send_frame(Clock::time_point now) {
    if (!tcp_) {
      for (;;) {
        const ssize_t n = ::send(fd_, frame_.data(), frame_.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
        if (n == static_cast<ssize_t>(frame_.size())) return true;
        if (n < 0 && errno == EINTR) continue;
        return note_failure(n < 0 ? fmt::format("send: {}", std::strerror(errno))
                                  : std::string("send: datagram cut short"));
      }
    }
    if (!tcp_ready(now)) return false;
    if (!flush_pending() && pending_.size() + frame_.size() > pending_.capacity())
      return note_failure("the receiver is not reading (its connection is full)");
    if (fd_ < 0) return false;
    std::size_t sent = 0;
    if (pending_.empty()) {
      const ssize_t n = ::send(fd_, frame_.data(), frame_.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
        const int error = errno;
        close_socket();
        return note_failure(fmt::format("send: {}", std::strerror(error)));
      }
      sent = n > 0 ? static_cast<std::size_t>(n) : 0;
    }
    // The rest goes after the next flush: a stream must never carry half a frame.
    pending_.insert(pending_.end(), frame_.data() + sent, frame_.data() + frame_.size());
    return true;
  }

  // Logs the first failure of a run of them; the bundle is counted by count_sent.
  bool note_failure(const std::string& reason) {
    if (!failing_)
      spdlog::warn(
          "osc[{}]: sending to {} over {} fails: {}; bundles are counted as send errors "
          "until it works again",
          index_, settings_.target, settings_.protocol, reason);
    failing_ = true;
    return false;
  }

  void count_sent(bool sent) {
    if (!sent) {
      ++stats_.osc_send_errors;
      ++not_sent_;
      return;
    }
    if (failing_)
      spdlog::info("osc[{}]: sending to {} again, after {} bundle(s) not sent", index_,
                   settings_.target, not_sent_);
    failing_ = false;
    not_sent_ = 0;
    ++stats_.osc_bundles_sent;
    stats_.osc_messages_sent += sampler_.layout().bones.size() + 1;
  }

  // Samples and sends slot n. False when the pose is not finite: the output stops.
  bool send_slot(const TimedOutputLoop::Tick& tick) {
    const std::uint64_t slot = tick.slot;
    const double clip_time = sampler_.sample(output_clip_time(timing(), sampler_, slot), values_);
    if (const std::size_t bad = first_non_finite(values_); bad != values_.size()) {
      spdlog::error("osc[{}]: {}; the output stops", index_,
                    describe_non_finite_pose(sampler_, clip_time, bad, values_[bad]));
      return false;
    }
    // The pose time: the wall-clock time of slot 0 plus n / rate, in NTP fixed point.
    frame_.set_timetag(
        ntp_fixed(tick.start_wall) +
        static_cast<std::uint64_t>(std::llround(static_cast<long double>(slot) * 4294967296.0L /
                                                static_cast<long double>(settings_.rate_hz))));
    for (std::size_t k = 0; k < value_of_float_.size(); ++k)
      frame_.set_float(k, values_[value_of_float_[k]]);
    frame_.set_float(value_of_float_.size(), clip_time);
    count_sent(send_frame(tick.now));
    return true;
  }

  OscSettings settings_;
  std::size_t index_;
  ServerStats& stats_;
  bool tcp_;
  ResolvedTarget target_;
  LayoutSampler sampler_;
  BundleFrame frame_;
  std::vector<double> values_;
  std::vector<std::size_t> value_of_float_;  // per bundle float but the last (the clip time)

  int fd_ = -1;
  bool tcp_connected_ = false;
  Clock::time_point next_connect_{};
  std::vector<std::byte> pending_;  // TCP: bytes of frames the socket did not take yet
  bool failing_ = false;            // the last bundle was not sent (its reason was logged)
  std::uint64_t not_sent_ = 0;      // bundles not sent since the last one that was
  TimedOutputLoop loop_;            // last: its thread stops before the members it uses go
};

OscPublishers::OscPublishers(const std::vector<OscSettings>& settings, const ClipStore& clips,
                             ServerStats& stats) {
  const auto set = clips.load();
  for (std::size_t i = 0; i < settings.size(); ++i)
    outputs_.push_back(std::make_unique<OscOutput>(settings[i], i, *set, stats));
  stats.osc_outputs = outputs_.size();
}

OscPublishers::~OscPublishers() { stop(); }

void OscPublishers::start() {
  for (auto& output : outputs_) output->start();
}

void OscPublishers::stop() {
  for (auto& output : outputs_) output->stop();
}

}  // namespace mocap::daemon
