// ASF reader: a line-driven state machine over the file's ':' sections.

#include <cmath>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "bone_name_index.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/parse_error.hpp"
#include "mocap/motion/read_whole_file.hpp"
#include "mocap/motion/skeleton.hpp"
#include "text_scanner.hpp"
#include "utf8.hpp"

namespace mocap::motion {

namespace {

using detail::BoneNameIndex;
using detail::NumberStatus;
using detail::quote_token;
using detail::TextLine;
using detail::TokenCursor;

enum class Section { none, units, documentation, root, bonedata, hierarchy, unknown };

// Where each bone was defined (or a value was read), for errors found later.
struct BoneSource {
  int line = 0;
  int column = 0;
};

std::string number_text(double value) {
  std::string text;
  detail::append_double(text, value);
  return text;
}

// Keys of a bone block or of :root, as bits, to catch duplicates and missing lines.
enum KeyBit : unsigned {
  kId = 1u << 0,
  kName = 1u << 1,
  kDirection = 1u << 2,
  kLength = 1u << 3,
  kAxis = 1u << 4,
  kDof = 1u << 5,
  kLimits = 1u << 6,
  kOrder = 1u << 7,
  kPosition = 1u << 8,
  kOrientation = 1u << 9,
};

class AsfParser {
 public:
  AsfParser(std::string_view text, std::string_view file_name, const AsfReadOptions& options)
      : text_(text), file_name_(file_name), options_(options) {}

  AsfSkeleton run() {
    detail::LineReader lines(text_);
    TextLine line;
    bool saw_content = false;
    while (lines.next(line)) {
      const std::string_view content = detail::trim(line.text);
      if (content.empty() || content.front() == '#') continue;
      saw_content = true;
      TokenCursor cursor(line.text);
      if (content.front() == ':') {
        start_section(cursor, line);
      } else {
        section_line(cursor, line);
      }
    }
    if (!saw_content) fail(0, 0, "empty file: expected ASF sections (:version, :root, ...)");
    finish(lines.line_number());
    check_rest_pose_reach();
    return std::move(skeleton_);
  }

 private:
  [[noreturn]] void fail(int line, int column, const std::string& message) const {
    throw ParseError({std::string(file_name_), line, column}, message);
  }

  // " (reason)" for errors about the caller's limits, or nothing.
  std::string limit_reason() const {
    return options_.limit_reason.empty() ? std::string() : " (" + options_.limit_reason + ")";
  }

  // Names reach clients, JSON output and error texts: they must be text, within the caller's
  // limit.
  void check_name(std::string_view name, const TokenCursor& cursor, const TextLine& line,
                  std::string_view what) const {
    const std::size_t bad = detail::first_invalid_utf8(name);
    if (bad != std::string_view::npos) {
      fail(line.number, cursor.column_of(name) + static_cast<int>(bad),
           std::string(what) + " " + quote_token(name) + " is not valid UTF-8 (byte " +
               std::to_string(bad + 1) + " of the name)");
    }
    if (name.size() > options_.max_name_bytes) {
      fail(line.number, cursor.column_of(name),
           std::string(what) + " " + quote_token(name) + " is " + std::to_string(name.size()) +
               " bytes long; at most " + std::to_string(options_.max_name_bytes) + " are allowed" +
               limit_reason());
    }
  }

  // ---- sections -------------------------------------------------------------------------

