// AMC reader: header keywords, then frames of "label" + one line per animated bone.
// Hot path: one string_view scan per line, bone lookup by predicted order or hash, from_chars.

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "bone_name_index.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/parse_error.hpp"
#include "mocap/motion/read_whole_file.hpp"
#include "mocap/motion/skeleton.hpp"
#include "text_scanner.hpp"

namespace mocap::motion {

namespace {

using detail::NumberStatus;
using detail::quote_token;
using detail::TextLine;
using detail::TokenCursor;

constexpr bool starts_like_number(char c) noexcept {
  return (c >= '0' && c <= '9') || c == '-' || c == '+';
}

class AmcParser {
 public:
  AmcParser(std::string_view text, const AsfSkeleton& skeleton, const AmcReadOptions& options,
            std::string_view file_name)
      : text_(text),
        skeleton_(skeleton),
        options_(options),
        file_name_(file_name),
        names_(skeleton.bones.size()) {
    for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
      names_.insert(skeleton.bones[b].name, static_cast<int>(b));
    }
  }

  AmcMotion run() {
    motion_.fully_specified = false;  // only the keyword sets it
    detail::LineReader lines(text_);
    TextLine line;
    bool saw_content = false;
    bool in_header = true;
    while (lines.next(line)) {
      const std::string_view content = detail::trim(line.text);
      if (content.empty()) continue;
      saw_content = true;
      last_line_ = line.number;
      if (content.front() == '#') {
        if (in_header && !saw_keyword_) append_header_comment(content.substr(1));
        continue;
      }
      if (in_header) {
        if (content.front() == ':') {
          header_keyword(line);
          continue;
        }
        in_header = false;
        prepare_bones();
      }
      frame_line(line);
    }
    if (!saw_content) fail(0, 0, "empty file: expected an AMC header and frames");
    if (motion_.frame_count == 0) {
      fail(last_line_, 0, "no frames: expected a frame number after the AMC header");
    }
    finish_frame(nullptr);
    return std::move(motion_);
  }

 private:
  struct BoneInfo {
    std::size_t offset = 0;       // channel offset within a frame
    std::size_t dof_count = 0;    // values stored
    std::size_t value_count = 0;  // values on the line (more in 3-dof mode: padding)
    bool animated = false;        // has dofs, so must appear in every frame
  };

  [[noreturn]] void fail(int line, int column, const std::string& message) const {
    throw ParseError({std::string(file_name_), line, column}, message);
  }

  void warn(int line, const std::string& message) const {
    if (options_.warnings) {
      options_.warnings->push_back(format_location({std::string(file_name_), line, 0}) + ": " +
                                   message);
    }
  }

  void append_header_comment(std::string_view comment) {
    if (header_comment_lines_++ > 0) motion_.header_comment += '\n';
    std::size_t end = comment.size();
    while (end > 0 && detail::is_blank(comment[end - 1])) --end;
    motion_.header_comment.append(comment.data(), end);
  }

  void header_keyword(const TextLine& line) {
    TokenCursor cursor(line.text);
    const std::string_view keyword = cursor.next();
    saw_keyword_ = true;
    if (detail::iequals(keyword, ":FULLY-SPECIFIED")) {
      motion_.fully_specified = true;
    } else if (detail::iequals(keyword, ":DEGREES")) {
      motion_.angle = AngleUnit::degrees;
    } else if (detail::iequals(keyword, ":RADIANS")) {
      motion_.angle = AngleUnit::radians;
    } else if (detail::iequals(keyword, ":FORCE-ALL-JOINTS-BE-3DOF")) {
      motion_.force_all_joints_3dof = true;
    } else {
      warn(line.number, "unknown AMC keyword " + quote_token(keyword) + " ignored");
      return;
    }
    if (!cursor.at_end()) {
      const std::string_view extra = cursor.next();
      fail(line.number, cursor.column_of(extra),
           "unexpected " + quote_token(extra) + " after " + std::string(keyword));
    }
  }

