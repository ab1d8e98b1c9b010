#pragma once
// What the mocap-view screenshot tests share: a mocapd child on a free port, running
// mocap-view under xvfb-run, reading the PNG back and telling the figures' colours apart by
// hue (lighting scales a colour, which keeps its hue and saturation).

#include <sys/wait.h>
#include <unistd.h>

#include <spawn.h>

#include <array>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <png.h>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

extern char** environ;

namespace mocap::viewer::testing {

namespace fs = std::filesystem;

// Mesa's software GL stack leaks a few bytes at exit, outside our code; LeakSanitizer would
// turn that into a failing exit status. Only the viewer process skips leak checks (ASan and
// UBSan errors still fail it); mocapd, started separately, keeps them.
inline constexpr const char* kViewerEnvironment = "LSAN_OPTIONS=detect_leaks=0 ";

inline bool have_program(const std::string& name) {
  return std::system(("command -v " + name + " >/dev/null 2>&1").c_str()) == 0;
}

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;
  std::array<int, 3> at(int x, int y) const {
    const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                           static_cast<std::size_t>(x)) *
                          4u;
    return {rgba[i], rgba[i + 1], rgba[i + 2]};
  }
  bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
};

inline Image read_png(const fs::path& path) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str()))
    throw std::runtime_error("cannot read " + path.string() + ": " + image.message);
  image.format = PNG_FORMAT_RGBA;
  Image out;
  out.width = static_cast<int>(image.width);
  out.height = static_cast<int>(image.height);
  out.rgba.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, out.rgba.data(), 0, nullptr))
    throw std::runtime_error("cannot decode " + path.string() + ": " + image.message);
  return out;
}

inline glm::dmat4 matrix_from(const nlohmann::json& values) {
  glm::dmat4 m(1.0);
  for (int column = 0; column < 4; ++column)
    for (int row = 0; row < 4; ++row) m[column][row] = values.at(column * 4 + row).get<double>();
  return m;
}

struct Hsv {
  double hue = 0.0;  // degrees, [0, 360)
  double saturation = 0.0;
  double value = 0.0;  // [0, 1]
};

inline Hsv hsv_of(const std::array<int, 3>& rgb) {
  const double r = rgb[0] / 255.0, g = rgb[1] / 255.0, b = rgb[2] / 255.0;
  const double high = std::max({r, g, b});
  const double low = std::min({r, g, b});
  Hsv out;
  out.value = high;
  out.saturation = high > 0.0 ? (high - low) / high : 0.0;
  const double span = high - low;
  if (span <= 0.0) return out;
  double hue = 0.0;
  if (high == r)
    hue = 60.0 * std::fmod((g - b) / span, 6.0);
  else if (high == g)
    hue = 60.0 * ((b - r) / span + 2.0);
  else
    hue = 60.0 * ((r - g) / span + 4.0);
  out.hue = hue < 0.0 ? hue + 360.0 : hue;
  return out;
}

// The figure's palettes (clients/viewer/src/scene_renderer.hpp) by hue. The background,
// floor, grid and shadows are all far less saturated.
enum class Paint { none, left, centre, right, compare, ghost, under_floor, text };

inline Paint paint_of(const std::array<int, 3>& rgb) {
  const Hsv c = hsv_of(rgb);
  if (c.value > 0.8 && c.saturation < 0.15) return Paint::text;
  if (c.saturation < 0.35 || c.value < 0.25) return Paint::none;
  if (c.hue >= 335.0 || c.hue < 12.0) return Paint::left;
  if (c.hue < 45.0) return Paint::centre;
  if (c.hue < 70.0) return c.saturation > 0.6 && c.value > 0.6 ? Paint::under_floor : Paint::none;
  if (c.hue >= 100.0 && c.hue < 165.0) return Paint::right;
  if (c.hue >= 195.0 && c.hue < 232.0) return Paint::ghost;
  if (c.hue >= 235.0 && c.hue < 295.0) return Paint::compare;
  return Paint::none;
}

// The main figure in any of its colours.
inline bool is_character(const std::array<int, 3>& rgb) {
  const Paint paint = paint_of(rgb);
  return paint == Paint::left || paint == Paint::centre || paint == Paint::right;
}

// A mocapd child, stopped (SIGTERM) when this goes. It writes its endpoints to dir/port, one a
// line; it is ready once that file lists every endpoint it listens on.
class MocapdChild {
 public:
  // Listening on 127.0.0.1 with a free port, logging warnings, with `extra_args` (clips...).
  MocapdChild(const std::string& mocapd_path, const fs::path& dir,
              const std::vector<std::string>& extra_args)
      : MocapdChild(mocapd_path, dir, listen_arguments(extra_args), 1) {}

  // Configured by the file `config` (its listeners and log level), listening on
  // `endpoint_count` endpoints.
  MocapdChild(const std::string& mocapd_path, const fs::path& dir, const fs::path& config,
              std::size_t endpoint_count)
      : MocapdChild(mocapd_path, dir, std::vector<std::string>{"--config", config.string()},
                    endpoint_count) {}

  ~MocapdChild() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
  }
  MocapdChild(const MocapdChild&) = delete;
  MocapdChild& operator=(const MocapdChild&) = delete;

  const std::string& endpoint() const { return endpoints_.front(); }
  // In the port file's order.
  const std::vector<std::string>& endpoints() const { return endpoints_; }

 private:
  static std::vector<std::string> listen_arguments(const std::vector<std::string>& extra_args) {
    std::vector<std::string> args{"--listen", "127.0.0.1:0", "--log-level", "warn"};
    args.insert(args.end(), extra_args.begin(), extra_args.end());
    return args;
  }

  MocapdChild(const std::string& mocapd_path, const fs::path& dir, std::vector<std::string> args,
              std::size_t endpoint_count) {
    const std::string port_file = (dir / "port").string();
    args.insert(args.begin(), {mocapd_path, "--port-file", port_file});
    std::vector<char*> argv;
    for (std::string& arg : args) argv.push_back(arg.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, argv[0], nullptr, nullptr, argv.data(), environ) != 0)
      throw std::runtime_error("cannot start " + mocapd_path);
    // mocapd renames the finished file into place: once there, it lists every endpoint.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline) {
      std::ifstream in(port_file);
      for (std::string line; std::getline(in, line);)
        if (!line.empty()) endpoints_.push_back(line);
      if (endpoints_.size() == endpoint_count) return;
      if (!endpoints_.empty())
        fail(port_file + " lists " + std::to_string(endpoints_.size()) + " endpoint(s), not " +
             std::to_string(endpoint_count));
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    fail("mocapd wrote no port file " + port_file + " within 20 s");
  }

  // A constructor that throws runs no destructor: the child is stopped here.
  [[noreturn]] void fail(const std::string& what) {
    ::kill(pid_, SIGTERM);
    ::waitpid(pid_, nullptr, 0);
    throw std::runtime_error(what);
  }

  pid_t pid_ = -1;
  std::vector<std::string> endpoints_;
};

}  // namespace mocap::viewer::testing
