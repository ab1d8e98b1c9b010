// BVH reader: HIERARCHY is read token by token into BvhJoints (a statement may share a line with
// others, as in `End Site { OFFSET 0 0 1 }`), then mapped to an AsfSkeleton (bvh.hpp and
// docs/conventions.md "BVH"), then the MOTION frames are read line by line into an AmcMotion.

#include "mocap/motion/bvh.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <string>
#include <unordered_map>
#include <vector>

#include <glm/geometric.hpp>

#include "ascii.hpp"
#include "mocap/motion/parse_error.hpp"
#include "mocap/motion/read_whole_file.hpp"
#include "mocap/motion/skeleton.hpp"
#include "text_scanner.hpp"
#include "utf8.hpp"

namespace mocap::motion {

namespace {

using detail::iequals;
using detail::NumberStatus;
using detail::quote_token;
using detail::TextLine;
using detail::TokenCursor;

struct Where {
  int line = 0;
  int column = 0;
};

constexpr const char* kChannelNames[] = {"Xposition", "Yposition", "Zposition",
                                         "Xrotation", "Yrotation", "Zrotation"};

const char* channel_name(BvhChannel channel) {
  return kChannelNames[static_cast<std::size_t>(channel)];
}
bool is_rotation(BvhChannel channel) { return channel >= BvhChannel::x_rotation; }
int channel_axis(BvhChannel channel) { return static_cast<int>(channel) % 3; }
Dof channel_dof(BvhChannel channel) {
  constexpr Dof kDofs[] = {Dof::tx, Dof::ty, Dof::tz, Dof::rx, Dof::ry, Dof::rz};
  return kDofs[static_cast<std::size_t>(channel)];
}

std::string number_text(double value) {
  std::string text;
  detail::append_double(text, value);
  return text;
}

// What the parser keeps of a joint beyond BvhJoint: where its parts were written and its
// children in file order (-1 stands for its End Site).
struct JointSource {
  Where name;
  Where offset;
  Where end_site;         // the `End` token
  Where end_site_offset;  // the End Site's OFFSET
  std::vector<int> children;
  bool has_offset = false;
  bool has_channels = false;
};

// One open `{ ... }` block of the hierarchy.
struct Block {
  int joint = 0;
  bool end_site = false;
  int open_line = 0;
};

enum class Stage { before_hierarchy, hierarchy, frames_line, frame_time_line, frames };

class BvhParser {
 public:
  BvhParser(std::string_view text, std::string_view file_name, const BvhReadOptions& options)
      : text_(text), file_name_(file_name), options_(options), limits_(options.limits) {}

  BvhMotion run() {
    detail::LineReader lines(text_);
    TextLine line;
    while (lines.next(line)) {
      const std::string_view content = detail::trim(line.text);
      if (content.empty()) continue;
      last_content_ = {line.number, TokenCursor(line.text).end_column()};
      if (stage_ == Stage::frames) {
        frame_line(line);
      } else if (stage_ == Stage::frames_line || stage_ == Stage::frame_time_line) {
        motion_header_line(line);
      } else {
        hierarchy_line(line);
      }
    }
    finish();
    return std::move(result_);
  }

 private:
  [[noreturn]] void fail(Where where, const std::string& message) const {
    throw ParseError({std::string(file_name_), where.line, where.column}, message);
  }
  [[noreturn]] void fail(int line, int column, const std::string& message) const {
    fail(Where{line, column}, message);
  }

  std::string limit_reason() const {
    return limits_.limit_reason.empty() ? std::string() : " (" + limits_.limit_reason + ")";
  }

  std::string joint_label(int joint) const {
    return "joint " + quote_token(result_.joints[static_cast<std::size_t>(joint)].name);
  }

  // ---- HIERARCHY ------------------------------------------------------------------------

