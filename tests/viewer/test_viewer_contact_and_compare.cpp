// mocap-view's contact, compare and text features on screenshots of a live mocapd under Xvfb:
// a shadow under a planted foot, left and right limbs in two colours, parts under the floor
// tinted, a second clip beside or over the first, the HUD and bone names, and the loop-mode
// ghost on the pose it came from. The clips are a synthetic run (`mocap synth`) and the same
// run sunk below the floor (its root lowered in the AMC text).

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "camera_view.hpp"
#include "loop_source.hpp"
#include "mocap/client/client.hpp"
#include "viewer_test_support.hpp"

namespace mocap::viewer {
namespace {

using namespace mocap::viewer::testing;

constexpr double kSinkUnits = 3.0;  // how far the "sunk" clip's root is lowered
constexpr int kWidth = 480;
constexpr int kHeight = 320;

// Copies an AMC, lowering every root line's second value (ty) by `units`.
void write_sunk_amc(const fs::path& from, const fs::path& to, double units) {
  std::ifstream in(from);
  std::ofstream out(to);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("root ", 0) == 0) {
      std::istringstream fields(line.substr(5));
      std::vector<double> values;
      for (double value = 0.0; fields >> value;) values.push_back(value);
      if (values.size() != 6u) throw std::runtime_error(from.string() + ": root line " + line);
      values[1] -= units;
      std::ostringstream shifted;
      shifted.precision(17);
      shifted << "root";
      for (const double value : values) shifted << ' ' << value;
      line = shifted.str();
    }
    out << line << '\n';
  }
}

struct Joints {
  std::vector<std::string> names;  // bone names; tips[i] is the tip of bone i
  std::vector<glm::dvec3> origins;
  std::vector<glm::dvec3> tips;
  glm::dvec3 tip(const std::string& bone) const {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == bone) return tips[i];
    throw std::runtime_error("no bone " + bone);
  }
  glm::dvec3 middle(const std::string& bone) const {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == bone) return 0.5 * (origins[i] + tips[i]);
    throw std::runtime_error("no bone " + bone);
  }
};

class ViewerFeatures : public ::testing::Test {
 protected:
  // One mocapd per test process (ctest runs each test in a process of its own; the binary run
  // by hand runs them all against one).
  static void SetUpTestSuite() {
#if !defined(MOCAP_MOCAPD_PATH) || !defined(MOCAP_VIEW_PATH) || !defined(MOCAP_TOOL_PATH)
    skip_reason_ = "mocapd, mocap or mocap-view is not part of this build";
#else
    if (!have_program("xvfb-run") || !have_program("Xvfb")) {
      skip_reason_ = "xvfb-run/Xvfb not installed (apt-get install xvfb xauth)";
      return;
    }
    dir_ = fs::temp_directory_path() / ("mocap-view-features-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    const std::string synth = std::string(MOCAP_TOOL_PATH) +
                              " synth --kind run --seconds 2 --out " + (dir_ / "synth").string() +
                              " >/dev/null";
    if (std::system(synth.c_str()) != 0) {
      setup_failure_ = "failed: " + synth;
      return;
    }
    const fs::path asf = dir_ / "synth" / "synth.asf";
    const fs::path amc = dir_ / "synth" / "synth_run.amc";
    try {
      write_sunk_amc(amc, dir_ / "sunk.amc", kSinkUnits);
      server_ = new MocapdChild(
          MOCAP_MOCAPD_PATH, dir_,
          std::vector<std::string>{"--clip", "run=" + asf.string() + ":" + amc.string(), "--clip",
                                   "sunk=" + asf.string() + ":" + (dir_ / "sunk.amc").string()});
    } catch (const std::exception& error) {
      setup_failure_ = error.what();
    }
#endif
  }

  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
    std::error_code ignored;
    if (!dir_.empty()) fs::remove_all(dir_, ignored);
  }

  void SetUp() override {
    if (!skip_reason_.empty()) GTEST_SKIP() << skip_reason_;
    ASSERT_TRUE(setup_failure_.empty()) << setup_failure_;
    ASSERT_NE(server_, nullptr);
  }