  void start_section(TokenCursor& cursor, const TextLine& line) {
    close_pending_limits(line);
    if (in_bone_) {
      fail(line.number, 1,
           "bone block opened at line " + std::to_string(bone_begin_line_) +
               " is not closed by 'end' before this section");
    }
    const std::string_view token = cursor.next();
    const std::string_view keyword = token.substr(1);
    const int column = cursor.column_of(token);
    section_ = Section::none;
    if (keyword == "version") {
      mark_section(seen_version_, line, token);
      skeleton_.version = std::string(cursor.rest());
    } else if (keyword == "name") {
      mark_section(seen_name_, line, token);
      const std::string_view name = cursor.rest();
      check_name(name, cursor, line, "skeleton name");
      skeleton_.name = std::string(name);
    } else if (keyword == "units") {
      mark_section(seen_units_, line, token);
      section_ = Section::units;
    } else if (keyword == "documentation") {
      mark_section(seen_documentation_, line, token);
      section_ = Section::documentation;
    } else if (keyword == "root") {
      mark_section(root_line_, line, token);
      section_ = Section::root;
      skeleton_.bones.emplace_back();
      skeleton_.bones[0].name = "root";
      sources_.push_back({line.number, column});
      names_.insert("root", 0);
    } else if (keyword == "bonedata") {
      if (root_line_ == 0) fail(line.number, column, ":bonedata before the :root section");
      mark_section(seen_bonedata_, line, token);
      section_ = Section::bonedata;
    } else if (keyword == "hierarchy") {
      if (root_line_ == 0) fail(line.number, column, ":hierarchy before the :root section");
      mark_section(hierarchy_line_, line, token);
      section_ = Section::hierarchy;
      placed_.assign(skeleton_.bones.size(), 0);
      placed_[0] = 1;
      depth_.assign(skeleton_.bones.size(), 0);
    } else {
      section_ = Section::unknown;  // e.g. :namespace; its lines are skipped
      return;
    }
    // Only :version and :name carry a value on the keyword line.
    if (keyword != "version" && keyword != "name" && !cursor.at_end()) {
      const std::string_view extra = cursor.next();
      fail(line.number, cursor.column_of(extra),
           "unexpected " + quote_token(extra) + " after " + std::string(token));
    }
  }

  void mark_section(int& first_line, const TextLine& line, std::string_view token) {
    if (first_line != 0) {
      fail(line.number, 1,
           "duplicate " + std::string(token) + " section (first at line " +
               std::to_string(first_line) + ")");
    }
    first_line = line.number;
  }

  void section_line(TokenCursor& cursor, const TextLine& line) {
    switch (section_) {
      case Section::none: {
        const std::string_view token = cursor.next();
        fail(line.number, cursor.column_of(token),
             "expected a ':' section keyword (:version, :units, :root, :bonedata, "
             ":hierarchy, ...), found " +
                 quote_token(token));
      }
      case Section::units:
        return units_line(cursor, line);
      case Section::documentation:
        if (!skeleton_.documentation.empty()) skeleton_.documentation += '\n';
        skeleton_.documentation += detail::trim(line.text);
        return;
      case Section::root:
        return root_line(cursor, line);
      case Section::bonedata:
        return bonedata_line(cursor, line);
      case Section::hierarchy:
        return hierarchy_line(cursor, line);
      case Section::unknown:
        return;
    }
  }

  // ---- token helpers --------------------------------------------------------------------

  double read_number(TokenCursor& cursor, const TextLine& line, std::string_view what) const {
    const std::string_view token = cursor.next();
    if (token.empty()) {
      fail(line.number, cursor.end_column(),
           "expected " + std::string(what) + " but the line ends");
    }
    double value = 0.0;
    const NumberStatus status = detail::parse_double(token, value);
    if (status != NumberStatus::ok) {
      fail(line.number, cursor.column_of(token), detail::describe_bad_number(status, token, what));
    }
    return value;
  }

  glm::dvec3 read_vector(TokenCursor& cursor, const TextLine& line, std::string_view what) const {
    glm::dvec3 v;
    v.x = read_number(cursor, line, std::string(what) + " x");
    v.y = read_number(cursor, line, std::string(what) + " y");
    v.z = read_number(cursor, line, std::string(what) + " z");
    return v;
  }