  void hierarchy_line(const TextLine& line) {
    TokenCursor cursor(line.text);
    while (!cursor.at_end()) {
      const std::string_view token = cursor.next();
      const Where at{line.number, cursor.column_of(token)};
      if (stage_ == Stage::before_hierarchy) {
        if (!iequals(token, "HIERARCHY")) {
          fail(at, "expected 'HIERARCHY' starting a BVH file, found " + quote_token(token));
        }
        stage_ = Stage::hierarchy;
        continue;
      }
      if (awaiting_brace_) {
        if (token != "{") {
          fail(at, "expected '{' opening the block of the " + awaiting_what_ +
                       " declared at line " + std::to_string(awaiting_line_) + ", found " +
                       quote_token(token) + brace_in_name_hint());
        }
        awaiting_brace_ = false;
        continue;
      }
      if (iequals(token, "ROOT") || iequals(token, "JOINT")) {
        return joint_statement(token, cursor, line);  // the name is the rest of the line
      }
      if (iequals(token, "End")) {
        end_site_statement(cursor, line, at);
      } else if (token == "}") {
        close_block(at);
      } else if (token == "{") {
        fail(at, "unexpected '{': a block opens only after ROOT, JOINT or End Site");
      } else if (iequals(token, "OFFSET")) {
        offset_statement(cursor, line, at);
      } else if (iequals(token, "CHANNELS")) {
        channels_statement(cursor, line, at);
      } else if (iequals(token, "MOTION")) {
        return motion_statement(cursor, line, at);
      } else if (iequals(token, "HIERARCHY")) {
        fail(at, "second 'HIERARCHY' (a BVH file has one)");
      } else {
        fail(at, "unknown keyword " + quote_token(token) + " in the HIERARCHY: expected " +
                     (stack_.empty() && root_closed_
                          ? std::string("MOTION after the root's closing '}'")
                          : std::string("ROOT, JOINT, End Site, OFFSET, CHANNELS, '{' or '}'")));
      }
    }
  }

  void joint_statement(std::string_view keyword, TokenCursor& cursor, const TextLine& line) {
    const Where at{line.number, cursor.column_of(keyword)};
    const bool is_root = iequals(keyword, "ROOT");
    if (is_root && (root_closed_ || !stack_.empty())) {
      fail(at, root_closed_ ? "a second ROOT: a BVH file read here holds one skeleton"
                            : "ROOT inside the block of " + joint_label(stack_.back().joint));
    }
    if (!is_root) {
      if (stack_.empty()) {
        fail(at, std::string("JOINT outside any joint block") +
                     (root_closed_ ? " (after the root's closing '}')" : " (expected ROOT first)"));
      }
      if (stack_.back().end_site) {
        fail(at, "JOINT inside an End Site block (an End Site has only an OFFSET)");
      }
    }
    const std::string_view name = cursor.rest();
    if (name.empty()) {
      fail(line.number, cursor.end_column(),
           std::string("expected a joint name after ") + std::string(keyword));
    }
    const Where name_at{line.number, cursor.column_of(name)};
    check_joint_name(name, name_at);
    const int index = static_cast<int>(result_.joints.size());
    // Every joint is a bone (link bones come on top); refused here so that a huge hierarchy is
    // never held. The exact count, link bones included, is checked when the bones are made.
    if (result_.joints.size() + 1 > limits_.max_bones) {
      fail(name_at, "too many bones: " + quote_token(name) + " is joint " +
                        std::to_string(index + 1) + " and every joint is a bone (link bones " +
                        "come on top); at most " + std::to_string(limits_.max_bones) +
                        " bones are allowed" + limit_reason());
    }
    BvhJoint joint;
    joint.name = std::string(name);
    joint.line = line.number;
    if (!is_root) {
      const int parent = stack_.back().joint;
      add_child(parent, index, at);
      joint.parent = parent;
    }
    result_.joints.push_back(std::move(joint));
    sources_.emplace_back();
    sources_.back().name = name_at;
    stack_.push_back({index, false, line.number});
    await_brace(std::string(keyword) + " " + quote_token(name), line.number);
  }

  void check_joint_name(std::string_view name, Where at) const {
    const std::size_t bad = detail::first_invalid_utf8(name);
    if (bad != std::string_view::npos) {
      fail(at.line, at.column + static_cast<int>(bad),
           "joint name " + quote_token(name) + " is not valid UTF-8 (byte " +
               std::to_string(bad + 1) + " of the name)");
    }
    if (name.size() > limits_.max_name_bytes) {
      fail(at, "joint name " + quote_token(name) + " is " + std::to_string(name.size()) +
                   " bytes long; at most " + std::to_string(limits_.max_name_bytes) +
                   " are allowed" + limit_reason());
    }
  }

  // A JOINT's or End Site's place among its parent's children; OFFSET and CHANNELS of the
  // parent must come first, since frames list a joint's channels before its children's.
  void add_child(int parent, int child, Where at) {
    JointSource& source = sources_[static_cast<std::size_t>(parent)];
    if (!source.has_offset) {
      fail(at, joint_label(parent) + " declares a child before its OFFSET (OFFSET and " +
                   "CHANNELS come first in a joint block)");
    }
    source.children.push_back(child);
  }