  struct Shot {
    Image image;
    nlohmann::json camera;
    glm::dmat4 view_projection{1.0};
    glm::dvec2 project(const glm::dvec3& world) const {
      glm::dvec2 pixel{-1.0};
      project_to_pixel(view_projection, world, image.width, image.height, pixel);
      return pixel;
    }
  };

  // One screenshot of `clip` at `time` with the extra flags.
  Shot take(const std::string& clip, double time, const std::string& flags,
            const std::string& name) {
    Shot shot;
#ifdef MOCAP_VIEW_PATH
    const fs::path png = dir_ / (name + ".png");
    const fs::path json = dir_ / (name + ".json");
    std::ostringstream command;
    command << kViewerEnvironment << "xvfb-run -a -s '-screen 0 640x480x24' " << MOCAP_VIEW_PATH
            << " --server " << server_->endpoint() << " --clip " << clip << " --time " << time
            << " --size " << kWidth << "x" << kHeight << " " << flags << " --screenshot " << png
            << " --dump-camera " << json << " 2>" << (dir_ / (name + ".err"));
    const int status = std::system(command.str().c_str());
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << command.str();
    shot.image = read_png(png);
    std::ifstream in(json);
    shot.camera = nlohmann::json::parse(in);
    shot.view_projection = matrix_from(shot.camera.at("view_projection"));
#endif
    return shot;
  }

  Joints joints_at(const std::string& clip, const std::string& mode, double time) {
    client::Client connection(client::parse_endpoint(server_->endpoint()));
    Joints out;
    for (const protocol::Bone& bone : connection.get_skeleton(clip).bones)
      out.names.push_back(bone.name);
    protocol::Query query;
    query.clip = clip;
    query.mode = *client::query_mode_from_name(mode);
    query.times = {time};
    query.kind = protocol::PoseKind::world_tips;
    const protocol::Poses tips = connection.query(query);
    query.kind = protocol::PoseKind::world_transforms;
    const protocol::Poses transforms = connection.query(query);
    for (std::size_t i = 0; i + 2 < tips.values.size(); i += 3)
      out.tips.push_back({tips.values[i], tips.values[i + 1], tips.values[i + 2]});
    for (std::size_t i = 0; i + 6 < transforms.values.size(); i += 7)
      out.origins.push_back(
          {transforms.values[i + 4], transforms.values[i + 5], transforms.values[i + 6]});
    return out;
  }

  protocol::ClipInfo clip_info(const std::string& name) {
    client::Client connection(client::parse_endpoint(server_->endpoint()));
    for (const protocol::ClipInfo& info : connection.list_clips())
      if (info.name == name) return info;
    throw std::runtime_error("no clip " + name);
  }

  static inline fs::path dir_;
  static inline MocapdChild* server_ = nullptr;
  static inline std::string skip_reason_;
  static inline std::string setup_failure_;
};

struct PaintCount {
  int pixels = 0;
  double sum_x = 0.0;
  double sum_y = 0.0;
  glm::dvec2 centroid() const { return {sum_x / pixels, sum_y / pixels}; }
};

PaintCount count_paint(const Image& image, Paint paint, int x0 = 0, int y0 = 0, int x1 = -1,
                       int y1 = -1) {
  if (x1 < 0) x1 = image.width;
  if (y1 < 0) y1 = image.height;
  PaintCount out;
  for (int y = std::max(0, y0); y < std::min(y1, image.height); ++y)
    for (int x = std::max(0, x0); x < std::min(x1, image.width); ++x)
      if (paint_of(image.at(x, y)) == paint) {
        ++out.pixels;
        out.sum_x += x;
        out.sum_y += y;
      }
  return out;
}

double luminance(const std::array<int, 3>& rgb) {
  return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
}