  // A number that places a point (a length, a direction or position component): within
  // +-kMaxMagnitude, so that nothing derived from it overflows.
  double read_bounded_number(TokenCursor& cursor, const TextLine& line,
                             std::string_view what) const {
    const double value = read_number(cursor, line, what);
    if (std::abs(value) > kMaxMagnitude) {
      // read_number consumed the token: it is the last one before the cursor.
      const std::string_view token = last_token(cursor);
      fail(line.number, cursor.column_of(token),
           std::string(what) + " " + quote_token(token) + " is beyond +-" +
               number_text(kMaxMagnitude) + ", the largest magnitude accepted");
    }
    return value;
  }

  glm::dvec3 read_bounded_vector(TokenCursor& cursor, const TextLine& line,
                                 std::string_view what) const {
    glm::dvec3 v;
    v.x = read_bounded_number(cursor, line, std::string(what) + " x");
    v.y = read_bounded_number(cursor, line, std::string(what) + " y");
    v.z = read_bounded_number(cursor, line, std::string(what) + " z");
    return v;
  }

  // The token that ends just before the cursor's position.
  static std::string_view last_token(const TokenCursor& cursor) {
    const std::string_view text = cursor.line();
    std::size_t end = cursor.position();
    std::size_t begin = end;
    while (begin > 0 && !detail::is_blank(text[begin - 1])) --begin;
    return text.substr(begin, end - begin);
  }

  void expect_line_end(TokenCursor& cursor, const TextLine& line, std::string_view after) const {
    if (cursor.at_end()) return;
    const std::string_view extra = cursor.next();
    fail(line.number, cursor.column_of(extra),
         "unexpected " + quote_token(extra) + " after " + std::string(after));
  }

  AxisOrder read_axis_order(std::string_view token, const TokenCursor& cursor,
                            const TextLine& line) const {
    AxisOrder order{};
    bool valid = token.size() == 3;
    unsigned seen = 0;
    for (std::size_t i = 0; valid && i < 3; ++i) {
      char c = token[i];
      if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
      if (c < 'X' || c > 'Z' || (seen & (1u << (c - 'X')))) valid = false;
      if (valid) {
        seen |= 1u << (c - 'X');
        order[i] = c;
      }
    }
    if (!valid) {
      fail(line.number, cursor.column_of(token),
           "bad axis order " + quote_token(token) + ": expected a permutation of XYZ");
    }
    return order;
  }

  Dof read_dof(std::string_view token, const TokenCursor& cursor, const TextLine& line,
               std::vector<Dof>& dofs) const {
    const std::optional<Dof> dof = dof_from_name(token);
    if (!dof) {
      fail(line.number, cursor.column_of(token),
           "unknown dof name " + quote_token(token) + ": expected rx, ry, rz, tx, ty, tz or l");
    }
    for (const Dof existing : dofs) {
      if (existing == *dof) {
        fail(line.number, cursor.column_of(token), "dof " + quote_token(token) + " listed twice");
      }
    }
    return *dof;
  }

  void mark_key(unsigned& seen, KeyBit bit, const TokenCursor& cursor, std::string_view key,
                const TextLine& line) const {
    if (seen & bit) {
      fail(line.number, cursor.column_of(key), "duplicate " + quote_token(key) + " line");
    }
    seen |= bit;
  }

  // ---- :units ---------------------------------------------------------------------------

