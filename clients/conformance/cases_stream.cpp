// Cases for SUBSCRIBE / POSE / UNSUBSCRIBE and TIME (SPEC.md 5.10 - 5.16): rate, clocks and
// counters of a stream (catch_up ones too), its end, and the slow-consumer rule.

#include <algorithm>
#include <cmath>
#include <thread>

#include "suite.hpp"

namespace mocap::conformance {
namespace {

using protocol::PoseKind;
using protocol::QueryMode;
using Clock = std::chrono::steady_clock;

// A stream that never ends on its own: loop mode if the clip has a loop, else raw + repeat.
protocol::Subscribe endless(const protocol::ClipInfo& clip, double rate_hz, PoseKind kind) {
  const QueryMode mode = clip.loop.has_loop ? QueryMode::loop : QueryMode::raw;
  return {clip.name, mode, kind, false, true, rate_hz, 0.0, 1.0, {}};
}

struct Stream {
  std::uint32_t request_id = 0;
  protocol::Subscribed subscribed;
  std::vector<protocol::Pose> frames;
  std::optional<protocol::Unsubscribed> ended;
};

Stream subscribe(Connection& connection, const protocol::Subscribe& request) {
  Stream stream;
  stream.request_id = connection.send(request);
  const protocol::Message reply = connection.next_reply("SUBSCRIBE");
  require(reply.request_id == stream.request_id,
          "SUBSCRIBE answered with request id " + std::to_string(reply.request_id));
  stream.subscribed =
      require_body<protocol::Subscribed>(reply, "SUBSCRIBE must be answered with SUBSCRIBED");
  require(stream.subscribed.subscription_id != 0, "SUBSCRIBED.subscription_id is 0 (SPEC 5.11)");
  return stream;
}

// Files one message of `stream`; anything else on the connection is a failure.
void file(Stream& stream, const protocol::Message& message) {
  if (const auto* pose = std::get_if<protocol::Pose>(&message.body)) {
    require(!stream.ended, "POSE after UNSUBSCRIBED (SPEC 5.13: none arrive after it)");
    require(pose->subscription_id == stream.subscribed.subscription_id,
            "POSE for subscription " + std::to_string(pose->subscription_id) + ", expected " +
                std::to_string(stream.subscribed.subscription_id));
    require(message.request_id == stream.request_id,
            "POSE carries request id " + std::to_string(message.request_id) +
                ", not the SUBSCRIBE's " + std::to_string(stream.request_id) + " (SPEC 2.1)");
    stream.frames.push_back(*pose);
    return;
  }
  if (const auto* done = std::get_if<protocol::Unsubscribed>(&message.body)) {
    require(done->subscription_id == stream.subscribed.subscription_id,
            "UNSUBSCRIBED for an unknown subscription " + std::to_string(done->subscription_id));
    stream.ended = *done;
    return;
  }
  throw CaseFailure("unexpected " + describe(message) + " during a stream");
}

void read_for(Connection& connection, Stream& stream, Millis duration) {
  const auto end = Clock::now() + duration;
  while (Clock::now() < end) {
    const auto left = std::chrono::duration_cast<Millis>(end - Clock::now());
    auto message = connection.receive(std::max(left, Millis(1)));
    require(!connection.eof(), "the server closed the connection during a stream");
    if (message) file(stream, *message);
  }
}

// Sends UNSUBSCRIBE and reads up to its answer; frames before it still count.
protocol::Unsubscribed unsubscribe(Connection& connection, Stream& stream) {
  const std::uint32_t id =
      connection.send(protocol::Unsubscribe{stream.subscribed.subscription_id});
  const auto deadline = Clock::now() + connection.timeout();
  while (Clock::now() < deadline) {
    auto message = connection.receive(Millis(100));
    require(!connection.eof(), "the server closed the connection after UNSUBSCRIBE");
    if (!message) continue;
    file(stream, *message);
    if (stream.ended) {
      require(message->request_id == id, "UNSUBSCRIBED carries request id " +
                                             std::to_string(message->request_id) +
                                             ", not the UNSUBSCRIBE's (SPEC 2.1)");
      return *stream.ended;
    }
  }
  throw CaseFailure("no UNSUBSCRIBED within the timeout");
}

// Sequence numbers, drop counts and timestamps of consecutive frames (SPEC 5.12).
std::uint64_t check_counters(const std::vector<protocol::Pose>& frames) {
  std::uint64_t reported_drops = 0;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const auto& a = frames[i - 1];
    const auto& b = frames[i];
    require(b.sequence == a.sequence + b.dropped_frames + 1,
            "POSE sequence " + std::to_string(a.sequence) + " then " + std::to_string(b.sequence) +
                " with dropped_frames " + std::to_string(b.dropped_frames) +
                ": sequence must jump by dropped_frames + 1 (SPEC 5.12)");
    require(b.server_time_ns > a.server_time_ns,
            "POSE server_time_ns not increasing: " + std::to_string(a.server_time_ns) + " then " +
                std::to_string(b.server_time_ns));
    reported_drops += b.dropped_frames;
  }
  return reported_drops;
}

// clip_time advances at `speed` clip seconds per second of the server clock (SPEC 5.10, 5.12).
void check_clip_clock(const std::vector<protocol::Pose>& frames, const protocol::Subscribe& request,
                      double duration) {
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const double dt =
        static_cast<double>(frames[i].server_time_ns - frames[0].server_time_ns) * 1e-9;
    double advance = frames[i].clip_time - frames[0].clip_time;
    if (request.mode != QueryMode::loop && duration > 0)
      advance -= duration * std::round((advance - request.speed * dt) / duration);  // repeat wraps
    require(std::abs(advance - request.speed * dt) <= 0.002 + 0.01 * dt,
            "clip_time advanced " + std::to_string(advance) + " s in " + std::to_string(dt) +
                " s of server time at speed " + std::to_string(request.speed) + " (SPEC 5.10)");
  }
}

