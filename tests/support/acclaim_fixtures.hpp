#pragma once
// ASF/AMC texts shared by the parser tests (tests/motion/parse) and mocapd's load tests
// (tests/server): one small skeleton with its motion, and a chain skeleton of any size for
// the bone-count and depth limits; and replace_once, to derive the broken variants.

#include <string>
#include <string_view>

#include <gtest/gtest.h>

namespace mocap::test {

// Three bones after the root: hip (no dofs), femur (rx ry rz), foot (rz rx, unusual order).
inline constexpr std::string_view kMiniAsf = R"(# test skeleton
:version 1.10
:name mini
:units
  mass 1.0
  length 0.45
  angle deg
:documentation
   first doc line
   second doc line
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name hip
     direction 0 -1 0
     length 2
     axis 0 0 0 XYZ
  end
  begin
     id 2
     name femur
     direction 0 -1 0
     length 7.5
     axis 0 0 20 XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-60.0 70.0)
  end
  begin
     id 3
     name foot
     direction 0 0 1
     length 1.5
     axis -90 0 0 XYZ
    dof rz rx
    limits (-45.0 90.0)
           (-70.0 20.0)
  end
:hierarchy
  begin
    root hip
    hip femur
    femur foot
  end
)";

// Two frames for kMiniAsf; frame 2 lists its bones in another order.
inline constexpr std::string_view kMiniAmc = R"(#!OML:ASF mini.asf
:FULLY-SPECIFIED
:DEGREES
1
root 1 2 3 4 5 6
femur 10 20 30
foot 40 50
2
foot 41 51
root 1.5 2.5 3.5 4.5 5.5 6.5
femur 11 21 31
)";

// kMiniAmc's first frame alone.
inline std::string_view mini_amc_first_frame() {
  return kMiniAmc.substr(0, kMiniAmc.find("2\nfoot"));
}

// Root (translation channels only) plus `bones` bones in one chain, each defined and then placed.
inline std::string chain_asf(int bones) {
  std::string text =
      ":version 1.10\n:name chain\n:units\n  length 1\n  angle deg\n:root\n  order TX TY TZ\n"
      "  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n:bonedata\n";
  for (int b = 1; b <= bones; ++b)
    text += "  begin\n    name b" + std::to_string(b) +
            "\n    direction 0 1 0\n    length 0.001\n    axis 0 0 0 XYZ\n  end\n";
  text += ":hierarchy\n  begin\n    root b1\n";
  for (int b = 1; b < bones; ++b)
    text += "    b" + std::to_string(b) + " b" + std::to_string(b + 1) + "\n";
  text += "  end\n";
  return text;
}

// Replaces the first occurrence of `from` (which must exist) in `text`.
inline std::string replace_once(std::string_view text, std::string_view from, std::string_view to) {
  std::string result(text);
  const std::size_t at = result.find(from);
  EXPECT_NE(at, std::string::npos) << "test text lacks '" << from << "'";
  if (at != std::string::npos) result.replace(at, from.size(), to);
  return result;
}

}  // namespace mocap::test