  void units_line(TokenCursor& cursor, const TextLine& line) {
    const std::string_view key = cursor.next();
    if (key == "mass") {
      skeleton_.units.mass = read_number(cursor, line, "the mass unit");
    } else if (key == "length") {
      skeleton_.units.length = read_number(cursor, line, "the length unit");
      if (!(skeleton_.units.length > 0.0)) {
        fail(line.number, cursor.column_of(key), "length unit must be positive");
      }
    } else if (key == "angle") {
      const std::string_view unit = cursor.next();
      if (detail::iequals(unit, "deg") || detail::iequals(unit, "degree") ||
          detail::iequals(unit, "degrees")) {
        skeleton_.units.angle = AngleUnit::degrees;
      } else if (detail::iequals(unit, "rad") || detail::iequals(unit, "radian") ||
                 detail::iequals(unit, "radians")) {
        skeleton_.units.angle = AngleUnit::radians;
      } else {
        fail(line.number, unit.empty() ? cursor.end_column() : cursor.column_of(unit),
             "expected angle unit 'deg' or 'rad', found " + quote_token(unit));
      }
    } else {
      fail(line.number, cursor.column_of(key),
           "unknown :units key " + quote_token(key) + ": expected mass, length or angle");
    }
    expect_line_end(cursor, line, key);
  }

  // ---- :root ----------------------------------------------------------------------------

  void root_line(TokenCursor& cursor, const TextLine& line) {
    AsfBone& root = skeleton_.bones[0];
    const std::string_view key = cursor.next();
    if (key == "order") {
      mark_key(root_keys_, kOrder, cursor, key, line);
      for (std::string_view token = cursor.next(); !token.empty(); token = cursor.next()) {
        root.dofs.push_back(read_dof(token, cursor, line, root.dofs));
      }
    } else if (key == "axis") {
      mark_key(root_keys_, kAxis, cursor, key, line);
      const std::string_view order = cursor.next();
      if (order.empty()) fail(line.number, cursor.end_column(), "expected axis order, e.g. XYZ");
      root.axis_order = read_axis_order(order, cursor, line);
    } else if (key == "position") {
      mark_key(root_keys_, kPosition, cursor, key, line);
      position_source_ = {line.number, cursor.column_of(key)};
      skeleton_.root.position = read_bounded_vector(cursor, line, "root position");
    } else if (key == "orientation") {
      mark_key(root_keys_, kOrientation, cursor, key, line);
      skeleton_.root.orientation = read_vector(cursor, line, "root orientation");
    } else {
      fail(line.number, cursor.column_of(key),
           "unknown :root key " + quote_token(key) +
               ": expected order, axis, position or orientation");
    }
    expect_line_end(cursor, line, key);
  }

  // ---- :bonedata ------------------------------------------------------------------------