  void end_site_statement(TokenCursor& cursor, const TextLine& line, Where at) {
    const std::string_view site = cursor.next();
    if (!iequals(site, "Site")) {
      fail(site.empty() ? Where{line.number, cursor.end_column()}
                        : Where{line.number, cursor.column_of(site)},
           "expected 'Site' after 'End', found " + quote_token(site));
    }
    if (stack_.empty() || stack_.back().end_site) {
      fail(at, stack_.empty() ? "End Site outside any joint block"
                              : "End Site inside an End Site block");
    }
    const int joint = stack_.back().joint;
    JointSource& source = sources_[static_cast<std::size_t>(joint)];
    if (source.end_site.line != 0) {
      fail(at, joint_label(joint) + " has a second End Site (the first is at line " +
                   std::to_string(source.end_site.line) + ")");
    }
    add_child(joint, -1, at);
    source.end_site = at;
    stack_.push_back({joint, true, line.number});
    await_brace("End Site of " + joint_label(joint), line.number);
  }

  // A '{' at the end of a ROOT/JOINT line is part of the name (the rest of the line).
  std::string brace_in_name_hint() const {
    if (awaiting_what_.starts_with("End Site") || !awaiting_what_.ends_with("{'")) return {};
    return " (a joint's name is the rest of its line, so the '{' after it belongs to the name: "
           "put the '{' on a line of its own)";
  }

  void await_brace(std::string what, int line) {
    awaiting_brace_ = true;
    awaiting_what_ = std::move(what);
    awaiting_line_ = line;
  }

  void close_block(Where at) {
    if (stack_.empty()) fail(at, "'}' without a matching '{'");
    const Block block = stack_.back();
    const JointSource& source = sources_[static_cast<std::size_t>(block.joint)];
    if (block.end_site ? source.end_site_offset.line == 0 : !source.has_offset) {
      fail(at, (block.end_site ? "the End Site of " : std::string()) + joint_label(block.joint) +
                   " (line " + std::to_string(block.open_line) + ") has no OFFSET");
    }
    stack_.pop_back();
    if (stack_.empty()) root_closed_ = true;
  }

  void offset_statement(TokenCursor& cursor, const TextLine& line, Where at) {
    if (stack_.empty()) fail(at, "OFFSET outside any joint block");
    const Block& block = stack_.back();
    JointSource& source = sources_[static_cast<std::size_t>(block.joint)];
    BvhJoint& joint = result_.joints[static_cast<std::size_t>(block.joint)];
    const Where first = block.end_site ? source.end_site_offset : source.offset;
    if (first.line != 0) {
      fail(at, "second OFFSET in " + std::string(block.end_site ? "the End Site of " : "") +
                   joint_label(block.joint) + " (the first is at line " +
                   std::to_string(first.line) + ")");
    }
    if (!block.end_site && !source.children.empty()) {
      fail(at, "OFFSET of " + joint_label(block.joint) +
                   " after its first child (OFFSET and CHANNELS come first in a joint block)");
    }
    glm::dvec3 offset;
    for (int axis = 0; axis < 3; ++axis) {
      offset[axis] = read_bounded_number(cursor, line, std::string("OFFSET ") + "xyz"[axis]);
    }
    if (!(glm::length(offset) <= kMaxMagnitude)) {
      fail(at, "OFFSET is " + number_text(glm::length(offset)) + " long, beyond " +
                   number_text(kMaxMagnitude) + ", the largest magnitude accepted");
    }
    if (block.end_site) {
      joint.end_site = offset;
      source.end_site_offset = at;
    } else {
      joint.offset = offset;
      source.offset = at;
      source.has_offset = true;
    }
  }

  double read_bounded_number(TokenCursor& cursor, const TextLine& line,
                             const std::string& what) const {
    const std::string_view token = cursor.next();
    if (token.empty())
      fail(line.number, cursor.end_column(), "expected " + what + " but the line ends");
    double value = 0.0;
    const NumberStatus status = detail::parse_double(token, value);
    if (status != NumberStatus::ok) {
      fail(line.number, cursor.column_of(token), detail::describe_bad_number(status, token, what));
    }
    if (std::abs(value) > kMaxMagnitude) {
      fail(line.number, cursor.column_of(token),
           what + " " + quote_token(token) + " is beyond +-" + number_text(kMaxMagnitude) +
               ", the largest magnitude accepted");
    }
    return value;
  }

