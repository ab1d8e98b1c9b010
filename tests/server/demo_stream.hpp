#pragma once
// In-process streams of the demo clip for the schedule and stream-engine tests: a repeating raw
// world_tips SUBSCRIBE and the Subscription it makes.

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "clip_store.hpp"
#include "pose_service.hpp"
#include "subscription.hpp"

namespace mocap::daemon {

inline protocol::Subscribe demo_stream_request(double rate_hz, double start_time) {
  protocol::Subscribe request;
  request.clip = std::string(kDemoClipName);
  request.mode = protocol::QueryMode::raw;
  request.kind = protocol::PoseKind::world_tips;
  request.repeat = true;
  request.rate_hz = rate_hz;
  request.start_time = start_time;
  request.speed = 1.0;
  return request;
}

inline std::unique_ptr<Subscription> make_demo_stream(
    const std::shared_ptr<const motion::Clip>& clip, double rate_hz, double start_time,
    SteadyClock::time_point subscribed_at, std::uint32_t id = 1, bool catch_up = false) {
  protocol::Subscribe request = demo_stream_request(rate_hz, start_time);
  request.catch_up = catch_up;
  protocol::PoseLayout layout;
  EXPECT_FALSE(make_layout(*clip, request.kind, false, {}, "SUBSCRIBE", layout));
  return std::make_unique<Subscription>(id, id, request, clip, std::move(layout), subscribed_at);
}

}  // namespace mocap::daemon
