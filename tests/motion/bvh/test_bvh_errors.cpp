// Every way a BVH file is refused, each at its exact file:line:column with what was expected.

#include <gtest/gtest.h>

#include <string>

#include "bvh_test_support.hpp"

namespace mocap::motion::test {
namespace {

// Nine channels per frame: the root's six, the spine's three.
const std::string kBase =
    "HIERARCHY\n"                                                                 // 1
    "ROOT Hips\n"                                                                 // 2
    "{\n"                                                                         // 3
    "  OFFSET 0 0 0\n"                                                            // 4
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"  // 5
    "  JOINT Spine\n"                                                             // 6
    "  {\n"                                                                       // 7
    "    OFFSET 0 5 0\n"                                                          // 8
    "    CHANNELS 3 Zrotation Xrotation Yrotation\n"                              // 9
    "    End Site\n"                                                              // 10
    "    {\n"                                                                     // 11
    "      OFFSET 0 3 0\n"                                                        // 12
    "    }\n"                                                                     // 13
    "  }\n"                                                                       // 14
    "}\n"                                                                         // 15
    "MOTION\n"                                                                    // 16
    "Frames: 2\n"                                                                 // 17
    "Frame Time: 0.0333333\n"                                                     // 18
    "0 1 2 3 4 5 6 7 8\n"                                                         // 19
    "0 1 2 3 4 5 6 7 8\n";                                                        // 20

// kBase with its first `from` replaced by `to`.
std::string with(std::string_view from, std::string_view to, std::string text = kBase) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "test text lacks '" << from << "'";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// kBase cut after line `last` (its newline kept).
std::string first_lines(int last) {
  std::size_t at = 0;
  for (int line = 0; line < last; ++line) at = kBase.find('\n', at) + 1;
  return kBase.substr(0, at);
}

TEST(BvhErrors, TheBaseFileIsValid) {
  const BvhMotion bvh = parse_bvh(kBase);
  EXPECT_EQ(bvh.motion.frame_count, 2u);
  EXPECT_EQ(bvh.motion.channels_per_frame, 9u);
}

TEST(BvhErrors, AFrameWithTooFewOrTooManyValuesNamesTheFrameAndTheCounts) {
  // The last frame without its last value (and without a final newline).
  expect_bvh_error(kBase.substr(0, kBase.size() - 3), 20, 16,
                   {"frame 2 has 8 values, expected 9", "channels the HIERARCHY declares"});
  expect_bvh_error(with("0 1 2 3 4 5 6 7 8\n", "0 1 2 3 4 5 6 7 8 9 10\n"), 19, 19,
                   {"frame 1 has 11 values, expected 9"});
  // CRLF and tabs: the '\r' is no value and the columns count bytes of the line.
  std::string crlf;
  for (const char c : with("0 1 2 3 4 5 6 7 8\n", "0\t1 2 3 4 5 6 7\n")) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  expect_bvh_error(crlf, 19, 16, {"frame 1 has 8 values, expected 9"});
}

TEST(BvhErrors, NonFiniteAndHugeNumbers) {
  expect_bvh_error(with("0 1 2 3 4", "0 1 2 nan 4"), 19, 7,
                   {"non-finite value 'nan'", "Zrotation of joint 'Hips' in frame 1"});
  expect_bvh_error(with("0 1 2 3 4 5 6 7 8\n0", "0 1 2 3 4 5 6 7 8\n-inf"), 20, 1,
                   {"non-finite value '-inf'", "Xposition of joint 'Hips' in frame 2"});
  expect_bvh_error(with("0 1 2 3 4 5 6 7 8", "0 1 2 3 4 5 6 7 x8"), 19, 17,
                   {"non-numeric value 'x8'", "Yrotation of joint 'Spine' in frame 1"});
  expect_bvh_error(with("0 1 2 3 4", "0 1 2e9 3 4"), 19, 5,
                   {"Zposition of joint 'Hips' in frame 1", "'2e9' is beyond +-1e+09"});
  expect_bvh_error(with("OFFSET 0 5 0", "OFFSET 0 inf 0"), 8, 14,
                   {"non-finite value 'inf' for OFFSET y"});
  expect_bvh_error(with("OFFSET 0 5 0", "OFFSET 0 5 1e10"), 8, 16, {"OFFSET z '1e10' is beyond"});
  expect_bvh_error(with("OFFSET 0 5 0", "OFFSET 9e8 9e8 0"), 8, 5, {"OFFSET is", "long, beyond"});
  // A position channel is stored minus its OFFSET component: that too must stay in range.
  expect_bvh_error(with("OFFSET 0 0 0", "OFFSET 9e8 0 0", with("0 1 2 3", "-2e8 1 2 3")), 19, 1,
                   {"Xposition of joint 'Hips' in frame 1", "'-2e8' minus the OFFSET 9e+08"});
  // Chains whose rest-pose reach leaves the range (what Skeleton would refuse).
  expect_bvh_error(with("OFFSET 0 3 0", "OFFSET 0 6e8 0", with("OFFSET 0 5 0", "OFFSET 0 6e8 0")),
                   6, 9, {"joint 'Spine': its rest-pose tip may lie 1.2e+09"});
}

TEST(BvhErrors, MissingSections) {
  expect_bvh_error(first_lines(15), 15, 2, {"missing MOTION section", "'Frames: <count>'"});
  expect_bvh_error(first_lines(16), 16, 7, {"file ends after MOTION (line 16)", "Frames:"});
  expect_bvh_error(first_lines(17), 17, 10, {"file ends before 'Frame Time: <seconds>'"});
  expect_bvh_error("", 0, 0, {"empty file: expected 'HIERARCHY'"});
  expect_bvh_error(" \n\t\n", 0, 0, {"empty file"});
  expect_bvh_error(with("HIERARCHY\n", "\n"), 2, 1,
                   {"expected 'HIERARCHY' starting a BVH file, found 'ROOT'"});
  expect_bvh_error("HIERARCHY\nMOTION\n", 2, 1, {"MOTION before any ROOT"});
  expect_bvh_error(with("Frames: 2\n", ""), 17, 1,
                   {"expected 'Frames: <count>' after MOTION, found 'Frame'"});
  expect_bvh_error(with("Frame Time: 0.0333333\n", ""), 18, 1,
                   {"expected 'Frame Time: <seconds>' after the Frames line, found '0'"});
}

TEST(BvhErrors, ChannelCountsThatDisagreeWithTheNames) {
  expect_bvh_error(
      with("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 2 Zrotation Xrotation Yrotation"),
      9, 36, {"more channels than declared: CHANNELS 2 is followed by 3 names"});
  expect_bvh_error(
      with("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Zrotation Xrotation"), 9, 35,
      {"CHANNELS declares 3 channels but lists 2", "expected channel 3"});
  expect_bvh_error(with("CHANNELS 3 Zrotation", "CHANNELS 7 Zrotation"), 9, 14,
                   {"expected the channel count (0 to 6) after CHANNELS, found '7'"});
  expect_bvh_error(with("CHANNELS 3 Zrotation", "CHANNELS three Zrotation"), 9, 14,
                   {"found 'three'"});
  expect_bvh_error(with("Xrotation Yrotation\n", "Xrotation Wrotation\n"), 9, 36,
                   {"unknown channel name 'Wrotation'", "expected Xposition"});
}

TEST(BvhErrors, RepeatedChannels) {
  expect_bvh_error(
      with("Zrotation Yrotation Xrotation", "Zrotation Yrotation Zrotation"), 5, 64,
      {"the root's rotation channels repeat the Z axis", "axis_order", "names each axis once"});
  expect_bvh_error(
      with("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Zrotation Xrotation Zrotation"),
      9, 36, {"channel 'Zrotation' listed twice for 'Spine'"});
  expect_bvh_error(with("Xposition Yposition Zposition", "Xposition Xposition Zposition"), 5, 24,
                   {"channel 'Xposition' listed twice for 'Hips'"});
}

TEST(BvhErrors, FrameCountsThatDisagreeWithTheFrameLines) {
  expect_bvh_error(with("Frames: 2", "Frames: 3"), 17, 9,
                   {"'Frames:' declares 3 frames but the file has 2 frame lines"});
  expect_bvh_error(with("Frames: 2", "Frames: 1"), 20, 1,
                   {"frame 2 is beyond the 1 declared by 'Frames:' at line 17"});
  expect_bvh_error(with("Frames: 2", "Frames: 0"), 17, 9,
                   {"expected the frame count (a whole number >= 1)", "found '0'"});
  expect_bvh_error(with("Frames: 2", "Frames: two"), 17, 9, {"found 'two'"});
  expect_bvh_error(with("Frames: 2", "Frames: 2 3"), 17, 11,
                   {"unexpected '3' after the frame count"});
}

TEST(BvhErrors, FrameTimesThatAreNotPositiveFiniteNumbers) {
  for (const char* bad : {"0", "-0.01", "abc", "inf", "nan", "1e-320"}) {
    expect_bvh_error(with("0.0333333", bad), 18, 13,
                     {"expected the frame time in seconds (a positive finite number)"});
  }
  expect_bvh_error(with("Frame Time: 0.0333333", "Frame Time:"), 18, 12, {"found ''"});
}

TEST(BvhErrors, CollidingJointNames) {
  expect_bvh_error(with("JOINT Spine", "JOINT Hips"), 6, 9,
                   {"duplicate joint name 'Hips' (first declared at line 2)"});
  // A joint named like the link bone generated for the root's child Spine, after it...
  const std::string link_then_joint =
      with("  }\n}\n", "  }\n  JOINT Hips:Spine\n  {\n    OFFSET 0 0 0\n  }\n}\n");
  expect_bvh_error(link_then_joint, 15, 9,
                   {"bone name 'Hips:Spine' is taken twice",
                    "link bone 'Hips:Spine' (from joint 'Hips' to joint 'Spine') (line 6)",
                    "and by joint 'Hips:Spine'"});
  // ... and before it (the link bone is the later one).
  const std::string joint_then_link =
      with("  JOINT Spine\n", "  JOINT Hips:Spine\n  {\n    OFFSET 0 0 0\n  }\n  JOINT Spine\n");
  expect_bvh_error(joint_then_link, 10, 9,
                   {"bone name 'Hips:Spine' is taken twice", "by joint 'Hips:Spine' (line 6)",
                    "and by link bone 'Hips:Spine' (from joint 'Hips' to joint 'Spine')"});
}

TEST(BvhErrors, UnknownKeywordsAndMisplacedStatements) {
  expect_bvh_error(with("OFFSET 0 5 0", "OFSET 0 5 0"), 8, 5,
                   {"unknown keyword 'OFSET' in the HIERARCHY", "ROOT, JOINT, End Site"});
  expect_bvh_error(
      with("  {\n    OFFSET 0 5 0", "  OFFSET 0 5 0"), 7, 3,
      {"expected '{' opening the block of the JOINT 'Spine' declared at line 6", "found 'OFFSET'"});
  expect_bvh_error(
      with("  JOINT Spine\n  {\n", "  JOINT Spine {\n"), 7, 5,
      {"JOINT 'Spine {' declared at line 6, found 'OFFSET'", "put the '{' on a line of its own"});
  expect_bvh_error(with("End Site", "End Sight"), 10, 9, {"expected 'Site' after 'End'"});
  expect_bvh_error(with("JOINT Spine", "JOINT"), 6, 8, {"expected a joint name after JOINT"});
  // A joint without CHANNELS has no channels: the frames then hold three values too many.
  expect_bvh_error(with("    CHANNELS 3 Zrotation Xrotation Yrotation\n", ""), 18, 13,
                   {"frame 1 has 9 values, expected 6"});
  expect_bvh_error(with("      OFFSET 0 3 0\n", "      CHANNELS 0\n"), 12, 7,
                   {"CHANNELS in an End Site"});
  expect_bvh_error(with("      OFFSET 0 3 0\n", ""), 12, 5,
                   {"the End Site of joint 'Spine' (line 10) has no OFFSET"});
  expect_bvh_error(with("    End Site\n", "    OFFSET 1 1 1\n    End Site\n"), 10, 5,
                   {"second OFFSET in joint 'Spine' (the first is at line 8)"});
  expect_bvh_error(with("    }\n", "    }\n    End Site { OFFSET 0 0 1 }\n"), 14, 5,
                   {"joint 'Spine' has a second End Site (the first is at line 10)"});
  expect_bvh_error(with("    End Site\n",
                        "    JOINT Neck\n    {\n      OFFSET 0 1 0\n    }\n"
                        "    OFFSET 1 1 1\n    End Site\n"),
                   14, 5, {"second OFFSET"});
  expect_bvh_error(with("MOTION\n", "ROOT Other\n{\n}\nMOTION\n"), 16, 1,
                   {"a second ROOT: a BVH file read here holds one skeleton"});
  expect_bvh_error(with("MOTION\n", "JOINT Late\n"), 16, 1,
                   {"JOINT outside any joint block (after the root's closing '}')"});
  expect_bvh_error(with("MOTION\n", "OFFSET 0 0 0\nMOTION\n"), 16, 1,
                   {"OFFSET outside any joint block"});
  expect_bvh_error(with("  JOINT Spine\n", "  JOINT Spine\n  {\n  }\n  JOINT Spine2\n"), 8, 3,
                   {"joint 'Spine' (line 6) has no OFFSET"});
  expect_bvh_error(with("HIERARCHY\n", "HIERARCHY\nHIERARCHY\n"), 2, 1, {"second 'HIERARCHY'"});
  expect_bvh_error(with("MOTION\n", "MOTION now\n"), 16, 8, {"unexpected 'now' after MOTION"});
}

TEST(BvhErrors, ChildrenBeforeTheJointsOwnOffsetOrChannels) {
  expect_bvh_error(with("    OFFSET 0 5 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n",
                        "    CHANNELS 3 Zrotation Xrotation Yrotation\n"),
                   9, 5, {"joint 'Spine' declares a child before its OFFSET"});
  expect_bvh_error(with("    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n"
                        "    {\n      OFFSET 0 3 0\n    }\n",
                        "    End Site\n    {\n      OFFSET 0 3 0\n    }\n"
                        "    CHANNELS 3 Zrotation Xrotation Yrotation\n"),
                   13, 5, {"CHANNELS of joint 'Spine' after its first child"});
}

TEST(BvhErrors, UnbalancedBraces) {
  expect_bvh_error(with("}\nMOTION", "}\n}\nMOTION"), 16, 1, {"'}' without a matching '{'"});
  expect_bvh_error(with("  }\n}\n", "}\n"), 15, 1,
                   {"MOTION before the '}' closing joint 'Hips' (opened at line 2)"});
  expect_bvh_error(first_lines(12), 12, 19,
                   {"file ends inside the block of the End Site of joint 'Spine'",
                    "opened at line 10, missing '}'"});
  expect_bvh_error(first_lines(10), 10, 13,
                   {"file ends before the '{' of the End Site of joint 'Spine' at line 10"});
  expect_bvh_error(with("{\n  OFFSET 0 0 0", "{\n  {\n  OFFSET 0 0 0"), 4, 3,
                   {"unexpected '{': a block opens only after ROOT, JOINT or End Site"});
}

TEST(BvhErrors, NamesMustBeUtf8) {
  expect_bvh_error(with("JOINT Spine",
                        "JOINT Sp\xff"
                        "ine"),
                   6, 11, {"joint name 'Sp\\xffine' is not valid UTF-8 (byte 3 of the name)"});
  EXPECT_NO_THROW(parse_bvh(with("JOINT Spine", "JOINT Wirbels\xc3\xa4ule")));
}

TEST(BvhErrors, LimitsCountLinkBonesAndGiveTheReason) {
  BvhReadOptions options;
  options.limits.limit_reason = "the server's limit";
  options.limits.max_bones = 1;
  expect_bvh_error(kBase, 6, 9,
                   {"too many bones: 'Spine' is joint 2 and every joint is a bone",
                    "at most 1 bones are allowed (the server's limit)"},
                   options);
  // Hips, the link bone Hips:Spine, Spine: three bones for two joints.
  options.limits.max_bones = 2;
  expect_bvh_error(kBase, 6, 9,
                   {"too many bones: joint 'Spine' would be bone 3 (link bones included)",
                    "at most 2 are allowed (the server's limit)"},
                   options);
  options.limits.max_bones = 3;
  EXPECT_NO_THROW(parse_bvh(kBase, "shape.bvh", options));

  options.limits.max_name_bytes = 4;
  expect_bvh_error(kBase, 6, 9,
                   {"joint name 'Spine' is 5 bytes long; at most 4 are allowed (the server's "
                    "limit)"},
                   options);
  options.limits.max_name_bytes = 5;  // Hips and Spine fit, the link bone Hips:Spine does not
  expect_bvh_error(kBase, 6, 9,
                   {"link bone 'Hips:Spine' (from joint 'Hips' to joint 'Spine') has a name of "
                    "10 bytes; at most 5 are allowed (the server's limit)"},
                   options);
  options.limits.max_name_bytes = 10;
  EXPECT_NO_THROW(parse_bvh(kBase, "shape.bvh", options));

  options.limits.max_depth = 1;  // the link bone is at depth 1, Spine at 2
  expect_bvh_error(kBase, 6, 9,
                   {"joint 'Spine' would be 2 bones below the root (link bones included); at "
                    "most 1 are allowed (the server's limit)"},
                   options);
  options.limits.max_depth = 2;
  EXPECT_NO_THROW(parse_bvh(kBase, "shape.bvh", options));
}

TEST(BvhErrors, ReadBvhFileNamesThePath) {
  try {
    read_bvh_file("/nonexistent/dir/walk.bvh");
    ADD_FAILURE() << "expected a ParseError";
  } catch (const ParseError& error) {
    EXPECT_EQ(error.where().file, "/nonexistent/dir/walk.bvh");
    EXPECT_EQ(error.where().line, 0);
  }
}

}  // namespace
}  // namespace mocap::motion::test