  void channels_statement(TokenCursor& cursor, const TextLine& line, Where at) {
    if (stack_.empty() || stack_.back().end_site) {
      fail(at, stack_.empty() ? "CHANNELS outside any joint block"
                              : "CHANNELS in an End Site (an End Site has only an OFFSET)");
    }
    const int index = stack_.back().joint;
    JointSource& source = sources_[static_cast<std::size_t>(index)];
    BvhJoint& joint = result_.joints[static_cast<std::size_t>(index)];
    if (source.has_channels) fail(at, "second CHANNELS in " + joint_label(index));
    if (!source.children.empty()) {
      fail(at, "CHANNELS of " + joint_label(index) +
                   " after its first child (frames list a joint's channels before its "
                   "children's)");
    }
    source.has_channels = true;
    const std::string_view count_token = cursor.next();
    int count = 0;
    if (!detail::parse_int(count_token, count) || count < 0 || count > 6) {
      fail(count_token.empty() ? Where{line.number, cursor.end_column()}
                               : Where{line.number, cursor.column_of(count_token)},
           "expected the channel count (0 to 6) after CHANNELS, found " + quote_token(count_token));
    }
    for (int k = 0; k < count; ++k) {
      const std::string_view name = cursor.next();
      if (name.empty()) {
        fail(line.number, cursor.end_column(),
             "CHANNELS declares " + std::to_string(count) + " channels but lists " +
                 std::to_string(k) + ": expected channel " + std::to_string(k + 1));
      }
      const Where name_at{line.number, cursor.column_of(name)};
      const BvhChannel channel = read_channel(name, name_at);
      check_repeat(joint, channel, name, name_at);
      joint.channels.push_back(channel);
    }
    // CHANNELS takes the rest of its line: anything after the declared names is one too many.
    if (!cursor.at_end()) {
      TokenCursor rest = cursor;
      const std::string_view extra = rest.next();
      int listed = count + 1;
      while (!rest.next().empty()) ++listed;
      fail(line.number, cursor.column_of(extra),
           "more channels than declared: CHANNELS " + std::to_string(count) + " is followed by " +
               std::to_string(listed) + " names");
    }
  }

  static std::optional<BvhChannel> channel_from_name(std::string_view name) {
    for (std::size_t k = 0; k < std::size(kChannelNames); ++k) {
      if (iequals(name, kChannelNames[k])) return static_cast<BvhChannel>(k);
    }
    return std::nullopt;
  }

  BvhChannel read_channel(std::string_view name, Where at) const {
    const std::optional<BvhChannel> channel = channel_from_name(name);
    if (!channel) {
      fail(at, "unknown channel name " + quote_token(name) +
                   ": expected Xposition, Yposition, Zposition, Xrotation, Yrotation or "
                   "Zrotation");
    }
    return *channel;
  }

  void check_repeat(const BvhJoint& joint, BvhChannel channel, std::string_view name,
                    Where at) const {
    if (std::find(joint.channels.begin(), joint.channels.end(), channel) == joint.channels.end()) {
      return;
    }
    if (joint.parent < 0 && is_rotation(channel)) {
      fail(at, "the root's rotation channels repeat the " +
                   std::string(1, "XYZ"[channel_axis(channel)]) +
                   " axis: they become the root's axis_order, a permutation of XYZ that names "
                   "each axis once");
    }
    fail(at, "channel " + quote_token(name) + " listed twice for " + quote_token(joint.name) +
                 " (each channel may appear once per joint)");
  }

  void motion_statement(TokenCursor& cursor, const TextLine& line, Where at) {
    if (!stack_.empty()) {
      const Block& open = stack_.back();
      fail(at, std::string("MOTION before the '}' closing ") +
                   (open.end_site ? "the End Site of " : "") + joint_label(open.joint) +
                   " (opened at line " + std::to_string(open.open_line) + ")");
    }
    if (result_.joints.empty()) fail(at, "MOTION before any ROOT: the HIERARCHY has no joints");
    expect_line_end(cursor, line, "MOTION");
    motion_line_ = line.number;
    build_skeleton();
    stage_ = Stage::frames_line;
  }

  void expect_line_end(TokenCursor& cursor, const TextLine& line, std::string_view after) const {
    if (cursor.at_end()) return;
    const std::string_view extra = cursor.next();
    fail(line.number, cursor.column_of(extra),
         "unexpected " + quote_token(extra) + " after " + std::string(after));
  }

  // ---- skeleton -------------------------------------------------------------------------

  // Where a bone came from, for errors about it.
  struct BoneSource {
    Where where;
    int joint = 0;
    int link_child = -2;  // link bones: the child joint, -1 for an End Site; -2: a joint's bone
  };

