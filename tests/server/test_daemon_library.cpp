// mocapd's [library]: a clip folder served whole. The scan's names and ASF pairing (same stem,
// CMU prefix before '_', the folder's only ASF), the files it skips and why (no ASF, an
// ambiguous one, a corrupt AMC at build), the [library] keys' checks, and a real mocapd
// serving the tree: its poses are those of the same files built in process, and a reload picks
// up a file added since.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "clip_store.hpp"
#include "config.hpp"
#include "config_library.hpp"
#include "config_test_support.hpp"
#include "daemon_harness.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/synth.hpp"
#include "pose_service.hpp"

namespace mocap::test {
namespace {

// A one-joint BVH (a root and one leg), 3 frames at 4 fps.
constexpr const char* kLegBvh =
    "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition "
    "Zrotation Xrotation Yrotation\n JOINT Leg\n {\n  OFFSET 0 -10 0\n  CHANNELS 3 Zrotation "
    "Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 -5 0\n  }\n }\n}\nMOTION\nFrames: 3\n"
    "Frame Time: 0.25\n0 0 0 0 0 0 0 0 0\n1 2 3 90 0 0 0 0 0\n1 2 3 0 0 0 90 0 0\n";

void write_file(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

// lib/
//   10/10.asf  10/10_01.amc (walk)  10/10_02.amc (run)  10/10_03.amc (cut short: corrupt)
//   deep/nested/body.asf  deep/nested/take.amc     (the folder's only ASF)
//   two/a.asf  two/b.asf  two/c.amc                (ambiguous: skipped at scan)
//   lonely/x.amc                                   (no ASF: skipped at scan)
//   leg.bvh
struct LibraryTree {
  std::filesystem::path dir = make_temp_dir();
  std::filesystem::path lib = dir / "lib";
  motion::AsfSkeleton asf = motion::make_synthetic_skeleton();

  LibraryTree() {
    const std::string skeleton = motion::write_asf(asf);
    const std::string walk =
        motion::write_amc(motion::make_synthetic_motion(asf, motion::SynthKind::walk, 0.5), asf);
    const std::string run =
        motion::write_amc(motion::make_synthetic_motion(asf, motion::SynthKind::run, 0.5), asf);
    write_file(lib / "10/10.asf", skeleton);
    write_file(lib / "10/10_01.amc", walk);
    write_file(lib / "10/10_02.amc", run);
    write_file(lib / "10/10_03.amc", walk.substr(0, walk.size() / 2 + 7));
    write_file(lib / "deep/nested/body.asf", skeleton);
    write_file(lib / "deep/nested/take.amc", run);
    write_file(lib / "two/a.asf", skeleton);
    write_file(lib / "two/b.asf", skeleton);
    write_file(lib / "two/c.amc", walk);
    write_file(lib / "lonely/x.amc", walk);
    write_file(lib / "leg.bvh", kLegBvh);
    write_file(dir / "mocapd.toml", "[library]\npath = \"lib\"\nfit_tolerance = 0.02\n");
  }
  ~LibraryTree() {
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  }
};

std::vector<std::string> names_of(const std::vector<daemon::ClipSpec>& specs) {
  std::vector<std::string> names;
  for (const auto& spec : specs) names.push_back(spec.name);
  return names;
}

std::string why_skipped(const std::vector<daemon::SkippedFile>& skipped,
                        const std::filesystem::path& file) {
  for (const auto& entry : skipped)
    if (entry.file == file) return entry.why;
  return "(not skipped)";
}

TEST(Library, ScanPairsEachAmcWithItsFoldersAsfAndSkipsTheRestByName) {
  const LibraryTree tree;
  const daemon::ServerConfig config = daemon::load_config_file(tree.dir / "mocapd.toml");
  EXPECT_EQ(names_of(config.clips), (std::vector<std::string>{"10/10_01", "10/10_02", "10/10_03",
                                                              "deep/nested/take", "leg"}));
  for (const auto& clip : config.clips) {
    EXPECT_TRUE(clip.skip_on_error) << clip.name;
    EXPECT_EQ(clip.fit_tolerance, 0.02) << clip.name;
  }
  EXPECT_EQ(config.clips[0].skeleton, tree.lib / "10/10.asf");             // CMU: prefix before '_'
  EXPECT_EQ(config.clips[3].skeleton, tree.lib / "deep/nested/body.asf");  // the only one
  EXPECT_TRUE(config.clips[4].skeleton.empty());                           // a BVH
  ASSERT_EQ(config.library_skipped.size(), 2u);
  EXPECT_EQ(why_skipped(config.library_skipped, tree.lib / "lonely/x.amc"),
            "no .asf skeleton in its folder");
  EXPECT_NE(why_skipped(config.library_skipped, tree.lib / "two/c.amc").find("ambiguous"),
            std::string::npos);

  // The corrupt AMC is left out at build, with its file:line; the rest is served.
  const auto set = daemon::build_clip_set(config.clips, 2);
  ASSERT_EQ(set->clips().size(), 4u);
  EXPECT_EQ(set->find("10/10_03"), nullptr);
  ASSERT_EQ(set->skipped().size(), 1u);
  EXPECT_EQ(set->skipped()[0].file, tree.lib / "10/10_03.amc");
  EXPECT_NE(set->skipped()[0].why.find((tree.lib / "10/10_03.amc").string() + ":"),
            std::string::npos)
      << set->skipped()[0].why;
}

TEST(Library, SameStemAsfWinsAndAClashingNameIsSkipped) {
  const LibraryTree tree;
  write_file(tree.lib / "two/c.asf", motion::write_asf(tree.asf));  // now c.amc pairs with it
  write_file(tree.lib / "leg.BVH", kLegBvh);                        // "leg" twice: neither served
  const daemon::ServerConfig config = daemon::load_config_file(tree.dir / "mocapd.toml");
  const auto names = names_of(config.clips);
  EXPECT_NE(std::find(names.begin(), names.end(), "two/c"), names.end());
  EXPECT_EQ(std::find(names.begin(), names.end(), "leg"), names.end());
  EXPECT_NE(why_skipped(config.library_skipped, tree.lib / "leg.bvh").find("share its clip name"),
            std::string::npos);
}

TEST(Library, ConfigErrorsAreLocated) {
  using daemon::error_of;
  EXPECT_EQ(error_of("[library]\nfps = 60\n"),
            "test.toml:1:1: library.path: missing (the [library] table needs a folder)");
  EXPECT_EQ(error_of("[library]\npath = \"x\"\nfps = 0\n"),
            "test.toml:3:7: library.fps: must be finite and > 0, got 0");
  EXPECT_EQ(error_of("[library]\npath = \"x\"\nloops = \"auto\"\n"),
            "test.toml:3:9: library.loops: unknown key");
  EXPECT_NE(error_of("[library]\npath = \"x\"\nloop = \"1:1\"\n")
                .find("test.toml:3:8: library.loop: \"1:1\": the end frame"),
            std::string::npos);
  EXPECT_NE(error_of("[library]\npath = \"/nonexistent/mocapd-library\"\n")
                .find("test.toml:2:8: library.path: /nonexistent/mocapd-library is not a readable "
                      "folder"),
            std::string::npos);
  EXPECT_EQ(error_of("[server]\nload_threads = 257\n"),
            "test.toml:2:16: server.load_threads: must be in 0..256, got 257");
  EXPECT_EQ(error_of("library = 3\n"), "test.toml:1:11: library: expected a table, got integer");
  // A [[clip]] of a library clip's name: an error at the table.
  const LibraryTree tree;
  write_file(tree.dir / "clash.toml",
             "[library]\npath = \"lib\"\n\n[[clip]]\nname = \"leg\"\nmotion = \"lib/leg.bvh\"\n");
  try {
    (void)daemon::load_config_file(tree.dir / "clash.toml");
    ADD_FAILURE() << "a [[clip]] named like a library clip was accepted";
  } catch (const daemon::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("clash.toml:4:1: clip \"leg\": the library"),
              std::string::npos)
        << e.what();
  }
}

TEST(Library, ReferenceConfigDocumentsTheLibraryKeysAtTheirDefaults) {
  const std::string text = daemon::reference_config_text();
  EXPECT_NE(text.find("\nload_threads = 0\n"), std::string::npos);
  EXPECT_EQ(daemon::parse_config("", "empty.toml").load_threads, 0u);
  // The commented-out [library] block, uncommented, on a folder "clips" holding one BVH.
  std::istringstream lines(text);
  std::string block;
  bool inside = false;
  for (std::string line; std::getline(lines, line);) {
    if (line == "# [library]") inside = true;
    if (!inside) continue;
    if (!line.starts_with("#")) break;
    block += line.substr(std::min<std::size_t>(2, line.size())) + "\n";
  }
  ASSERT_FALSE(block.empty()) << "the reference config has no \"# [library]\" block";
  const LibraryTree tree;
  write_file(tree.dir / "clips/leg.bvh", kLegBvh);
  const daemon::ServerConfig config = daemon::parse_config(block, "reference.toml", tree.dir);
  ASSERT_TRUE(config.library.has_value());
  const daemon::LibrarySettings defaults;
  EXPECT_EQ(config.library->path, tree.dir / "clips");
  EXPECT_EQ(config.library->fps, defaults.fps);
  EXPECT_EQ(config.library->fit_tolerance, defaults.fit_tolerance);
  EXPECT_EQ(config.library->loop.kind, defaults.loop.kind);
  // And those are the [[clip]] defaults.
  const daemon::ClipSpec clip;
  EXPECT_EQ(defaults.fps, clip.fps);
  EXPECT_EQ(defaults.fit_tolerance, clip.fit_tolerance);
  EXPECT_EQ(defaults.loop.kind, clip.loop.kind);
  ASSERT_EQ(names_of(config.clips), std::vector<std::string>{"leg"});
}

const protocol::Poses& poses_of(const protocol::Message& reply) {
  EXPECT_TRUE(std::holds_alternative<protocol::Poses>(reply.body));
  static const protocol::Poses none;
  const auto* poses = std::get_if<protocol::Poses>(&reply.body);
  return poses ? *poses : none;
}

TEST(DaemonLibrary, ServesTheTreeAsBuiltInProcessAndAReloadAddsAFile) {
  const LibraryTree tree;
  DaemonProcess daemon(
      {"--listen", "127.0.0.1:0", "--config", (tree.dir / "mocapd.toml").string()});
  Client client(daemon.endpoints().at(0));
  client.handshake();
  const auto list_names = [&](std::uint32_t id) {
    client.send(id, protocol::ListClips{});
    const auto reply = client.expect_reply(id);
    std::vector<std::string> names;
    if (const auto* clips = std::get_if<protocol::Clips>(&reply.body))
      for (const auto& clip : clips->clips) names.push_back(clip.name);
    return names;
  };
  EXPECT_EQ(list_names(2),
            (std::vector<std::string>{"10/10_01", "10/10_02", "deep/nested/take", "leg"}));

  // Fit-mode world tips: the daemon's fit is the in-process fit of the same file and settings.
  const auto built =
      daemon::build_clip_set(daemon::load_config_file(tree.dir / "mocapd.toml").clips, 1);
  std::uint32_t id = 3;
  for (const char* name : {"10/10_02", "deep/nested/take", "leg"}) {
    protocol::Query query;
    query.clip = name;
    query.mode = protocol::QueryMode::fit;
    query.kind = protocol::PoseKind::world_tips;
    query.times = {0.0, 0.13, 0.37};
    client.send(id, query);
    const auto reply = client.expect_reply(id++);
    const auto& served = poses_of(reply).values;
    const auto clip = built->find(name);
    ASSERT_TRUE(clip) << name;
    protocol::PoseLayout layout;
    ASSERT_FALSE(daemon::make_layout(*clip, query.kind, false, {}, "QUERY", layout).has_value());
    daemon::LayoutSampler sampler(clip, layout, query.mode);
    std::vector<double> expected(sampler.values_per_pose() * query.times.size());
    for (std::size_t t = 0; t < query.times.size(); ++t)
      sampler.sample(query.times[t], std::span(expected).subspan(t * sampler.values_per_pose(),
                                                                 sampler.values_per_pose()));
    EXPECT_EQ(served, expected) << name;
  }

  write_file(tree.lib / "more/again.bvh", kLegBvh);
  client.send(id, protocol::Reload{});
  const auto reloaded = client.expect_reply(id++, std::chrono::seconds(20));
  EXPECT_FALSE(std::holds_alternative<protocol::Error>(reloaded.body));
  EXPECT_EQ(list_names(id++), (std::vector<std::string>{"10/10_01", "10/10_02", "deep/nested/take",
                                                        "leg", "more/again"}));

  // A library folder gone is a config error: the reload is refused, the clips keep serving.
  std::filesystem::rename(tree.lib, tree.dir / "moved");
  client.send(id, protocol::Reload{});
  const auto refused = client.expect_reply(id++, std::chrono::seconds(20));
  ASSERT_TRUE(std::holds_alternative<protocol::Error>(refused.body));
  EXPECT_NE(std::get<protocol::Error>(refused.body).text.find("is not a readable folder"),
            std::string::npos)
      << std::get<protocol::Error>(refused.body).text;
  EXPECT_EQ(list_names(id++).size(), 5u);
}

TEST(DaemonLibrary, SigtermDuringALibraryReloadDoesNotWaitForTheLoad) {
  const LibraryTree tree;
  // 500 one-second walks, built on one thread: a load far longer than one clip's build.
  const std::filesystem::path big = tree.dir / "big";
  write_file(big / "walk.asf", motion::write_asf(tree.asf));
  const std::string walk = motion::write_amc(
      motion::make_synthetic_motion(tree.asf, motion::SynthKind::walk, 1.0), tree.asf);
  constexpr std::size_t kClips = 500;
  for (std::size_t i = 0; i < kClips; ++i) write_file(big / fmt::format("walk_{:03}.amc", i), walk);
  // What a few of them cost here (an ASan build is ~10x slower): the bound scales with it.
  daemon::LibrarySettings settings;
  settings.path = big;
  daemon::LibraryScan scan = daemon::scan_library(settings);
  scan.clips.resize(4);
  const auto started = std::chrono::steady_clock::now();
  (void)daemon::build_clip_set(scan.clips, 1);
  const auto four = std::chrono::steady_clock::now() - started;

  write_file(tree.dir / "one.toml",
             "[server]\nload_threads = 1\n\n[[clip]]\nname = \"leg\"\nmotion = \"lib/leg.bvh\"\n");
  DaemonProcess daemon({"--listen", "127.0.0.1:0", "--config", (tree.dir / "one.toml").string()});
  Client client(daemon.endpoints().at(0));
  client.handshake();
  write_file(tree.dir / "one.toml", "[library]\npath = \"big\"\n");
  client.send(2, protocol::Reload{});
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the scan done, clips building
  const auto sent = std::chrono::steady_clock::now();
  daemon.signal(SIGTERM);
  const auto bound = std::max(std::chrono::milliseconds(1500),
                              std::chrono::duration_cast<std::chrono::milliseconds>(four * 20));
  EXPECT_EQ(daemon.wait_exit(bound), 0)
      << "mocapd did not exit within " << bound.count() << " ms of SIGTERM (the whole load: about "
      << std::chrono::duration_cast<std::chrono::milliseconds>(four * kClips / 4).count() << " ms)";
  EXPECT_LT(std::chrono::steady_clock::now() - sent, bound);
}

TEST(DaemonLibrary, ALibraryWithNothingServableStopsTheStart) {
  const LibraryTree tree;
  write_file(tree.dir / "empty.toml", "[library]\npath = \"lib/lonely\"\n");
  DaemonProcess daemon({"--config", (tree.dir / "empty.toml").string()}, false);
  EXPECT_EQ(daemon.wait_exit(), 2);  // a configuration error
}

}  // namespace
}  // namespace mocap::test
