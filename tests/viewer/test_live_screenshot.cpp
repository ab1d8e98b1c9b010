// mocap-view --screenshot against a live mocapd under Xvfb (Mesa's software renderer): the
// PNG shows the character where the dumped camera projects the server's joint positions, the
// background everywhere else, and the tracking camera keeps the root near the image centre.

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "camera_view.hpp"
#include "mocap/client/client.hpp"

#include "viewer_test_support.hpp"

namespace mocap::viewer {
namespace {

using namespace mocap::viewer::testing;

class LiveScreenshot : public ::testing::Test {
 protected:
  void SetUp() override {
#if !defined(MOCAP_MOCAPD_PATH) || !defined(MOCAP_VIEW_PATH)
    GTEST_SKIP() << "mocapd or mocap-view is not part of this build";
#else
    if (!have_program("xvfb-run") || !have_program("Xvfb"))
      GTEST_SKIP() << "xvfb-run/Xvfb not installed (apt-get install xvfb xauth)";
    dir_ = fs::temp_directory_path() /
           ("mocap-view-test-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    mocapd_.emplace(MOCAP_MOCAPD_PATH, dir_, std::vector<std::string>{});
    server_ = mocapd_->endpoint();
#endif
  }

  void TearDown() override {
    mocapd_.reset();  // stopped before its directory goes
    std::error_code ignored;
    if (!dir_.empty()) fs::remove_all(dir_, ignored);
  }

  struct Shot {
    Image image;
    nlohmann::json camera;
    glm::dmat4 view_projection{1.0};
  };

  Shot take(double time, const std::string& camera, const std::string& name) {
    Shot shot;
#ifdef MOCAP_VIEW_PATH
    const fs::path png = dir_ / (name + ".png");
    const fs::path json = dir_ / (name + ".json");
    std::ostringstream command;
    command << kViewerEnvironment << "xvfb-run -a -s '-screen 0 640x480x24' " << MOCAP_VIEW_PATH
            << " --server " << server_ << " --clip demo --camera " << camera << " --time " << time
            << " --size 480x320 --screenshot " << png << " --dump-camera " << json;
    const int status = std::system(command.str().c_str());
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << command.str();
    shot.image = read_png(png);
    std::ifstream in(json);
    shot.camera = nlohmann::json::parse(in);
    shot.view_projection = matrix_from(shot.camera.at("view_projection"));
#endif
    return shot;
  }

  // World tips of every bone and the root origin, from the server, as the viewer saw them.
  std::vector<glm::dvec3> joints_at(double time, const std::string& mode) {
    client::Client connection(client::parse_endpoint(server_));
    protocol::Query query;
    query.clip = "demo";
    query.mode = *client::query_mode_from_name(mode);
    query.times = {time};
    query.kind = protocol::PoseKind::world_tips;
    const protocol::Poses tips = connection.query(query);
    query.kind = protocol::PoseKind::world_transforms;
    query.bones = {0};
    const protocol::Poses root = connection.query(query);
    std::vector<glm::dvec3> out;
    out.push_back({root.values.at(4), root.values.at(5), root.values.at(6)});
    for (std::size_t i = 0; i + 2 < tips.values.size(); i += 3)
      out.push_back({tips.values[i], tips.values[i + 1], tips.values[i + 2]});
    return out;
  }

  void expect_character_at_joints_and_background_elsewhere(const Shot& shot, double time) {
    const std::vector<glm::dvec3> joints = joints_at(time, shot.camera.at("mode"));
    const Image& image = shot.image;
    ASSERT_EQ(image.width, 480);
    ASSERT_EQ(image.height, 320);
    double min_x = 1e9, min_y = 1e9, max_x = -1e9, max_y = -1e9;
    int visible = 0;
    for (std::size_t j = 0; j < joints.size(); ++j) {
      glm::dvec2 pixel;
      ASSERT_TRUE(
          project_to_pixel(shot.view_projection, joints[j], image.width, image.height, pixel));
      min_x = std::min(min_x, pixel.x), max_x = std::max(max_x, pixel.x);
      min_y = std::min(min_y, pixel.y), max_y = std::max(max_y, pixel.y);
      const int px = static_cast<int>(pixel.x);
      const int py = static_cast<int>(pixel.y);
      if (px < 2 || py < 2 || px >= image.width - 2 || py >= image.height - 2) continue;
      ++visible;
      bool found = false;
      for (int dy = -2; dy <= 2 && !found; ++dy)
        for (int dx = -2; dx <= 2 && !found; ++dx) found = is_character(image.at(px + dx, py + dy));
      EXPECT_TRUE(found) << "joint " << j << " projects to (" << px << ", " << py
                         << ") but no bone colour is there at t=" << time;
    }
    EXPECT_EQ(visible, static_cast<int>(joints.size())) << "character leaves the frame";
    // Outside the projected body (padded by the joint radius) only background and grid.
    const double pad = 0.06 * (max_y - min_y) + 3.0;
    int character_pixels = 0;
    int stray_pixels = 0;
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x) {
        const bool inside =
            x >= min_x - pad && x <= max_x + pad && y >= min_y - pad && y <= max_y + pad;
        const bool character = is_character(image.at(x, y));
        if (character && inside) ++character_pixels;
        if (character && !inside) ++stray_pixels;
      }
    EXPECT_GT(character_pixels, 300) << "hardly any bone pixels at t=" << time;
    EXPECT_EQ(stray_pixels, 0) << "bone colour outside the character's box at t=" << time;
    // The top-left corner is sky: exactly the clear colour.
    const std::array<int, 3> corner = image.at(1, 1);
    EXPECT_NEAR(corner[0], 28, 2);
    EXPECT_NEAR(corner[1], 31, 2);
    EXPECT_NEAR(corner[2], 38, 2);
  }