// Slot count over the sequence span matches the rate, and the server stamps span as long.
void check_slots(const std::vector<protocol::Pose>& frames, double rate, double seconds) {
  const double slots = static_cast<double>(frames.back().sequence - frames.front().sequence);
  const double expected = rate * seconds;
  require(std::abs(slots + 1 - expected) <= std::max(3.0, 0.05 * expected),
          std::to_string(slots + 1) + " frame slots (" + std::to_string(frames.size()) +
              " delivered) in " + std::to_string(seconds) + " s at " + std::to_string(rate) +
              " Hz");
  const double span_s =
      static_cast<double>(frames.back().server_time_ns - frames.front().server_time_ns) * 1e-9;
  const double measured = slots / span_s;
  require(std::abs(measured - rate) <= 0.03 * rate,
          "sequence numbers over server timestamps give " + std::to_string(measured) +
              " Hz for SUBSCRIBED rate " + std::to_string(rate));
}

// UNSUBSCRIBED.frames_sent counts exactly the POSE frames that arrived (SPEC 5.14).
void check_frames_sent(const protocol::Unsubscribed& done, std::size_t arrived) {
  require(done.frames_sent == arrived,
          "UNSUBSCRIBED.frames_sent " + std::to_string(done.frames_sent) + " but " +
              std::to_string(arrived) + " POSE frames arrived (SPEC 5.14)");
}

// Reads `stream` for `duration`, unsubscribes, and checks what holds for every stream: at least
// two frames (`what`: "1 s at 100 Hz"), counters, slots at the SUBSCRIBED rate, the clip clock
// and UNSUBSCRIBED.frames_sent.
void read_and_check_stream(Connection& connection, Stream& stream,
                           const protocol::Subscribe& request, const protocol::ClipInfo& clip,
                           Millis duration, const std::string& what) {
  read_for(connection, stream, duration);
  const auto done = unsubscribe(connection, stream);
  const auto& frames = stream.frames;
  require(frames.size() >= 2, "fewer than 2 POSE frames in " + what);
  check_counters(frames);
  // Slots, not deliveries: a server that runs late skips slots and counts them as dropped
  // (SPEC 5.12), which a loaded host makes happen even for a client that keeps reading.
  check_slots(frames, stream.subscribed.rate_hz, std::chrono::duration<double>(duration).count());
  check_clip_clock(frames, request, clip.duration_s);
  check_frames_sent(done, frames.size());
}

