// What the readers refuse beyond syntax, so that whatever loads can be evaluated and served:
// numbers whose derived values would overflow, limit pairs with min > max, names that are not
// UTF-8, callers' bone and name limits, and files that are not regular files.

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/parse_error.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/read_whole_file.hpp"
#include "mocap/motion/skeleton.hpp"
#include "parse_test_support.hpp"

namespace mocap::motion {
namespace {

using test::chain_asf;
using test::expect_asf_error_at;
using test::expect_parse_error;
using test::kMiniAmc;
using test::kMiniAsf;
using test::position_of;
using test::replace_once;

// ---- numbers whose derived values overflow ---------------------------------------------

TEST(AsfLoadLimits, ExtremeDirectionOrLengthIsRefusedWhereItIsWritten) {
  // 1e308 is a finite double, but direction x length (and any sum of such offsets) is not.
  expect_asf_error_at(replace_once(kMiniAsf, "direction 0 0 1", "direction 1e308 1e308 1e308"),
                      "1e308", {"direction x", "'1e308'", "beyond +-1e+09"});
  expect_asf_error_at(replace_once(kMiniAsf, "length 1.5", "length 1e308"), "1e308",
                      {"bone length", "beyond"});
  expect_asf_error_at(replace_once(kMiniAsf, "position 0 0 0", "position 0 -2e9 0"), "-2e9",
                      {"root position y", "beyond"});
}

TEST(AsfLoadLimits, OffsetBeyondTheBoundIsRefusedAtTheLength) {
  // Each number is within the bound, their product is not.
  const std::string text = replace_once(kMiniAsf, "direction 0 -1 0\n     length 2\n",
                                        "direction 0 -1e5 0\n     length 1e5\n");
  expect_asf_error_at(text, "1e5\n", {"'hip'", "offset (direction x length)", "1e+10"});
}

TEST(AsfLoadLimits, RestPoseTipBeyondTheBoundIsRefusedAtTheBone) {
  // hip and femur each reach 6e8; femur's tip is 1.2e9 from the origin.
  std::string text = replace_once(kMiniAsf, "length 2\n", "length 6e8\n");
  text = replace_once(text, "length 7.5\n", "length 6e8\n");
  EXPECT_NO_THROW(parse_asf(replace_once(kMiniAsf, "length 2\n", "length 6e8\n")));
  expect_asf_error_at(text, "femur", {"'femur'", "rest-pose tip", "1.2e+09"});
  // The root position counts too: (8e8, 8e8, 0) is 1.13e9 from the origin.
  expect_asf_error_at(replace_once(kMiniAsf, "position 0 0 0", "position 8e8 8e8 0"),
                      "position 8e8", {"root position", "rest-pose tip"});
}

TEST(AsfLoadLimits, NegativeLengthIsRefusedWhereItIsWritten) {
  expect_asf_error_at(replace_once(kMiniAsf, "length 1.5", "length -1.5"), "-1.5",
                      {"bone length must be >= 0", "-1.5"});
}

TEST(AsfLoadLimits, LimitPairWithMinAboveMaxIsRefusedAtThePair) {
  expect_asf_error_at(replace_once(kMiniAsf, "(-45.0 90.0)", "(90.0 -45.0)"), "(90.0",
                      {"dof rz", "lower limit 90", "upper limit -45"});
  expect_asf_error_at(replace_once(kMiniAsf, "(-70.0 20.0)", "(inf -inf)"), "(inf",
                      {"dof rx", "lower limit inf"});
  // Equal bounds and open bounds are fine.
  const AsfSkeleton fine = parse_asf(
      replace_once(replace_once(kMiniAsf, "(-45.0 90.0)", "(5 5)"), "(-70.0 20.0)", "(-inf inf)"));
  EXPECT_EQ(fine.bones[3].limits[0].min, 5.0);
  EXPECT_TRUE(std::isinf(fine.bones[3].limits[1].max));
}

TEST(AmcLoadLimits, ValueBeyondTheBoundIsRefusedWhereItIsWritten) {
  const AsfSkeleton skeleton = parse_asf(kMiniAsf);
  test::expect_amc_error_at(replace_once(kMiniAmc, "root 1 2 3", "root 1e300 2 3"), skeleton,
                            "1e300", {"value 1 of bone 'root' (tx)", "'1e300'", "beyond"});
  test::expect_amc_error_at(replace_once(kMiniAmc, "femur 11 21 31", "femur 11 -3e9 31"), skeleton,
                            "-3e9", {"value 2 of bone 'femur' (ry)"});
}

// ---- names --------------------------------------------------------------------------------

TEST(AsfLoadLimits, NamesMustBeValidUtf8) {
  const std::string bad_bone = replace_once(kMiniAsf, "name hip", "name h\xffp");
  const test::TextPosition at = position_of(bad_bone, "h\xffp");
  // Located at the offending byte, and the message quotes it escaped (it stays UTF-8).
  expect_parse_error([&] { parse_asf(bad_bone); }, at.line, at.column + 1,
                     {"bone name 'h\\xffp'", "not valid UTF-8"});
  for (const char* bad : {"mi\xc3", "\xc0\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80"}) {
    SCOPED_TRACE(bad);
    const std::string text = replace_once(kMiniAsf, ":name mini", std::string(":name ") + bad);
    EXPECT_THROW(parse_asf(text), ParseError);
  }
  std::string umlaut_text(kMiniAsf);
  for (std::size_t hip; (hip = umlaut_text.find("hip")) != std::string::npos;)
    umlaut_text.replace(hip, 3,
                        "h\xc3\xbc"
                        "fte");
  EXPECT_EQ(parse_asf(umlaut_text).bones[1].name,
            "h\xc3\xbc"
            "fte");
}

TEST(AsfLoadLimits, ErrorTextsQuoteOnlyValidUtf8) {
  // A token cut at 40 bytes is cut between characters, and stray bytes are escaped.
  const std::string long_name(39, 'a');
  const std::string text =
      replace_once(kMiniAsf, "femur foot\n", "femur foot " + long_name + "\xc3\xa9\xfe\n");
  try {
    parse_asf(text);
    FAIL() << "expected ParseError";
  } catch (const ParseError& error) {
    const std::string message = error.message();
    EXPECT_NE(message.find("'" + long_name + "...'"), std::string::npos) << message;
  }
  try {
    parse_asf(replace_once(kMiniAsf, "dof rz rx", "dof rz r\x80"));
    FAIL() << "expected ParseError";
  } catch (const ParseError& error) {
    EXPECT_NE(error.message().find("'r\\x80'"), std::string::npos) << error.message();
  }
}

TEST(AsfLoadLimits, CallerLimitsOnBonesAndNamesAreLocated) {
  AsfReadOptions options;
  options.max_bones = 3;
  options.limit_reason = "the wire says so";
  // root, hip and femur fit; foot's block would be the fourth bone.
  expect_asf_error_at(std::string(kMiniAsf), "begin",
                      {"too many bones", "bone 4", "at most 3", "(the wire says so)"}, 2, options);
  options.max_bones = 4;
  EXPECT_EQ(parse_asf(kMiniAsf, "<memory>", options).bones.size(), 4u);

  AsfReadOptions names;
  names.max_name_bytes = 4;
  expect_asf_error_at(std::string(kMiniAsf), "femur", {"'femur'", "5 bytes", "at most 4"}, 0,
                      names);
  expect_asf_error_at(replace_once(kMiniAsf, ":name mini", ":name minis"), "minis",
                      {"skeleton name", "at most 4"}, 0, names);
}

TEST(AsfLoadLimits, SeventyThousandBonesStopAtTheLimitWhileParsing) {
  const std::string text = chain_asf(70000);  // 70001 bones with the root
  AsfReadOptions options;
  options.max_bones = 65535;
  // Bone block 65535 (counting from 1) would be bone 65536: refused before the hierarchy.
  const test::TextPosition at = position_of(text, "  begin\n    name b65535\n");
  expect_parse_error([&] { parse_asf(text, "<memory>", options); }, at.line, at.column + 2,
                     {"too many bones", "bone 65536", "at most 65535"});
}

TEST(AsfLoadLimits, LongChainsParseAndBuildInLinearTime) {
  // A 65534-deep chain: walking up the chain for every hierarchy line (or comparing every pair
  // of names in Skeleton) took seconds; both are linear now. Generous bound for a busy machine.
  const std::string text = chain_asf(65534);
  const auto started = std::chrono::steady_clock::now();
  const AsfSkeleton asf = parse_asf(text);
  const Skeleton skeleton(asf);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_EQ(skeleton.bone_count(), 65535u);
  EXPECT_EQ(skeleton.evaluation_order().back(), 65534);
  EXPECT_LT(seconds, 3.0);
}

// ---- the runtime objects refuse the same without a file ----------------------------------

TEST(SkeletonLimits, RefusesWhatTheReaderRefuses) {
  const AsfSkeleton good = parse_asf(kMiniAsf);
  const auto expect_refused = [](const AsfSkeleton& asf, std::string_view fragment) {
    try {
      Skeleton skeleton(asf);
      ADD_FAILURE() << "built a skeleton that should be refused (" << fragment << ")";
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find(fragment), std::string::npos) << error.what();
    }
  };
  AsfSkeleton direction = good;
  direction.bones[1].direction = glm::dvec3(1e308);
  expect_refused(direction, "direction component");
  AsfSkeleton offset = good;
  offset.bones[1].direction = glm::dvec3(0.0, -1e5, 0.0);
  offset.bones[1].length = 1e5;
  expect_refused(offset, "offset");
  AsfSkeleton reach = good;
  reach.bones[1].length = 6e8;
  reach.bones[2].length = 6e8;
  expect_refused(reach, "rest-pose tip");
  AsfSkeleton limits = good;
  limits.bones[2].limits[0] = {20.0, -20.0};
  expect_refused(limits, "min > max");
  AsfSkeleton position = good;
  position.root.position.z = -2e9;
  expect_refused(position, "root position");
}

TEST(RawClipLimits, RefusesValuesBeyondTheBoundAndServesOneFrame) {
  const AsfSkeleton asf = parse_asf(kMiniAsf);
  const Skeleton skeleton(asf);
  AmcMotion motion = parse_amc(kMiniAmc, asf);
  motion.values[0] = 1e300;  // root tx
  try {
    RawClip clip(skeleton, motion);
    ADD_FAILURE() << "accepted a root tx of 1e300";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("frame 0 (0-based), bone 'root' tx is beyond"),
              std::string::npos)
        << error.what();
  }