  void prepare_bones() {
    bones_.resize(skeleton_.bones.size());
    std::size_t offset = 0;
    for (std::size_t b = 0; b < skeleton_.bones.size(); ++b) {
      BoneInfo& info = bones_[b];
      info.offset = offset;
      info.dof_count = skeleton_.bones[b].dofs.size();
      // :FORCE-ALL-JOINTS-BE-3DOF pads every bone line to at least 3 values.
      info.value_count =
          motion_.force_all_joints_3dof ? std::max<std::size_t>(info.dof_count, 3) : info.dof_count;
      info.animated = info.dof_count > 0;
      if (info.animated) ++animated_count_;
      motion_.channel_offset.push_back(offset);
      offset += info.dof_count;
    }
    motion_.channels_per_frame = offset;
    seen_in_frame_.assign(skeleton_.bones.size(), -1);
    seen_line_.assign(skeleton_.bones.size(), 0);
    // A rough guess (about 10 bytes per value) saves most regrowth on big clips.
    motion_.values.reserve(std::min<std::size_t>(text_.size() / 10 + offset, 1u << 26));
  }

  void frame_line(const TextLine& line) {
    TokenCursor cursor(line.text);
    const std::string_view first = cursor.next();
    if (starts_like_number(first.front())) {
      int label = 0;
      if (cursor.at_end()) {
        if (!detail::parse_int(first, label)) {
          fail(line.number, cursor.column_of(first),
               "expected an integer frame number, found " + quote_token(first));
        }
        return start_frame(label, line, cursor.column_of(first));
      }
    }
    if (motion_.frame_count == 0) {
      fail(line.number, cursor.column_of(first),
           "expected a frame number (or a ':' keyword) before bone data, found " +
               quote_token(first));
    }
    bone_line(first, cursor, line);
  }

  void start_frame(int label, const TextLine& line, int column) {
    if (motion_.frame_count > 0) {
      finish_frame(&line);
      const long long expected = previous_label_ + 1;
      if (label != expected) {
        fail(line.number, column,
             "frame number " + std::to_string(label) + " out of sequence: expected " +
                 std::to_string(expected) + " (labels must increase by 1)");
      }
    } else {
      motion_.first_frame_label = label;
    }
    previous_label_ = label;
    ++motion_.frame_count;
    frame_line_ = line.number;
    bones_in_frame_ = 0;
    animated_in_frame_ = 0;
    motion_.values.resize(motion_.values.size() + motion_.channels_per_frame, 0.0);
  }

  void bone_line(std::string_view name, TokenCursor& cursor, const TextLine& line) {
    // Files repeat the first frame's bone order, so try that before hashing.
    int bone = -1;
    if (bones_in_frame_ < motion_.file_bone_order.size()) {
      const int predicted = motion_.file_bone_order[bones_in_frame_];
      if (skeleton_.bones[static_cast<std::size_t>(predicted)].name == name) bone = predicted;
    }
    if (bone < 0) bone = names_.find(name);
    if (bone < 0) {
      fail(line.number, cursor.column_of(name),
           "unknown bone " + quote_token(name) + " (not in the skeleton)");
    }
    const auto b = static_cast<std::size_t>(bone);
    const int frame_index = static_cast<int>(motion_.frame_count - 1);
    if (seen_in_frame_[b] == frame_index) {
      fail(line.number, cursor.column_of(name),
           "bone " + quote_token(name) + " appears twice in frame " +
               std::to_string(previous_label_) + " (first at line " +
               std::to_string(seen_line_[b]) + ")");
    }
    seen_in_frame_[b] = frame_index;
    seen_line_[b] = line.number;
    ++bones_in_frame_;
    const BoneInfo& info = bones_[b];
    if (info.animated) ++animated_in_frame_;
    if (frame_index == 0) motion_.file_bone_order.push_back(bone);

    double* const frame_values = motion_.values.data() +
                                 (motion_.frame_count - 1) * motion_.channels_per_frame +
                                 info.offset;
    for (std::size_t k = 0; k < info.value_count; ++k) {
      const std::string_view token = cursor.next();
      if (token.empty()) value_count_error(b, k, line, cursor.end_column());
      double value = 0.0;
      const NumberStatus status = detail::parse_double(token, value);
      if (status != NumberStatus::ok) {
        fail(
            line.number, cursor.column_of(token),
            detail::describe_bad_number(
                status, token, "value " + std::to_string(k + 1) + " of bone " + quote_token(name)));
      }
      if (k < info.dof_count) {
        if (std::abs(value) > kMaxMagnitude) value_too_large(b, k, token, cursor, line);
        frame_values[k] = value;
      }
    }
    if (!cursor.at_end()) {
      std::size_t count = info.value_count;
      const std::string_view extra = cursor.next();
      const int column = cursor.column_of(extra);
      while (!cursor.next().empty()) ++count;
      value_count_error(b, count + 1, line, column);
    }
  }

