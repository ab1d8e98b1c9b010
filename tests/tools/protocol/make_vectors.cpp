// Regenerates protocol/vectors/*.json from sample_messages.cpp and vectors.cpp.
//   mocap_protocol_vectors <dir>           writes <dir>/messages.json and <dir>/negative.json
//   mocap_protocol_vectors --markdown      prints the hex examples for SPEC.md
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <string_view>

#include "message_json.hpp"
#include "vectors.hpp"

namespace {

bool write_json(const std::string& path, const nlohmann::json& document) {
  std::ofstream out(path, std::ios::binary);
  out << document.dump(2) << '\n';
  if (!out) {
    std::cerr << "mocap_protocol_vectors: cannot write " << path << '\n';
    return false;
  }
  return true;
}

// Header on the first line, then the payload in rows of 16 bytes.
void print_markdown() {
  const auto document = mocap::protocol::make_message_vectors();
  for (const auto& vector : document.at("vectors")) {
    const auto hex = vector.at("hex").get<std::string>();
    std::cout << "`" << vector.at("name").get<std::string>() << "` (request id "
              << vector.at("request_id").get<std::uint32_t>() << ")\n```\n";
    auto row = [&](std::size_t from, std::size_t bytes) {
      for (std::size_t i = 0; i < bytes; ++i) {
        std::cout << (i ? " " : "") << hex.substr(2 * (from + i), 2);
      }
      std::cout << '\n';
    };
    row(0, 16);
    for (std::size_t at = 16; at < hex.size() / 2; at += 16) {
      row(at, std::min<std::size_t>(16, hex.size() / 2 - at));
    }
    std::cout << "```\n\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: mocap_protocol_vectors <output-dir> | --markdown\n";
    return 2;
  }
  const std::string_view arg = argv[1];
  if (arg == "--markdown") {
    print_markdown();
    return 0;
  }
  const std::string dir(arg);
  const bool ok = write_json(dir + "/messages.json", mocap::protocol::make_message_vectors()) &&
                  write_json(dir + "/negative.json", mocap::protocol::make_negative_vectors());
  return ok ? 0 : 1;
}