  // One frame: duration 0, and every time gives that frame.
  const AmcMotion one = parse_amc(test::mini_amc_first_frame(), asf);
  ASSERT_EQ(one.frame_count, 1u);
  const RawClip clip(skeleton, one);
  EXPECT_EQ(clip.duration(), 0.0);
  std::vector<LocalPose> pose(clip.bone_count());
  for (const double time : {-1.0, 0.0, 0.5, 100.0}) {
    RawSampleJob job;
    job.clip = &clip;
    job.time = time;
    job.output = pose;
    ASSERT_TRUE(job.Run());
    for (std::size_t b = 0; b < pose.size(); ++b)
      EXPECT_EQ(pose[b].rotation, clip.frame_pose(0)[b].rotation) << "t " << time;
  }
}

// ---- files that are not regular files ---------------------------------------------------

class SpecialFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "mocap-special-XXXXXX").string();
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // read_whole_file(path)'s ParseError message. A read that blocks (as opening a FIFO without
  // O_NONBLOCK does) is released after 10 s by opening the FIFO's write end, and fails the test.
  std::string error_reading(const std::filesystem::path& path) {
    auto reading = std::async(std::launch::async, [path]() -> std::string {
      try {
        read_whole_file(path);
        return "(read without error)";
      } catch (const ParseError& error) {
        EXPECT_EQ(error.where().file, path.string());
        return error.message();
      }
    });
    if (reading.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
      ADD_FAILURE() << "reading " << path << " blocked";
      const int writer = ::open(path.c_str(), O_WRONLY | O_NONBLOCK);
      if (writer >= 0) ::close(writer);
    }
    return reading.get();
  }

  std::filesystem::path dir_;
};