// Median luminance of the floor pixels (not figure, not text) seen on a ring of floor points
// around `centre` (world), between `inner` and `outer` from it.
template <typename Project>
double floor_luminance_around(const Image& image, Project&& project, const glm::dvec3& centre,
                              double inner, double outer) {
  std::vector<double> values;
  for (int ring = 0; ring <= 6; ++ring)
    for (int step = 0; step < 48; ++step) {
      const double r = inner + (outer - inner) * ring / 6.0;
      const double angle = 2.0 * 3.141592653589793 * step / 48.0;
      const glm::dvec2 pixel =
          project(centre + glm::dvec3(r * std::cos(angle), 0.0, r * std::sin(angle)));
      const int x = static_cast<int>(std::lround(pixel.x));
      const int y = static_cast<int>(std::lround(pixel.y));
      if (!image.inside(x, y) || paint_of(image.at(x, y)) != Paint::none) continue;
      values.push_back(luminance(image.at(x, y)));
    }
  if (values.size() < 10) return -1.0;
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

double body_height(const Joints& joints) {
  double low = 1e300, high = -1e300;
  for (const glm::dvec3& tip : joints.tips)
    low = std::min(low, tip.y), high = std::max(high, tip.y);
  return high - low;
}

TEST_F(ViewerFeatures, ShadowDarkensTheFloorUnderAPlantedFoot) {
  // Find a time at which a toe is on the floor (the lowest the clip's toes go).
  const protocol::ClipInfo info = clip_info("run");
  double planted_time = 0.0;
  std::string planted_bone;
  double lowest = 1e300;
  for (double t = 0.2; t < info.duration_s - 0.2; t += 0.05)
    for (const char* bone : {"ltoes", "rtoes"}) {
      const double y = joints_at("run", "fit", t).tip(bone).y;
      if (y < lowest) lowest = y, planted_time = t, planted_bone = bone;
    }
  const Shot shot = take("run", planted_time, "--mode fit", "shadow");
  const Joints joints = joints_at("run", "fit", planted_time);
  const double floor = shot.camera.at("floor_height").get<double>();
  const double height = body_height(joints);
  const glm::dvec3 toe = joints.tip(planted_bone);
  ASSERT_LT(toe.y - floor, 0.03 * height) << planted_bone << " is not on the floor";

  // The floor just around the toe against the floor a stride in front of the figure (towards
  // the camera), where nothing casts a shadow.
  const glm::dvec3 eye(shot.camera.at("eye")[0].get<double>(), 0.0,
                       shot.camera.at("eye")[2].get<double>());
  const glm::dvec3 toward_camera = glm::normalize(glm::dvec3(eye.x - toe.x, 0.0, eye.z - toe.z));
  const glm::dvec3 under_toe(toe.x, floor, toe.z);
  const glm::dvec3 open_floor = under_toe + 0.6 * height * toward_camera;
  const auto project = [&](const glm::dvec3& world) { return shot.project(world); };
  const double shadow =
      floor_luminance_around(shot.image, project, under_toe, 0.02 * height, 0.05 * height);
  const double open =
      floor_luminance_around(shot.image, project, open_floor, 0.02 * height, 0.05 * height);
  std::printf(
      "t=%.2f %s at (%.1f, %.1f, %.1f), floor %.2f: floor luminance %.1f around the "
      "toe, %.1f on open floor\n",
      planted_time, planted_bone.c_str(), toe.x, toe.y, toe.z, floor, shadow, open);
  ASSERT_GE(shadow, 0.0) << "no floor pixels around the toe";
  ASSERT_GE(open, 0.0);
  EXPECT_LT(shadow, open - 10.0) << "no contact shadow under the planted " << planted_bone;
}

TEST_F(ViewerFeatures, LeftAndRightLimbsHaveTheirOwnColours) {
  const double time = 0.5;
  const Shot shot = take("run", time, "--mode fit", "sides");
  const Joints joints = joints_at("run", "fit", time);
  const auto paint_near = [&](const std::string& bone, Paint wanted) {
    const glm::dvec2 pixel = shot.project(joints.middle(bone));
    int found = 0;
    for (int dy = -3; dy <= 3; ++dy)
      for (int dx = -3; dx <= 3; ++dx) {
        const int x = static_cast<int>(pixel.x) + dx, y = static_cast<int>(pixel.y) + dy;
        if (shot.image.inside(x, y) && paint_of(shot.image.at(x, y)) == wanted) ++found;
      }
    return found;
  };
  // Thighs: the shins may hide each other at mid-stride, the femurs are apart at t=0.5.
  EXPECT_GT(paint_near("lfemur", Paint::left), 0) << "the left thigh is not in the left colour";
  EXPECT_GT(paint_near("rfemur", Paint::right), 0) << "the right thigh is not in the right colour";
  EXPECT_EQ(paint_near("lfemur", Paint::right), 0);
  EXPECT_GT(paint_near("lowerback", Paint::centre), 0) << "the spine is not in the centre colour";
  const int left = count_paint(shot.image, Paint::left).pixels;
  const int right = count_paint(shot.image, Paint::right).pixels;
  std::printf("left-colour pixels %d, right-colour pixels %d\n", left, right);
  EXPECT_GT(left, 150);
  EXPECT_GT(right, 150);
}

TEST_F(ViewerFeatures, PartsUnderTheFloorAreTinted) {
  const double time = 0.6;
  // The floor is the main clip's; the sunk copy beside it goes 3 units through it.
  const Shot sunk = take("run", time, "--mode fit --compare sunk", "sunk");
  const Shot level = take("run", time, "--mode fit --compare run", "level");
  const PaintCount tinted = count_paint(sunk.image, Paint::under_floor);
  const int tinted_level = count_paint(level.image, Paint::under_floor).pixels;
  std::printf("under-floor pixels: %d with the sunk clip, %d with the level one\n", tinted.pixels,
              tinted_level);
  EXPECT_GT(tinted.pixels, 40) << "the sunk figure's feet are not tinted";
  EXPECT_EQ(tinted_level, 0) << "a figure on the floor has tinted parts";
  // The tint is on the sunk figure (the right one), at its feet, not on the main figure.
  ASSERT_GT(tinted.pixels, 0);
  const PaintCount compare = count_paint(sunk.image, Paint::compare);
  const PaintCount main = count_paint(sunk.image, Paint::left);
  ASSERT_GT(compare.pixels, 0);
  EXPECT_GT(tinted.centroid().x, main.centroid().x);
  EXPECT_GT(tinted.centroid().y, compare.centroid().y) << "tint above the sunk figure's middle";
}

TEST_F(ViewerFeatures, CompareDrawsASecondFigureBesideOrOverTheFirst) {
  const double time = 0.5;
  const Shot alone = take("run", time, "--mode fit", "alone");
  const Shot side = take("run", time, "--mode fit --compare sunk", "side");
  const Shot overlay =
      take("run", time, "--mode fit --compare sunk --compare-layout overlay", "overlay");
  EXPECT_EQ(count_paint(alone.image, Paint::compare).pixels, 0);
  const auto main_of = [](const Image& image) {
    PaintCount all;
    for (const Paint paint : {Paint::left, Paint::centre, Paint::right}) {
      const PaintCount part = count_paint(image, paint);
      all.pixels += part.pixels, all.sum_x += part.sum_x, all.sum_y += part.sum_y;
    }
    return all;
  };
  const PaintCount side_main = main_of(side.image);
  const PaintCount side_compare = count_paint(side.image, Paint::compare);
  const PaintCount over_main = main_of(overlay.image);
  const PaintCount over_compare = count_paint(overlay.image, Paint::compare);
  std::printf(
      "side: main %d px at x %.0f, compare %d px at x %.0f; overlay: main %d px at x "
      "%.0f, compare %d px at x %.0f\n",
      side_main.pixels, side_main.centroid().x, side_compare.pixels, side_compare.centroid().x,
      over_main.pixels, over_main.centroid().x, over_compare.pixels, over_compare.centroid().x);
  ASSERT_GT(side_main.pixels, 300);
  ASSERT_GT(side_compare.pixels, 300);
  ASSERT_GT(over_compare.pixels, 150);
  EXPECT_GT(side_compare.centroid().x - side_main.centroid().x, 60.0)
      << "side by side: the compare figure is not to the right of the first";
  EXPECT_LT(std::abs(over_compare.centroid().x - over_main.centroid().x), 20.0)
      << "overlay: the compare figure is not on the first";
}

TEST_F(ViewerFeatures, HudShowsTheTimeAndBoneNamesAppearOnDemand) {
  const Shot early = take("run", 0.30, "--mode fit --hud", "hud-early");
  const Shot late = take("run", 0.75, "--mode fit --hud", "hud-late");
  const Shot plain = take("run", 0.30, "--mode fit", "plain");
  // The HUD sits in the top-right corner.
  const int x0 = kWidth - 220, y1 = 70;
  const int early_text = count_paint(early.image, Paint::text, x0, 0, kWidth, y1).pixels;
  const int late_text = count_paint(late.image, Paint::text, x0, 0, kWidth, y1).pixels;
  const int plain_text = count_paint(plain.image, Paint::text, x0, 0, kWidth, y1).pixels;
  int changed = 0;
  for (int y = 0; y < y1; ++y)
    for (int x = x0; x < kWidth; ++x)
      if ((paint_of(early.image.at(x, y)) == Paint::text) !=
          (paint_of(late.image.at(x, y)) == Paint::text))
        ++changed;
  std::printf("HUD text pixels %d at 0.30 s, %d at 0.75 s (%d differ), %d without --hud\n",
              early_text, late_text, changed, plain_text);
  EXPECT_GT(early_text, 80);
  EXPECT_GT(late_text, 80);
  EXPECT_EQ(plain_text, 0);
  EXPECT_GT(changed, 20) << "the HUD does not change with the time";

  const Shot named = take("run", 0.30, "--mode fit --bone-names", "names");
  const int label_text = count_paint(named.image, Paint::text, 0, y1, kWidth, kHeight).pixels;
  const int no_label_text = count_paint(plain.image, Paint::text, 0, y1, kWidth, kHeight).pixels;
  std::printf("bone-name text pixels %d, without --bone-names %d\n", label_text, no_label_text);
  EXPECT_GT(label_text, 200);
  EXPECT_EQ(no_label_text, 0);
}

TEST_F(ViewerFeatures, TrailsFollowTheFeetAndTheRootBehindTheFigure) {
  const double time = 1.0;
  const Shot with = take("run", time, "--mode fit --trails 0.6", "trails");
  const Shot without = take("run", time, "--mode fit", "no-trails");
  const Joints joints = joints_at("run", "fit", time);
  double min_x = 1e9, max_x = -1e9;
  for (const glm::dvec3& tip : joints.tips) {
    const glm::dvec2 pixel = with.project(tip);
    min_x = std::min(min_x, pixel.x), max_x = std::max(max_x, pixel.x);
  }
  // Trail colours (the sides' red and green, the root's near-white) beside the figure's box.
  const auto beside = [&](const Image& image) {
    int count = 0;
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x) {
        if (x >= min_x - 6.0 && x <= max_x + 6.0) continue;
        const Paint paint = paint_of(image.at(x, y));
        if (paint == Paint::left || paint == Paint::right || paint == Paint::text) ++count;
      }
    return count;
  };
  const int trail_pixels = beside(with.image);
  const int plain_pixels = beside(without.image);
  std::printf("trail pixels beside the figure: %d with --trails 0.6, %d without\n", trail_pixels,
              plain_pixels);
  EXPECT_GT(trail_pixels, 150);
  EXPECT_EQ(plain_pixels, 0);
}