  void bonedata_line(TokenCursor& cursor, const TextLine& line) {
    const std::string_view key = cursor.next();
    if (key.front() == '(') {
      if (pending_limits_ == 0) {
        fail(line.number, cursor.column_of(key),
             "unexpected limit pair: bone " + quote_token(bone_.name) + " has " +
                 std::to_string(bone_.dofs.size()) + " dof(s) and all their limits are given");
      }
      return read_limit_pairs(cursor.line(), cursor.column_of(key) - 1, line);
    }
    close_pending_limits(line);
    if (key == "begin") {
      if (in_bone_) {
        fail(line.number, cursor.column_of(key),
             "'begin' inside the bone block opened at line " + std::to_string(bone_begin_line_) +
                 " (missing 'end')");
      }
      if (skeleton_.bones.size() >= options_.max_bones) {
        fail(line.number, cursor.column_of(key),
             "too many bones: this block would make bone " +
                 std::to_string(skeleton_.bones.size() + 1) + " (the root included); at most " +
                 std::to_string(options_.max_bones) + " are allowed" + limit_reason());
      }
      in_bone_ = true;
      bone_ = AsfBone{};
      bone_.id = static_cast<int>(skeleton_.bones.size());
      bone_keys_ = 0;
      bone_begin_line_ = line.number;
      bone_source_ = {};
      return expect_line_end(cursor, line, key);
    }
    if (!in_bone_) {
      fail(line.number, cursor.column_of(key),
           "expected 'begin' of a bone block, found " + quote_token(key));
    }
    if (key == "end") {
      expect_line_end(cursor, line, key);
      return finish_bone(cursor.column_of(key), line);
    }
    if (key == "id") {
      mark_key(bone_keys_, kId, cursor, key, line);
      const std::string_view token = cursor.next();
      if (!detail::parse_int(token, bone_.id)) {
        fail(line.number, token.empty() ? cursor.end_column() : cursor.column_of(token),
             "expected an integer bone id, found " + quote_token(token));
      }
    } else if (key == "name") {
      mark_key(bone_keys_, kName, cursor, key, line);
      const std::string_view name = cursor.next();
      if (name.empty()) fail(line.number, cursor.end_column(), "expected a bone name");
      // These would read back as a section or a block keyword inside :hierarchy.
      if (name.front() == ':' || name == "begin" || name == "end") {
        fail(line.number, cursor.column_of(name),
             "bad bone name " + quote_token(name) + ": it cannot start with ':' or be begin/end");
      }
      check_name(name, cursor, line, "bone name");
      const int index = static_cast<int>(skeleton_.bones.size());
      const int existing = names_.insert(name, index);
      if (existing != index) {
        fail(line.number, cursor.column_of(name),
             "duplicate bone name " + quote_token(name) + " (first defined at line " +
                 std::to_string(sources_[static_cast<std::size_t>(existing)].line) + ")");
      }
      bone_.name = std::string(name);
      bone_source_ = {line.number, cursor.column_of(name)};
    } else if (key == "direction") {
      mark_key(bone_keys_, kDirection, cursor, key, line);
      bone_.direction = read_bounded_vector(cursor, line, "direction");
    } else if (key == "length") {
      mark_key(bone_keys_, kLength, cursor, key, line);
      bone_.length = read_bounded_number(cursor, line, "bone length");
      length_source_ = {line.number, cursor.column_of(last_token(cursor))};
      if (bone_.length < 0.0) {
        fail(length_source_.line, length_source_.column,
             "bone length must be >= 0, got " + number_text(bone_.length));
      }
    } else if (key == "axis") {
      mark_key(bone_keys_, kAxis, cursor, key, line);
      bone_.axis = read_vector(cursor, line, "axis angle");
      const std::string_view order = cursor.next();
      if (!order.empty()) bone_.axis_order = read_axis_order(order, cursor, line);
    } else if (key == "dof") {
      mark_key(bone_keys_, kDof, cursor, key, line);
      for (std::string_view token = cursor.next(); !token.empty(); token = cursor.next()) {
        bone_.dofs.push_back(read_dof(token, cursor, line, bone_.dofs));
      }
      if (bone_.dofs.empty()) fail(line.number, cursor.end_column(), "'dof' lists no dofs");
    } else if (key == "limits") {
      mark_key(bone_keys_, kLimits, cursor, key, line);
      if (!(bone_keys_ & kDof)) {
        fail(line.number, cursor.column_of(key), "'limits' before the bone's 'dof' line");
      }
      pending_limits_ = bone_.dofs.size();
      pending_limits_line_ = line.number;
      return read_limit_pairs(cursor.line(), cursor.position(), line);
    } else if (key == "bodymass" || key == "cofmass") {
      return;  // Acclaim physics extras that nothing here uses
    } else {
      fail(line.number, cursor.column_of(key),
           "unknown bonedata key " + quote_token(key) +
               ": expected id, name, direction, length, axis, dof, limits or end");
    }
    expect_line_end(cursor, line, key);
  }