  bool has_link(int parent, const glm::dvec3& child_offset) const {
    const std::size_t children = sources_[static_cast<std::size_t>(parent)].children.size();
    return child_offset != glm::dvec3(0.0) && (parent == 0 || children >= 2);
  }

  // Bones in file order (pre-order of the joints, each link bone just before what hangs from
  // it), so parents precede children.
  void build_skeleton() {
    AsfSkeleton& skeleton = result_.skeleton;
    skeleton.name = skeleton_name();
    skeleton.units.length = options_.length_unit;
    skeleton.units.angle = AngleUnit::degrees;
    skeleton.root.position = result_.joints[0].offset;
    std::vector<int> pending{0};  // joints still to place, last first
    while (!pending.empty()) {
      const int index = pending.back();
      pending.pop_back();
      place_joint(index);
      const std::vector<int>& children = sources_[static_cast<std::size_t>(index)].children;
      for (auto it = children.rbegin(); it != children.rend(); ++it) {
        if (*it >= 0) pending.push_back(*it);
      }
    }
    check_names();
  }

  void place_joint(int index) {
    BvhJoint& joint = result_.joints[static_cast<std::size_t>(index)];
    const JointSource& source = sources_[static_cast<std::size_t>(index)];
    int parent_bone = -1;
    if (joint.parent >= 0) {
      parent_bone = result_.joints[static_cast<std::size_t>(joint.parent)].bone;
      if (has_link(joint.parent, joint.offset)) {
        parent_bone = add_bone(link_name(joint.parent, joint.name), parent_bone, joint.offset, {},
                               {source.name, joint.parent, index});
      }
    }
    // A joint with exactly one child is a bone to it; the root never has a length.
    glm::dvec3 extent(0.0);
    if (index != 0 && source.children.size() == 1) {
      const int child = source.children[0];
      extent = child < 0 ? *joint.end_site : result_.joints[static_cast<std::size_t>(child)].offset;
    }
    joint.bone =
        add_bone(joint.name, parent_bone, extent, joint_dofs(joint), {source.name, index, -2});
    if (index == 0) result_.skeleton.bones[0].axis_order = root_axis_order(joint);
    if (joint.end_site) {
      joint.end_site_bone = joint.bone;
      if (has_link(index, *joint.end_site)) {
        joint.end_site_bone = add_bone(link_name(index, "End Site"), joint.bone, *joint.end_site,
                                       {}, {source.end_site, index, -1});
      }
    }
  }

  std::string link_name(int parent, std::string_view child) const {
    return result_.joints[static_cast<std::size_t>(parent)].name + ":" + std::string(child);
  }

  // The root keeps its channels in file order (its rotations compose in axis_order); another
  // joint lists its position channels, then its rotations in application order (reversed).
  static std::vector<Dof> joint_dofs(const BvhJoint& joint) {
    std::vector<Dof> dofs;
    if (joint.parent < 0) {
      for (const BvhChannel channel : joint.channels) dofs.push_back(channel_dof(channel));
      return dofs;
    }
    for (const BvhChannel channel : joint.channels) {
      if (!is_rotation(channel)) dofs.push_back(channel_dof(channel));
    }
    for (auto it = joint.channels.rbegin(); it != joint.channels.rend(); ++it) {
      if (is_rotation(*it)) dofs.push_back(channel_dof(*it));
    }
    return dofs;
  }

  // The rotation channels reversed (application order), then any axis they lack (its angle is
  // always 0, so its place does not matter).
  static AxisOrder root_axis_order(const BvhJoint& root) {
    AxisOrder order{};
    std::size_t used = 0;
    unsigned seen = 0;
    for (auto it = root.channels.rbegin(); it != root.channels.rend(); ++it) {
      if (!is_rotation(*it)) continue;
      order[used++] = "XYZ"[channel_axis(*it)];
      seen |= 1u << channel_axis(*it);
    }
    for (int axis = 0; axis < 3; ++axis) {
      if (!(seen & (1u << axis))) order[used++] = "XYZ"[axis];
    }
    return order;
  }