TEST_F(SpecialFiles, FifoIsRefusedWithoutBlocking) {
  const std::filesystem::path fifo = dir_ / "clip.amc";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0) << std::strerror(errno);
  const std::string message = error_reading(fifo);
  EXPECT_NE(message.find("it is a FIFO"), std::string::npos) << message;
  EXPECT_NE(message.find("regular file"), std::string::npos) << message;
  // The readers go through it.
  EXPECT_THROW(read_asf_file(fifo), ParseError);
  EXPECT_THROW(read_amc_file(fifo, parse_asf(kMiniAsf)), ParseError);
}

TEST_F(SpecialFiles, DevicesDirectoriesAndSocketsAreRefused) {
  EXPECT_NE(error_reading("/dev/zero").find("a character device"), std::string::npos);
  EXPECT_NE(error_reading(dir_).find("a directory"), std::string::npos);
  const std::filesystem::path socket_path = dir_ / "s.sock";
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, socket_path.c_str(), sizeof address.sun_path - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  EXPECT_NE(error_reading(socket_path).find("a socket"), std::string::npos);
  ::close(fd);
}

TEST_F(SpecialFiles, RegularFilesReadWhole) {
  const std::filesystem::path path = dir_ / "mini.asf";
  std::ofstream(path, std::ios::binary) << kMiniAsf;
  EXPECT_EQ(read_whole_file(path), kMiniAsf);
  std::ofstream(dir_ / "empty.amc", std::ios::binary).flush();
  EXPECT_EQ(read_whole_file(dir_ / "empty.amc"), "");
  // /proc files report size 0 but have contents.
  EXPECT_FALSE(read_whole_file("/proc/self/status").empty());
  test::expect_same_skeleton(read_asf_file(path), parse_asf(kMiniAsf));
}

}  // namespace
}  // namespace mocap::motion
