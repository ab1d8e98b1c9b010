// A program outside the mocapd tree, built against an installed mocapd (CMake package or
// pkg-config): connects to a running server and prints the first clip's bone count and its root
// at 0.5 s as `mocapctl query CLIP --times 0.5 --bones 0` prints it ("  root X Y Z", shortest
// round-trip doubles), so the install test can compare them.
#include <charconv>
#include <cstdio>
#include <exception>
#include <string>

#include "mocap/client/client.hpp"
#include "mocap/protocol/messages.hpp"

namespace {

std::string shortest(double value) {
  char text[64];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s SERVER\n", argv[0]);
    return 2;
  }
  try {
    mocap::client::Client client(mocap::client::parse_endpoint(argv[1]));
    const auto clips = client.list_clips();
    if (clips.empty()) {
      std::fprintf(stderr, "%s: the server lists no clips\n", argv[0]);
      return 1;
    }
    mocap::protocol::Query query;
    query.clip = clips.front().name;
    query.mode = mocap::protocol::QueryMode::raw;
    query.kind = mocap::protocol::PoseKind::world_tips;
    query.bones = {0};
    query.times = {0.5};
    const auto poses = client.query(query);
    if (poses.values.size() != 3) {
      std::fprintf(stderr, "%s: expected 3 root values, got %zu\n", argv[0], poses.values.size());
      return 1;
    }
    const auto skeleton = client.get_skeleton(query.clip);
    std::printf("clip %s protocol %u bones %zu\n", query.clip.c_str(), unsigned{client.version()},
                skeleton.bones.size());
    std::printf("  root %s %s %s\n", shortest(poses.values[0]).c_str(),
                shortest(poses.values[1]).c_str(), shortest(poses.values[2]).c_str());
  } catch (const std::exception& error) {
    std::fprintf(stderr, "%s: %s\n", argv[0], error.what());
    return 1;
  }
  return 0;
}