  int add_bone(std::string name, int parent, const glm::dvec3& extent, std::vector<Dof> dofs,
               BoneSource source) {
    AsfSkeleton& skeleton = result_.skeleton;
    const std::size_t index = skeleton.bones.size();
    if (index + 1 > limits_.max_bones) {
      fail(source.where, "too many bones: " + describe_bone(name, source) + " would be bone " +
                             std::to_string(index + 1) + " (link bones included); at most " +
                             std::to_string(limits_.max_bones) + " are allowed" + limit_reason());
    }
    if (name.size() > limits_.max_name_bytes) {  // joint names were checked as read
      fail(source.where, describe_bone(name, source) + " has a name of " +
                             std::to_string(name.size()) + " bytes; at most " +
                             std::to_string(limits_.max_name_bytes) + " are allowed" +
                             limit_reason());
    }
    AsfBone bone;
    bone.id = static_cast<int>(index);
    bone.name = std::move(name);
    bone.parent = parent;
    bone.dofs = std::move(dofs);
    bone.length = glm::length(extent);
    if (bone.length > 0.0) bone.direction = extent / bone.length;
    const std::size_t depth = parent < 0 ? 0 : depth_[static_cast<std::size_t>(parent)] + 1;
    if (depth > limits_.max_depth) {
      fail(source.where, describe_bone(bone.name, source) + " would be " + std::to_string(depth) +
                             " bones below the root (link bones included); at most " +
                             std::to_string(limits_.max_depth) + " are allowed" + limit_reason());
    }
    // As Skeleton checks it: the rest-pose tip stays within kMaxMagnitude of the origin.
    const double reach = (parent < 0 ? glm::length(result_.skeleton.root.position)
                                     : reach_[static_cast<std::size_t>(parent)]) +
                         glm::length(bone.direction * bone.length);
    if (!(reach <= kMaxMagnitude)) {
      fail(source.where, describe_bone(bone.name, source) + ": its rest-pose tip may lie " +
                             number_text(reach) +
                             " from the origin (the offsets along its chain), beyond " +
                             number_text(kMaxMagnitude) + ", the largest magnitude accepted");
    }
    depth_.push_back(depth);
    reach_.push_back(reach);
    bone_sources_.push_back(source);
    skeleton.bones.push_back(std::move(bone));
    return static_cast<int>(index);
  }

  std::string describe_bone(std::string_view name, const BoneSource& source) const {
    if (source.link_child == -2) return "joint " + quote_token(name);
    const std::string child =
        source.link_child < 0
            ? "the End Site"
            : "joint " +
                  quote_token(result_.joints[static_cast<std::size_t>(source.link_child)].name);
    return "link bone " + quote_token(name) + " (from " + joint_label(source.joint) + " to " +
           child + ")";
  }

  void check_names() const {
    const std::vector<AsfBone>& bones = result_.skeleton.bones;
    std::unordered_map<std::string_view, std::size_t> first;
    first.reserve(bones.size());
    for (std::size_t b = 0; b < bones.size(); ++b) {
      const auto [at, inserted] = first.emplace(bones[b].name, b);
      if (inserted) continue;
      const BoneSource& earlier = bone_sources_[at->second];
      const BoneSource& later = bone_sources_[b];
      const bool both_joints = earlier.link_child == -2 && later.link_child == -2;
      fail(later.where,
           both_joints ? "duplicate joint name " + quote_token(bones[b].name) +
                             " (first declared at line " + std::to_string(earlier.where.line) + ")"
                       : "bone name " + quote_token(bones[b].name) + " is taken twice: by " +
                             describe_bone(bones[at->second].name, earlier) + " (line " +
                             std::to_string(earlier.where.line) + ") and by " +
                             describe_bone(bones[b].name, later));
    }
  }

  // The file's stem, when it can be an ASF :name (UTF-8, one line, within the name limit).
  std::string skeleton_name() const {
    const std::string stem = std::filesystem::path(file_name_).stem().string();
    const bool printable = std::none_of(stem.begin(), stem.end(), [](char c) {
      return static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
    });
    if (!printable || detail::first_invalid_utf8(stem) != std::string_view::npos ||
        stem.size() > limits_.max_name_bytes) {
      return {};
    }
    return stem;
  }

  // ---- MOTION ---------------------------------------------------------------------------