TEST_F(ViewerFeatures, LoopGhostSitsOnThePoseItCameFrom) {
  const protocol::ClipInfo info = clip_info("run");
  ASSERT_TRUE(info.loop.has_loop);
  // Mid-cycle, several cycles on: the loop is the recording there, moved by three strides.
  const double time = 3.5 * info.loop.period_s;
  const Shot shot = take("run", time, "--mode loop --ghost", "ghost");
  const Joints joints = joints_at("run", "loop", time);
  double min_x = 1e9, min_y = 1e9, max_x = -1e9, max_y = -1e9;
  for (const glm::dvec3& tip : joints.tips) {
    const glm::dvec2 pixel = shot.project(tip);
    min_x = std::min(min_x, pixel.x), max_x = std::max(max_x, pixel.x);
    min_y = std::min(min_y, pixel.y), max_y = std::max(max_y, pixel.y);
  }
  const double pad = 0.08 * (max_y - min_y) + 4.0;
  const int inside = count_paint(shot.image, Paint::ghost, static_cast<int>(min_x - pad),
                                 static_cast<int>(min_y - pad), static_cast<int>(max_x + pad),
                                 static_cast<int>(max_y + pad))
                         .pixels;
  const int all = count_paint(shot.image, Paint::ghost).pixels;
  std::printf("ghost pixels: %d on the loop pose's box, %d elsewhere\n", inside, all - inside);
  EXPECT_GT(inside, 50) << "no ghost on the figure";
  EXPECT_LT(all - inside, 10) << "the ghost is away from the loop pose";
}