  fs::path dir_;
  std::optional<MocapdChild> mocapd_;
  std::string server_;
};

TEST_F(LiveScreenshot, TrackingCameraShowsTheJointsWhereTheyProject) {
  const double time = 1.0;
  const Shot shot = take(time, "track", "track");
  EXPECT_EQ(shot.camera.at("camera"), "track");
  expect_character_at_joints_and_background_elsewhere(shot, time);
}

TEST_F(LiveScreenshot, OrbitCameraShowsTheJointsWhereTheyProject) {
  const double time = 0.6;
  const Shot shot = take(time, "orbit", "orbit");
  EXPECT_EQ(shot.camera.at("camera"), "orbit");
  expect_character_at_joints_and_background_elsewhere(shot, time);
}

TEST_F(LiveScreenshot, TrackingCameraKeepsTheRootNearTheCentreAcrossStrides) {
  // The demo clip is four run strides; in loop mode the times run on over many cycles.
  client::Client connection(client::parse_endpoint(server_));
  const std::vector<protocol::ClipInfo> clips = connection.list_clips();
  ASSERT_FALSE(clips.empty());
  const protocol::ClipInfo& demo = clips.front();
  ASSERT_EQ(demo.name, "demo");
  std::vector<double> times;
  const double span = demo.loop.has_loop ? 6.0 * demo.loop.period_s : demo.duration_s;
  for (int i = 1; i <= 4; ++i) times.push_back(span * i / 4.2);

  glm::dvec3 first_root{0.0};
  double travelled = 0.0;
  for (std::size_t i = 0; i < times.size(); ++i) {
    const Shot shot = take(times[i], "track", "centre" + std::to_string(i));
    const glm::dvec3 root = joints_at(times[i], shot.camera.at("mode")).front();
    if (i == 0) first_root = root;
    travelled =
        std::max(travelled, glm::length(glm::dvec2(root.x - first_root.x, root.z - first_root.z)));
    glm::dvec2 pixel;
    ASSERT_TRUE(project_to_pixel(shot.view_projection, root, 480, 320, pixel));
    std::printf("t=%.3f root at pixel (%.1f, %.1f), image centre (240, 160)\n", times[i], pixel.x,
                pixel.y);
    EXPECT_NEAR(pixel.x, 240.0, 0.1 * 480) << "root off centre horizontally at t=" << times[i];
    EXPECT_NEAR(pixel.y, 160.0, 0.2 * 320) << "root off centre vertically at t=" << times[i];
  }
  // The camera really had to move: the root travelled well beyond the frame's half-width
  // would allow a fixed camera.
  std::printf("root travelled %.1f units over the shots\n", travelled);
  EXPECT_GT(travelled, 10.0);
}

TEST_F(LiveScreenshot, BadClipIsReportedNotCrashed) {
#ifdef MOCAP_VIEW_PATH
  const std::string command = std::string(kViewerEnvironment) + "xvfb-run -a " +
                              std::string(MOCAP_VIEW_PATH) + " --server " + server_ +
                              " --clip no-such-clip --screenshot " + (dir_ / "x.png").string() +
                              " 2>" + (dir_ / "err").string();
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  std::ifstream in(dir_ / "err");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("no-such-clip"), std::string::npos) << text;
  EXPECT_NE(text.find("demo"), std::string::npos) << "should list the known clips: " << text;
  EXPECT_FALSE(fs::exists(dir_ / "x.png"));
#endif
}

}  // namespace
}  // namespace mocap::viewer