  void motion_header_line(const TextLine& line) {
    TokenCursor cursor(line.text);
    const std::string_view first = cursor.next();
    const Where at{line.number, cursor.column_of(first)};
    std::string_view value;
    if (stage_ == Stage::frames_line) {
      if (!(first.size() >= 7 && iequals(first.substr(0, 7), "Frames:"))) {
        fail(at, "expected 'Frames: <count>' after MOTION, found " + quote_token(first));
      }
      value = first.size() > 7 ? first.substr(7) : cursor.next();
      const Where value_at{line.number,
                           value.empty() ? cursor.end_column() : cursor.column_of(value)};
      int count = 0;
      if (!detail::parse_int(value, count) || count < 1) {
        fail(value_at, "expected the frame count (a whole number >= 1) after 'Frames:', found " +
                           quote_token(value));
      }
      expect_line_end(cursor, line, "the frame count");
      declared_frames_ = static_cast<std::size_t>(count);
      frames_at_ = value_at;
      stage_ = Stage::frame_time_line;
      return;
    }
    const std::string_view second = cursor.next();
    if (!iequals(first, "Frame") ||
        !(second.size() >= 5 && iequals(second.substr(0, 5), "Time:"))) {
      fail(at,
           "expected 'Frame Time: <seconds>' after the Frames line, found " + quote_token(first));
    }
    value = second.size() > 5 ? second.substr(5) : cursor.next();
    const Where value_at{line.number,
                         value.empty() ? cursor.end_column() : cursor.column_of(value)};
    double seconds = 0.0;
    const NumberStatus status = detail::parse_double(value, seconds);
    if (status != NumberStatus::ok || !(seconds > 0.0) || !std::isfinite(1.0 / seconds)) {
      fail(value_at,
           "expected the frame time in seconds (a positive finite number) after "
           "'Frame Time:', found " +
               quote_token(value));
    }
    expect_line_end(cursor, line, "the frame time");
    result_.frame_time = seconds;
    start_frames();
    stage_ = Stage::frames;
  }

  // The layout of a frame: where each file channel goes in skeleton channel order, and what it
  // loses (a position channel is stored relative to the joint's OFFSET).
  void start_frames() {
    AmcMotion& motion = result_.motion;
    const AsfSkeleton& skeleton = result_.skeleton;
    motion.angle = AngleUnit::degrees;
    motion.first_frame_label = 1;
    for (const AsfBone& bone : skeleton.bones) {
      motion.channel_offset.push_back(motion.channels_per_frame);
      motion.channels_per_frame += bone.dofs.size();
    }
    for (std::size_t j = 0; j < result_.joints.size(); ++j) {
      const BvhJoint& joint = result_.joints[j];
      const auto bone = static_cast<std::size_t>(joint.bone);
      if (!joint.channels.empty()) motion.file_bone_order.push_back(joint.bone);
      const std::vector<Dof>& dofs = skeleton.bones[bone].dofs;
      for (std::size_t k = 0; k < joint.channels.size(); ++k) {
        const BvhChannel channel = joint.channels[k];
        const auto slot = static_cast<std::size_t>(
            std::find(dofs.begin(), dofs.end(), channel_dof(channel)) - dofs.begin());
        slots_.push_back({motion.channel_offset[bone] + slot,
                          is_rotation(channel) ? 0.0 : joint.offset[channel_axis(channel)],
                          static_cast<int>(j), channel});
      }
    }
    // Without channels a frame is nothing at all: the declared frames are all there is.
    if (slots_.empty()) motion.frame_count = declared_frames_;
    // Reserve for the declared frames only as far as the text could hold them.
    const std::size_t most_values = text_.size() / 2 + 1;
    motion.values.reserve(std::min(declared_frames_ * motion.channels_per_frame, most_values));
  }

  void frame_line(const TextLine& line) {
    AmcMotion& motion = result_.motion;
    const std::size_t frame = motion.frame_count + 1;  // 1-based, as AMC labels
    if (slots_.empty()) {
      fail(line.number, 1, "a frame line, but the HIERARCHY declares no channels");
    }
    if (motion.frame_count == declared_frames_) {
      fail(line.number, 1,
           "frame " + std::to_string(frame) + " is beyond the " + std::to_string(declared_frames_) +
               " declared by 'Frames:' at line " + std::to_string(frames_at_.line));
    }
    TokenCursor cursor(line.text);
    const std::size_t first = motion.values.size();
    motion.values.resize(first + motion.channels_per_frame);
    double* values = motion.values.data() + first;
    for (std::size_t k = 0; k < slots_.size(); ++k) {
      const std::string_view token = cursor.next();
      if (token.empty()) {
        fail(line.number, cursor.end_column(),
             "frame " + std::to_string(frame) + " has " + std::to_string(k) + " values, expected " +
                 std::to_string(slots_.size()) + " (the channels the HIERARCHY declares)");
      }
      values[slots_[k].target] = frame_value(token, slots_[k], frame, cursor, line);
    }
    if (!cursor.at_end()) {
      TokenCursor rest = cursor;
      const std::string_view extra = rest.next();
      std::size_t count = slots_.size() + 1;
      while (!rest.next().empty()) ++count;
      fail(line.number, cursor.column_of(extra),
           "frame " + std::to_string(frame) + " has " + std::to_string(count) +
               " values, expected " + std::to_string(slots_.size()) +
               " (the channels the HIERARCHY declares)");
    }
    ++motion.frame_count;
  }