// RMS distance between the loop's joints at `time` and the raw frame the viewer takes as their
// source (loop_source.hpp) through `window`, moved onto the cycle.
double ghost_rms(const Joints& loop, const Joints& cycle_zero, const Joints& cycle_start,
                 const std::function<Joints(double)>& raw_at, const LoopSourceWindow& window,
                 const protocol::ClipInfo& info, double time) {
  const LoopPhase phase = loop_phase(time, info.loop.period_s);
  const std::optional<double> raw_time = loop_source_time(window, info.fps, phase.phase_s);
  if (!raw_time) return -1.0;
  const Joints raw = raw_at(*raw_time);
  PoseFrame frame;
  frame.origins = raw.origins;
  frame.tips = raw.tips;
  const PoseFrame moved =
      move_onto_cycle(frame, cycle_zero.origins.at(0), cycle_start.origins.at(0), phase.cycle,
                      info.loop.yaw_per_cycle_rad);
  double sum = 0.0;
  for (std::size_t i = 0; i < loop.tips.size(); ++i) {
    const glm::dvec3 d = moved.tips.at(i) - loop.tips[i];
    sum += glm::dot(d, d);
  }
  return std::sqrt(sum / static_cast<double>(loop.tips.size()));
}

TEST_F(ViewerFeatures, CLIPSLoopWindowIsWhereTheLoopCameFrom) {
  const protocol::ClipInfo info = clip_info("run");
  ASSERT_TRUE(info.loop.has_loop);
  const LoopSourceWindow window{static_cast<int>(info.loop.first_frame),
                                static_cast<int>(info.loop.last_frame), info.loop.transition_s};
  // A recorded window: its frames span exactly one cycle.
  EXPECT_EQ(info.loop.transition_s, 0.0);
  EXPECT_NEAR((window.last_frame - window.first_frame) / info.fps, info.loop.period_s, 1e-9);
  // Mid-cycle, three cycles on, away from the seam's cross-fade: the loop is the recording.
  const double time = 3.5 * info.loop.period_s;
  const Joints loop = joints_at("run", "loop", time);
  const Joints cycle_zero = joints_at("run", "loop", 0.0);
  const Joints cycle_start = joints_at("run", "loop", 3.0 * info.loop.period_s);
  const auto raw_at = [&](double raw_time) { return joints_at("run", "raw", raw_time); };
  const double height = body_height(loop);
  const double right = ghost_rms(loop, cycle_zero, cycle_start, raw_at, window, info, time);
  std::printf("ghost vs loop RMS %.4g (body height %.3g)\n", right, height);
  EXPECT_GE(right, 0.0);
  EXPECT_LT(right, 0.01 * height) << "the window's frames are not the loop's";
  // A window a few frames off puts the ghost visibly away from the loop pose.
  int shifts_tried = 0;
  for (const int shift : {-4, 4}) {
    const LoopSourceWindow off{window.first_frame + shift, window.last_frame + shift, 0.0};
    if (off.first_frame < 0 || off.last_frame >= static_cast<int>(info.frame_count)) continue;
    ++shifts_tried;
    const double wrong = ghost_rms(loop, cycle_zero, cycle_start, raw_at, off, info, time);
    std::printf("window shifted by %d frames: RMS %.4g\n", shift, wrong);
    EXPECT_GT(wrong, 5.0 * right + 0.01 * height) << "shift " << shift;
  }
  EXPECT_GT(shifts_tried, 0);
}

}  // namespace
}  // namespace mocap::viewer
