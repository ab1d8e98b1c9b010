#include "camera_dump.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace mocap::viewer {

namespace {

std::string number(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

std::string matrix(const glm::dmat4& m) {
  std::string out = "[";
  for (int column = 0; column < 4; ++column)
    for (int row = 0; row < 4; ++row) out += (column || row ? ", " : "") + number(m[column][row]);
  return out + "]";
}

std::string vector(const glm::dvec3& v) {
  return "[" + number(v.x) + ", " + number(v.y) + ", " + number(v.z) + "]";
}

// Clip names come from the server: escape what JSON requires.
std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buffer[8];
      std::snprintf(buffer, sizeof buffer, "\\u%04x", static_cast<unsigned>(c));
      out += buffer;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace

void write_camera_json(const std::filesystem::path& path, const CameraDump& dump) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("--dump-camera " + path.string() + ": cannot open");
  out << "{\n  \"clip\": " << quoted(dump.clip) << ",\n  \"mode\": " << quoted(dump.mode)
      << ",\n  \"camera\": " << quoted(dump.camera) << ",\n  \"time\": " << number(dump.time)
      << ",\n  \"floor_height\": " << number(dump.floor_height) << ",\n  \"width\": " << dump.width
      << ",\n  \"height\": " << dump.height << ",\n  \"eye\": " << vector(dump.pose.eye)
      << ",\n  \"target\": " << vector(dump.pose.target) << ",\n  \"view\": " << matrix(dump.view)
      << ",\n  \"projection\": " << matrix(dump.projection)
      << ",\n  \"view_projection\": " << matrix(dump.projection * dump.view) << "\n}\n";
  if (!out.flush()) throw std::runtime_error("--dump-camera " + path.string() + ": write failed");
}

}  // namespace mocap::viewer