  struct ChannelSlot {
    std::size_t target = 0;  // index within a frame, skeleton channel order
    double subtract = 0.0;   // the OFFSET component a position channel is relative to
    int joint = 0;
    BvhChannel channel{};
  };

  double frame_value(std::string_view token, const ChannelSlot& slot, std::size_t frame,
                     const TokenCursor& cursor, const TextLine& line) const {
    const auto what = [&] {
      return std::string(channel_name(slot.channel)) + " of " + joint_label(slot.joint) +
             " in frame " + std::to_string(frame);
    };
    double value = 0.0;
    const NumberStatus status = detail::parse_double(token, value);
    const int column = cursor.column_of(token);
    if (status != NumberStatus::ok) {
      fail(line.number, column, detail::describe_bad_number(status, token, what()));
    }
    const double stored = value - slot.subtract;
    if (std::abs(value) > kMaxMagnitude || std::abs(stored) > kMaxMagnitude) {
      fail(line.number, column,
           what() + ": " + quote_token(token) +
               (std::abs(value) > kMaxMagnitude
                    ? std::string()
                    : " minus the OFFSET " + number_text(slot.subtract)) +
               " is beyond +-" + number_text(kMaxMagnitude) + ", the largest magnitude accepted");
    }
    return stored;
  }

  // ---- end of file ----------------------------------------------------------------------

  void finish() {
    const Where end = last_content_;
    switch (stage_) {
      case Stage::before_hierarchy:
        fail(0, 0, "empty file: expected 'HIERARCHY', then ROOT, then MOTION");
      case Stage::hierarchy:
        if (awaiting_brace_) {
          fail(end, "file ends before the '{' of the " + awaiting_what_ + " at line " +
                        std::to_string(awaiting_line_));
        }
        if (!stack_.empty()) {
          fail(end, "file ends inside the block of " +
                        std::string(stack_.back().end_site ? "the End Site of " : "") +
                        joint_label(stack_.back().joint) + " (opened at line " +
                        std::to_string(stack_.back().open_line) + ", missing '}')");
        }
        if (result_.joints.empty()) fail(end, "file ends without a ROOT in the HIERARCHY");
        fail(end,
             "missing MOTION section: the file ends after the HIERARCHY (expected "
             "'MOTION', 'Frames: <count>', 'Frame Time: <seconds>' and the frames)");
      case Stage::frames_line:
        fail(end, "file ends after MOTION (line " + std::to_string(motion_line_) +
                      "): expected 'Frames: <count>'");
      case Stage::frame_time_line:
        fail(end, "file ends before 'Frame Time: <seconds>'");
      case Stage::frames:
        break;
    }
    if (result_.motion.frame_count != declared_frames_) {
      fail(frames_at_, "'Frames:' declares " + std::to_string(declared_frames_) +
                           " frames but the file has " +
                           std::to_string(result_.motion.frame_count) + " frame lines");
    }
  }

  std::string_view text_;
  std::string_view file_name_;
  const BvhReadOptions& options_;
  const AsfReadOptions& limits_;
  BvhMotion result_;
  Stage stage_ = Stage::before_hierarchy;
  Where last_content_;  // the last non-blank line and the column past its end

  std::vector<JointSource> sources_;  // per joint
  std::vector<Block> stack_;
  bool root_closed_ = false;
  bool awaiting_brace_ = false;
  std::string awaiting_what_;
  int awaiting_line_ = 0;

  std::vector<BoneSource> bone_sources_;  // per bone
  std::vector<std::size_t> depth_;        // per bone: bones from the root
  std::vector<double> reach_;             // per bone: bound on its rest-pose tip's distance

  int motion_line_ = 0;
  std::size_t declared_frames_ = 0;
  Where frames_at_;                 // the Frames count
  std::vector<ChannelSlot> slots_;  // per file channel of a frame
};

}  // namespace

BvhMotion parse_bvh(std::string_view text, std::string_view file_name,
                    const BvhReadOptions& options) {
  return BvhParser(text, file_name, options).run();
}

BvhMotion read_bvh_file(const std::filesystem::path& path, const BvhReadOptions& options) {
  const std::string text = read_whole_file(path);
  return parse_bvh(text, path.string(), options);
}

bool is_bvh_path(const std::filesystem::path& path) {
  return iequals(path.extension().string(), ".bvh");
}

}  // namespace mocap::motion