void subscribe_rate_case(Context& context) {
  require_capability(context, "subscribe");
  const auto& clip = context.any_clip();
  const auto& skeleton = context.skeleton(clip.name);
  Connection connection = context.session();
  protocol::Subscribe request = endless(clip, 100.0, PoseKind::world_tips);
  request.speed = 0.5;
  Stream stream = subscribe(connection, request);
  const double rate = stream.subscribed.rate_hz;
  require(std::abs(rate - 100.0) <= 1.0,
          "SUBSCRIBED.rate_hz " + std::to_string(rate) + " for a 100 Hz request");
  read_and_check_stream(connection, stream, request, clip, Millis(1000), "1 s at 100 Hz");
  for (const auto& pose : stream.frames) {
    require(pose.layout.kind == PoseKind::world_tips &&
                pose.layout.bones.size() == skeleton.bones.size(),
            "POSE layout does not match the SUBSCRIBE (kind, all bones)");
    for (std::size_t b = 0; b < pose.layout.bones.size(); ++b)
      require(pose.layout.bones[b] == b && pose.layout.values_per_bone[b] == 3,
              "POSE layout bone " + std::to_string(b) + " does not match SUBSCRIBE (SPEC 4.3)");
  }
}

// A catch_up stream: the same rate, counters and clip clock as any stream. Slots sent late carry
// their own slot's stamp and the clip time of that stamp, so the clip clock check covers them.
void catch_up_case(Context& context) {
  require_capability(context, "subscribe");
  require_capability(context, "catch-up");
  const auto& clip = context.any_clip();
  Connection connection = context.session();
  protocol::Subscribe request = endless(clip, 500.0, PoseKind::world_tips);
  request.catch_up = true;
  Stream stream = subscribe(connection, request);
  read_and_check_stream(connection, stream, request, clip, Millis(500),
                        "0.5 s at 500 Hz with catch_up");
}

void unsubscribe_case(Context& context) {
  require_capability(context, "subscribe");
  const auto& clip = context.any_clip();
  Connection connection = context.session();
  Stream stream = subscribe(connection, endless(clip, 200.0, PoseKind::world_tips));
  read_for(connection, stream, Millis(200));
  const auto done = unsubscribe(connection, stream);
  check_frames_sent(done, stream.frames.size());
  // Nothing of the stream may follow UNSUBSCRIBED.
  read_for(connection, stream, Millis(300));
  const std::uint32_t again =
      connection.send(protocol::Unsubscribe{stream.subscribed.subscription_id});
  require_error(connection.reply_to(again, "a second UNSUBSCRIBE"), again,
                protocol::ErrorCode::unknown_subscription,
                code_of(protocol::MessageType::unsubscribe), "",
                "UNSUBSCRIBE of an ended subscription (SPEC 5.13)");
}

void stream_end_case(Context& context) {
  require_capability(context, "subscribe");
  const auto& clip = context.any_clip();
  if (clip.duration_s <= 0) throw CaseSkipped("clip " + clip.name + " lasts 0 s");
  Connection connection = context.session();
  // Non-repeating raw: the stream plays to the clip end in about 0.4 s and then ends itself.
  const double speed = clip.duration_s / 0.4;
  Stream stream = subscribe(
      connection,
      {clip.name, QueryMode::raw, PoseKind::world_tips, false, false, 50.0, 0.0, speed, {}});
  const auto deadline = Clock::now() + Millis(400) + connection.timeout();
  while (!stream.ended && Clock::now() < deadline) {
    auto message = connection.receive(Millis(100));
    require(!connection.eof(), "the server closed the connection at the end of a stream");
    if (message) file(stream, *message);
  }
  require(stream.ended.has_value(),
          "a non-repeating raw stream past the clip end must end with UNSUBSCRIBED (SPEC 5.12)");
  require(!stream.frames.empty(), "the stream ended without a single POSE");
  check_counters(stream.frames);
  for (std::size_t i = 0; i < stream.frames.size(); ++i) {
    const double t = stream.frames[i].clip_time;
    require(t >= 0 && t <= clip.duration_s + 1e-9,
            "clip_time " + std::to_string(t) + " outside the clip without repeat");
    if (i > 0)
      require(t >= stream.frames[i - 1].clip_time, "clip_time went backwards at speed > 0");
  }
  check_frames_sent(*stream.ended, stream.frames.size());
  read_for(connection, stream, Millis(200));  // and nothing after it
}