  // Far beyond any capture, and what a Skeleton and RawClip refuse (skeleton.hpp).
  [[noreturn]] void value_too_large(std::size_t bone, std::size_t k, std::string_view token,
                                    const TokenCursor& cursor, const TextLine& line) const {
    const AsfBone& asf_bone = skeleton_.bones[bone];
    const std::string dof = std::string(" (") + dof_name(asf_bone.dofs[k]) + ")";
    std::string limit;
    detail::append_double(limit, kMaxMagnitude);
    fail(line.number, cursor.column_of(token),
         "value " + std::to_string(k + 1) + " of bone " + quote_token(asf_bone.name) + dof + " " +
             quote_token(token) + " is beyond +-" + limit + ", the largest magnitude accepted");
  }

  [[noreturn]] void value_count_error(std::size_t bone, std::size_t found, const TextLine& line,
                                      int column) const {
    const AsfBone& asf_bone = skeleton_.bones[bone];
    std::string dofs;
    for (const Dof dof : asf_bone.dofs) {
      dofs += dofs.empty() ? "" : " ";
      dofs += dof_name(dof);
    }
    std::string message = "bone " + quote_token(asf_bone.name) + " expects " +
                          std::to_string(bones_[bone].value_count) + " value(s)";
    message += dofs.empty() ? " (no dofs" : " (dofs " + dofs;
    if (motion_.force_all_joints_3dof) message += ", padded to 3 by :FORCE-ALL-JOINTS-BE-3DOF";
    message += "), found " + std::to_string(found);
    fail(line.number, column, message);
  }

  // Checks that the frame just read listed every animated bone. `next_label` is the line
  // starting the following frame, or null at the end of the file.
  void finish_frame(const TextLine* next_label) {
    if (animated_in_frame_ == animated_count_) return;
    std::string missing;
    std::size_t missing_count = 0;
    const int frame_index = static_cast<int>(motion_.frame_count - 1);
    for (std::size_t b = 0; b < bones_.size(); ++b) {
      if (!bones_[b].animated || seen_in_frame_[b] == frame_index) continue;
      if (frame_index == 0) motion_.file_bone_order.push_back(static_cast<int>(b));
      if (++missing_count <= 6) {
        missing += missing.empty() ? "" : ", ";
        missing += skeleton_.bones[b].name;
      }
    }
    if (missing_count > 6) missing += ", ... (" + std::to_string(missing_count) + " in all)";
    const std::string frame =
        "frame " + std::to_string(previous_label_) + " (line " + std::to_string(frame_line_) + ")";
    if (options_.missing_bones == MissingBonePolicy::error) {
      if (!next_label) {
        fail(last_line_, 0,
             "truncated " + frame + ": the file ends after " + std::to_string(animated_in_frame_) +
                 " of " + std::to_string(animated_count_) + " animated bones; missing " + missing);
      }
      fail(next_label->number, 1,
           frame + " is missing bone(s) " + missing + " before the next frame number");
    }
    warn(next_label ? next_label->number : last_line_,
         frame + " is missing bone(s) " + missing + "; their values are set to 0");
  }

  std::string_view text_;
  const AsfSkeleton& skeleton_;
  const AmcReadOptions& options_;
  std::string_view file_name_;
  detail::BoneNameIndex names_;  // keys are views into skeleton_ names
  AmcMotion motion_;

  int header_comment_lines_ = 0;
  bool saw_keyword_ = false;
  std::vector<BoneInfo> bones_;
  std::size_t animated_count_ = 0;

  std::vector<int> seen_in_frame_;  // per bone: index of the last frame that listed it
  std::vector<int> seen_line_;      // per bone: line where that happened
  long long previous_label_ = 0;
  int frame_line_ = 0;
  int last_line_ = 0;  // last non-blank line
  std::size_t bones_in_frame_ = 0;
  std::size_t animated_in_frame_ = 0;
};

}  // namespace

AmcMotion parse_amc(std::string_view text, const AsfSkeleton& skeleton,
                    const AmcReadOptions& options, std::string_view file_name) {
  return AmcParser(text, skeleton, options, file_name).run();
}

AmcMotion read_amc_file(const std::filesystem::path& path, const AsfSkeleton& skeleton,
                        const AmcReadOptions& options) {
  const std::string text = read_whole_file(path);
  return parse_amc(text, skeleton, options, path.string());
}

}  // namespace mocap::motion