  // Reads "(min max)" pairs from text[pos...]; a dof's pair may continue on later lines.
  void read_limit_pairs(std::string_view text, std::size_t pos, const TextLine& line) {
    const auto skip_blanks = [&] {
      while (pos < text.size() && detail::is_blank(text[pos])) ++pos;
    };
    const auto column = [&] { return static_cast<int>(pos) + 1; };
    const auto read_bound = [&](const char* what) {
      skip_blanks();
      const std::size_t start = pos;
      while (pos < text.size() && !detail::is_blank(text[pos]) && text[pos] != ')') ++pos;
      const std::string_view token = text.substr(start, pos - start);
      if (token.empty()) {
        fail(line.number, column(),
             std::string("expected the ") + what + " limit of dof " +
                 dof_name(bone_.dofs[bone_.limits.size()]));
      }
      double value = 0.0;
      const NumberStatus status = detail::parse_double(token, value);
      // Limits may be open (+-inf), but never NaN.
      if (status == NumberStatus::not_finite && std::isnan(value)) {
        fail(line.number, static_cast<int>(start) + 1,
             "NaN " + quote_token(token) + " is not allowed as the " + what + " limit");
      }
      if (status != NumberStatus::ok && status != NumberStatus::not_finite) {
        fail(line.number, static_cast<int>(start) + 1,
             detail::describe_bad_number(status, token, std::string("the ") + what + " limit"));
      }
      return value;
    };
    while (true) {
      skip_blanks();
      if (pos >= text.size() || text[pos] == '#') return;
      if (pending_limits_ == 0) {
        fail(line.number, column(),
             "too many limit pairs: bone " + quote_token(bone_.name) + " has " +
                 std::to_string(bone_.dofs.size()) + " dof(s)");
      }
      if (text[pos] != '(') {
        fail(line.number, column(),
             "expected '(' starting a limit pair, found " + quote_token(text.substr(pos, 1)));
      }
      const int pair_column = column();
      ++pos;
      DofLimit limit;
      limit.min = read_bound("lower");
      limit.max = read_bound("upper");
      skip_blanks();
      if (pos >= text.size() || text[pos] != ')') {
        fail(line.number, column(), "expected ')' closing the limit pair");
      }
      ++pos;
      if (limit.min > limit.max) {
        fail(line.number, pair_column,
             "limit pair of dof " + std::string(dof_name(bone_.dofs[bone_.limits.size()])) +
                 ": the lower limit " + number_text(limit.min) + " is above the upper limit " +
                 number_text(limit.max));
      }
      bone_.limits.push_back(limit);
      --pending_limits_;
    }
  }

  void close_pending_limits(const TextLine& line) {
    if (pending_limits_ == 0) return;
    fail(line.number, 1,
         "bone " + quote_token(bone_.name) + ": 'limits' at line " +
             std::to_string(pending_limits_line_) + " gives " +
             std::to_string(bone_.limits.size()) + " pair(s) but the bone has " +
             std::to_string(bone_.dofs.size()) + " dof(s)");
  }

  void finish_bone(int end_column, const TextLine& line) {
    struct Required {
      KeyBit bit;
      const char* key;
    };
    static constexpr Required kRequired[] = {
        {kName, "name"}, {kDirection, "direction"}, {kLength, "length"}, {kAxis, "axis"}};
    for (const Required& required : kRequired) {
      if (!(bone_keys_ & required.bit)) {
        fail(line.number, end_column,
             "bone block from line " + std::to_string(bone_begin_line_) + " has no '" +
                 required.key + "' line");
      }
    }
    const double offset = glm::length(bone_.direction * bone_.length);
    if (!(offset <= kMaxMagnitude)) {
      fail(length_source_.line, length_source_.column,
           "bone " + quote_token(bone_.name) + ": its offset (direction x length) is " +
               number_text(offset) + " long, beyond " + number_text(kMaxMagnitude) +
               ", the largest magnitude accepted");
    }
    in_bone_ = false;
    skeleton_.bones.push_back(std::move(bone_));
    sources_.push_back(bone_source_);
  }

  // ---- :hierarchy -----------------------------------------------------------------------

