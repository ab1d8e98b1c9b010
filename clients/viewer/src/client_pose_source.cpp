#include "client_pose_source.hpp"

#include <stdexcept>
#include <string>
#include <utility>

namespace mocap::viewer {

namespace {

protocol::QueryMode to_query_mode(SampleMode mode) {
  switch (mode) {
    case SampleMode::raw:
      return protocol::QueryMode::raw;
    case SampleMode::fit:
      return protocol::QueryMode::fit;
    case SampleMode::loop:
      return protocol::QueryMode::loop;
  }
  return protocol::QueryMode::fit;
}

const protocol::Poses& expect_poses(const protocol::Message& reply, protocol::PoseKind kind,
                                    std::size_t values_per_bone, std::size_t bone_count,
                                    std::size_t time_count) {
  const auto* poses = std::get_if<protocol::Poses>(&reply.body);
  if (!poses) throw std::runtime_error("QUERY: the server did not answer with POSES");
  const std::size_t expected = time_count * bone_count * values_per_bone;
  if (poses->layout.kind != kind || poses->layout.velocities ||
      poses->clip_times.size() != time_count || poses->values.size() != expected)
    throw std::runtime_error("QUERY " + std::string(protocol::pose_kind_name(kind)) +
                             ": expected " + std::to_string(expected) + " values for " +
                             std::to_string(time_count) + " times, got " +
                             std::to_string(poses->values.size()));
  return *poses;
}

protocol::Query make_query(const std::string& clip, SampleMode mode, protocol::PoseKind kind,
                           std::span<const double> times, std::vector<std::uint16_t> bones) {
  protocol::Query query;
  query.clip = clip;
  query.mode = to_query_mode(mode);
  query.kind = kind;
  query.bones = std::move(bones);
  query.times.assign(times.begin(), times.end());
  return query;
}

glm::dquat quaternion_at(const std::vector<double>& values, std::size_t at) {
  // Wire order x y z w; glm's constructor takes w first.
  return glm::normalize(glm::dquat(values[at + 3], values[at], values[at + 1], values[at + 2]));
}

glm::dvec3 vector_at(const std::vector<double>& values, std::size_t at) {
  return {values[at], values[at + 1], values[at + 2]};
}

}  // namespace

ClientPoseSource::ClientPoseSource(client::Endpoint endpoint, net::TlsClientOptions tls)
    : endpoint_(std::move(endpoint)), tls_(std::move(tls)) {}

client::Client& ClientPoseSource::connection() {
  if (!client_) {
    client::ClientOptions options;
    options.client_name = "mocap-view/0.1";
    options.timeout = std::chrono::milliseconds(2000);
    options.tls = tls_;
    client_ = std::make_unique<client::Client>(endpoint_, options);
  }
  return *client_;
}

template <typename Call>
auto ClientPoseSource::with_connection(Call&& call) {
  // Errors name the server: the client library's text ("send failed: Broken pipe") does not.
  const std::string where = "server " + endpoint_.to_string() + ": ";
  try {
    return call(connection());
  } catch (const client::ConnectionError& error) {
    client_.reset();
    throw std::runtime_error(where + error.what());
  } catch (const client::ProtocolError& error) {
    client_.reset();  // the stream is out of step; start over on a fresh connection
    throw std::runtime_error(where + error.what());
  } catch (const client::ServerError& error) {
    throw std::runtime_error(where + error.what());
  }
}

std::vector<ClipSummary> ClientPoseSource::clips() {
  return with_connection([](client::Client& connection) {
    std::vector<ClipSummary> out;
    for (const protocol::ClipInfo& info : connection.list_clips()) {
      out.push_back({info.name, info.duration_s, info.loop.has_loop, info.loop.period_s, info.fps,
                     static_cast<int>(info.frame_count),
                     glm::dvec3(info.loop.stride[0], info.loop.stride[1], info.loop.stride[2]),
                     info.loop.yaw_per_cycle_rad});
      // The loop window is in CLIPS from protocol version 2 on (SPEC 5.5).
      if (info.loop.has_loop && connection.version() >= 2)
        out.back().loop_window =
            LoopSourceWindow{static_cast<int>(info.loop.first_frame),
                             static_cast<int>(info.loop.last_frame), info.loop.transition_s};
    }
    return out;
  });
}

SkeletonInfo ClientPoseSource::skeleton(const std::string& clip) {
  return with_connection([&](client::Client& connection) {
    const protocol::Skeleton skeleton = connection.get_skeleton(clip);
    SkeletonInfo out;
    out.clip = skeleton.clip;
    for (const protocol::Bone& bone : skeleton.bones)
      out.bones.push_back({bone.name, bone.parent,
                           glm::dvec3(bone.direction[0], bone.direction[1], bone.direction[2]),
                           bone.length});
    if (out.bones.empty())
      throw std::runtime_error("SKELETON of clip \"" + clip + "\" has no bones");
    return out;
  });
}

std::vector<PoseFrame> ClientPoseSource::poses(const std::string& clip, SampleMode mode,
                                               std::span<const double> times) {
  return with_connection([&](client::Client& connection) {
    // Both requests go out before either reply is awaited: one round trip per frame.
    const std::uint32_t transforms_id =
        connection.send(make_query(clip, mode, protocol::PoseKind::world_transforms, times, {}));
    const std::uint32_t tips_id =
        connection.send(make_query(clip, mode, protocol::PoseKind::world_tips, times, {}));
    const protocol::Message transforms_reply = connection.wait(transforms_id);
    const protocol::Message tips_reply = connection.wait(tips_id);

    const auto* layout_source = std::get_if<protocol::Poses>(&transforms_reply.body);
    if (!layout_source) throw std::runtime_error("QUERY: the server did not answer with POSES");
    const std::size_t bone_count = layout_source->layout.bones.size();
    const protocol::Poses& transforms = expect_poses(
        transforms_reply, protocol::PoseKind::world_transforms, 7, bone_count, times.size());
    const protocol::Poses& tips =
        expect_poses(tips_reply, protocol::PoseKind::world_tips, 3, bone_count, times.size());

    std::vector<PoseFrame> frames(times.size());
    for (std::size_t t = 0; t < times.size(); ++t) {
      PoseFrame& frame = frames[t];
      frame.clip_time = transforms.clip_times[t];
      for (std::size_t b = 0; b < bone_count; ++b) {
        const std::size_t transform_at = (t * bone_count + b) * 7;
        frame.rotations.push_back(quaternion_at(transforms.values, transform_at));
        frame.origins.push_back(vector_at(transforms.values, transform_at + 4));
        frame.tips.push_back(vector_at(tips.values, (t * bone_count + b) * 3));
      }
    }
    return frames;
  });
}

std::vector<RootSample> ClientPoseSource::roots(const std::string& clip, SampleMode mode,
                                                std::span<const double> times) {
  return with_connection([&](client::Client& connection) {
    const protocol::Poses poses =
        connection.query(make_query(clip, mode, protocol::PoseKind::world_transforms, times, {0}));
    if (poses.values.size() != times.size() * 7)
      throw std::runtime_error("QUERY root transforms: expected " +
                               std::to_string(times.size() * 7) + " values, got " +
                               std::to_string(poses.values.size()));
    std::vector<RootSample> out(times.size());
    for (std::size_t t = 0; t < times.size(); ++t)
      out[t] = {vector_at(poses.values, t * 7 + 4), quaternion_at(poses.values, t * 7)};
    return out;
  });
}

std::string ClientPoseSource::describe() const {
  return (client_ ? "connected to " : "not connected to ") + endpoint_.to_string();
}

}  // namespace mocap::viewer