void slow_consumer_case(Context& context) {
  require_capability(context, "subscribe");
  const auto& clip = context.any_clip();
  // A small receive window, the largest frames and the highest rate: the server must drop.
  Connection connection = context.connect(4096);
  connection.handshake();
  Stream stream = subscribe(connection, endless(clip, 2000.0, PoseKind::world_transforms));
  read_for(connection, stream, Millis(50));
  const std::size_t before_pause = stream.frames.size();
  const auto pause = Millis(2500);
  std::this_thread::sleep_for(pause);
  read_for(connection, stream, Millis(500));
  const auto done = unsubscribe(connection, stream);
  const auto& frames = stream.frames;
  require(frames.size() > before_pause, "no POSE frames after the client resumed reading");
  const std::uint64_t reported = check_counters(frames);
  const std::uint64_t produced = frames.back().sequence - frames.front().sequence + 1;
  require(reported > 0, "no dropped_frames reported after not reading a " +
                            std::to_string(stream.subscribed.rate_hz) + " Hz stream for 2.5 s (" +
                            std::to_string(frames.size()) +
                            " frames delivered): the server queued them all "
                            "(SPEC 5.12: memory must stay bounded, oldest frames dropped)");
  require(frames.size() + reported == produced,
          "delivered + reported drops != sequence span (SPEC 5.12)");
  check_frames_sent(done, frames.size());
  require(done.frames_dropped >= reported,
          "UNSUBSCRIBED.frames_dropped " + std::to_string(done.frames_dropped) +
              " below the drops POSE frames reported (" + std::to_string(reported) + ")");
}

std::uint64_t steady_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
          .count());
}

void time_case(Context& context) {
  require_capability(context, "time");
  Connection connection = context.session();
  std::optional<protocol::TimeReply> previous;
  for (int i = 0; i < 50; ++i) {
    const std::uint64_t t0 = steady_ns();
    const std::uint32_t id = connection.send(protocol::TimeRequest{t0});
    const auto reply = require_body<protocol::TimeReply>(connection.reply_to(id, "TIME"),
                                                         "TIME must be answered with TIME_REPLY");
    const std::uint64_t t3 = steady_ns();
    require(reply.client_send_ns == t0, "TIME_REPLY.client_send_ns is not the TIME's t0");
    require(reply.server_send_ns >= reply.server_receive_ns, "TIME_REPLY t2 < t1 (SPEC 5.16)");
    require(reply.server_send_ns - reply.server_receive_ns <= t3 - t0,
            "TIME_REPLY t2 - t1 exceeds the whole round trip: negative delay (SPEC 5.16)");
    if (previous)
      require(reply.server_receive_ns >= previous->server_send_ns,
              "server clock went backwards between sequential TIME requests: t1 " +
                  std::to_string(reply.server_receive_ns) + " after t2 " +
                  std::to_string(previous->server_send_ns));
    previous = reply;
  }
  // POSE timestamps are on the same server monotonic clock (SPEC 5.12, 5.16).
  if (!context.has_capability("subscribe") || context.clips().empty()) return;
  Stream stream = subscribe(connection, endless(context.any_clip(), 100.0, PoseKind::world_tips));
  read_for(connection, stream, Millis(100));
  const std::uint32_t after = connection.send(protocol::TimeRequest{1});
  protocol::TimeReply after_reply;
  for (;;) {
    const auto received = connection.receive();
    require(received.has_value(), "no TIME_REPLY during a stream within the timeout");
    const protocol::Message& message = *received;
    if (message.request_id == after && std::holds_alternative<protocol::TimeReply>(message.body)) {
      after_reply = std::get<protocol::TimeReply>(message.body);
      break;
    }
    if (std::holds_alternative<protocol::Pose>(message.body)) file(stream, message);
  }
  require(!stream.frames.empty(), "no POSE within 100 ms at 100 Hz");
  require(stream.frames.front().server_time_ns >= previous->server_send_ns,
          "a POSE sampled after a TIME reply has an earlier server_time_ns: not the TIME clock");
  require(stream.frames.back().server_time_ns <= after_reply.server_send_ns,
          "a POSE received before a TIME request has a later server_time_ns than its reply");
  unsubscribe(connection, stream);
}

}  // namespace

std::vector<Case> stream_cases() {
  return {
      {"subscribe_rate", "100 Hz for 1 s: frame count, timestamps, sequence, clip clock, layout",
       subscribe_rate_case},
      {"catch_up", "SUBSCRIBE catch_up at 500 Hz: rate, counters, clip clock of late slots",
       catch_up_case},
      {"unsubscribe", "no frames after UNSUBSCRIBED; frames_sent counts what arrived",
       unsubscribe_case},
      {"stream_end", "a non-repeating raw stream ends with UNSUBSCRIBED from the server",
       stream_end_case},
      {"slow_consumer", "a stalled reader gets drops reported, sequence gaps equal to them",
       slow_consumer_case},
      {"time_monotonic", "TIME t0 echoed, t1 <= t2, clock monotonic, POSE stamps on it", time_case},
  };
}

}  // namespace mocap::conformance