  void hierarchy_line(TokenCursor& cursor, const TextLine& line) {
    const std::string_view first = cursor.next();
    if (hierarchy_closed_) {
      fail(line.number, cursor.column_of(first),
           "unexpected " + quote_token(first) + " after the :hierarchy 'end'");
    }
    if (first == "begin") {
      if (hierarchy_open_) fail(line.number, cursor.column_of(first), "second 'begin'");
      hierarchy_open_ = true;
      return expect_line_end(cursor, line, first);
    }
    if (!hierarchy_open_) {
      fail(line.number, cursor.column_of(first),
           "expected 'begin' opening the hierarchy, found " + quote_token(first));
    }
    if (first == "end") {
      hierarchy_closed_ = true;
      return expect_line_end(cursor, line, first);
    }
    const int parent = lookup_bone(first, cursor, line);
    if (!placed_[static_cast<std::size_t>(parent)]) {
      fail(line.number, cursor.column_of(first),
           "parent " + quote_token(first) +
               " is named before it is placed: a hierarchy line's parent must be root or a "
               "child on an earlier line");
    }
    for (std::string_view name = cursor.next(); !name.empty(); name = cursor.next()) {
      const int child = lookup_bone(name, cursor, line);
      // Only a placed bone (the root, or one with a parent) can be an ancestor of `parent`; the
      // walk up is left for those, which fail either way, so a long chain stays linear.
      if (child == 0 ||
          (placed_[static_cast<std::size_t>(child)] && is_ancestor_or_self(child, parent))) {
        fail(line.number, cursor.column_of(name),
             "cycle in hierarchy: " + quote_token(name) + " is already an ancestor of " +
                 quote_token(first));
      }
      AsfBone& child_bone = skeleton_.bones[static_cast<std::size_t>(child)];
      if (child_bone.parent >= 0) {
        fail(line.number, cursor.column_of(name),
             "bone " + quote_token(name) + " already has parent " +
                 quote_token(skeleton_.bones[static_cast<std::size_t>(child_bone.parent)].name));
      }
      const std::size_t depth = depth_[static_cast<std::size_t>(parent)] + 1;
      if (depth > options_.max_depth) {
        fail(line.number, cursor.column_of(name),
             "bone " + quote_token(name) + " would be " + std::to_string(depth) +
                 " bones below the root; at most " + std::to_string(options_.max_depth) +
                 " are allowed (what mocapd loads: fitting and looping time grows with the depth "
                 "of every chain)");
      }
      depth_[static_cast<std::size_t>(child)] = depth;
      child_bone.parent = parent;
      placed_[static_cast<std::size_t>(child)] = 1;
      placement_order_.push_back(child);
    }
  }

  int lookup_bone(std::string_view name, const TokenCursor& cursor, const TextLine& line) const {
    const int index = names_.find(name);
    if (index < 0) {
      fail(line.number, cursor.column_of(name),
           "unknown bone " + quote_token(name) + " in :hierarchy (not defined in :bonedata)");
    }
    return index;
  }

  bool is_ancestor_or_self(int candidate, int bone) const {
    // Walks up from `bone`; parents always point at placed bones, so this terminates.
    for (int b = bone; b >= 0; b = skeleton_.bones[static_cast<std::size_t>(b)].parent) {
      if (b == candidate) return true;
    }
    return candidate == 0;  // the root is everyone's ancestor
  }

  // ---- end of file ----------------------------------------------------------------------

  // At the rest pose every bone frame has the root's orientation, so a tip lies within the root
  // position's distance plus the offsets along its chain of the origin: that sum must stay
  // within kMaxMagnitude (it bounds every world coordinate of the rest pose).
  void check_rest_pose_reach() const {
    std::vector<double> reach(skeleton_.bones.size(), 0.0);
    reach[0] = glm::length(skeleton_.root.position);
    const auto too_far = [&](std::size_t bone) {
      return "its rest-pose tip may lie " + number_text(reach[bone]) +
             " from the origin (root position plus the offsets along its chain), beyond " +
             number_text(kMaxMagnitude) + ", the largest magnitude accepted";
    };
    if (!(reach[0] <= kMaxMagnitude)) {
      fail(position_source_.line, position_source_.column, "root position: " + too_far(0));
    }
    for (const int child : placement_order_) {  // parents before children
      const auto b = static_cast<std::size_t>(child);
      const AsfBone& bone = skeleton_.bones[b];
      reach[b] =
          reach[static_cast<std::size_t>(bone.parent)] + glm::length(bone.direction * bone.length);
      if (!(reach[b] <= kMaxMagnitude)) {
        fail(sources_[b].line, sources_[b].column,
             "bone " + quote_token(bone.name) + ": " + too_far(b));
      }
    }
  }

  void finish(int last_line) {
    TextLine end_line{{}, last_line};
    close_pending_limits(end_line);
    if (in_bone_) {
      fail(last_line, 0,
           "file ends inside the bone block opened at line " + std::to_string(bone_begin_line_) +
               " (missing 'end')");
    }
    if (root_line_ == 0) fail(0, 0, "missing required :root section");
    struct Required {
      KeyBit bit;
      const char* key;
    };
    static constexpr Required kRootKeys[] = {
        {kOrder, "order"}, {kAxis, "axis"}, {kPosition, "position"}, {kOrientation, "orientation"}};
    for (const Required& required : kRootKeys) {
      if (!(root_keys_ & required.bit)) {
        fail(root_line_, 1, std::string(":root has no '") + required.key + "' line");
      }
    }
    if (skeleton_.bones.size() > 1 && hierarchy_line_ == 0) {
      fail(0, 0, "missing required :hierarchy section (the file defines bones)");
    }
    if (hierarchy_line_ != 0 && !hierarchy_closed_) {
      fail(last_line, 0,
           "file ends inside the :hierarchy from line " + std::to_string(hierarchy_line_) +
               " (missing 'end')");
    }
    for (std::size_t b = 1; b < skeleton_.bones.size(); ++b) {
      if (b >= placed_.size() || !placed_[b]) {
        fail(sources_[b].line, sources_[b].column,
             "bone " + quote_token(skeleton_.bones[b].name) +
                 " is missing from the :hierarchy (line " + std::to_string(hierarchy_line_) + ")");
      }
    }
  }

  std::string_view text_;
  std::string_view file_name_;
  const AsfReadOptions& options_;
  AsfSkeleton skeleton_;
  BoneNameIndex names_;  // keys are views into text_ (and the literal "root")
  std::vector<BoneSource> sources_;
  Section section_ = Section::none;

  int seen_version_ = 0;  // line numbers of sections seen (0: not yet)
  int seen_name_ = 0;
  int seen_units_ = 0;
  int seen_documentation_ = 0;
  int root_line_ = 0;
  int seen_bonedata_ = 0;
  int hierarchy_line_ = 0;
  unsigned root_keys_ = 0;
  BoneSource position_source_;  // the root's `position` line

  bool in_bone_ = false;
  AsfBone bone_;
  unsigned bone_keys_ = 0;
  int bone_begin_line_ = 0;
  BoneSource bone_source_;
  BoneSource length_source_;        // bone_'s length value
  std::size_t pending_limits_ = 0;  // limit pairs still expected for bone_
  int pending_limits_line_ = 0;

  std::vector<char> placed_;          // per bone: referred to in :hierarchy so far
  std::vector<std::size_t> depth_;    // per placed bone: bones from the root
  std::vector<int> placement_order_;  // children in the order :hierarchy placed them
  bool hierarchy_open_ = false;
  bool hierarchy_closed_ = false;
};

}  // namespace

AsfSkeleton parse_asf(std::string_view text, std::string_view file_name,
                      const AsfReadOptions& options) {
  return AsfParser(text, file_name, options).run();
}

AsfSkeleton read_asf_file(const std::filesystem::path& path, const AsfReadOptions& options) {
  const std::string text = read_whole_file(path);
  return parse_asf(text, path.string(), options);
}

}  // namespace mocap::motion
