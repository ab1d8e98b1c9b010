#pragma once
// Field-level readers and writers shared by every message codec.
//
// Each message is described once, by a template over the I/O direction (message_codec.hpp):
// Writer appends fields and Reader decodes them, and both apply the same validation rules, so
// anything that encodes also decodes. Failures throw CodecFailure with a reason naming the
// message and field path; the public encode/decode functions translate it at their boundary.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "byte_order.hpp"
#include "mocap/protocol/messages.hpp"

namespace mocap::protocol::detail {

struct CodecFailure {
  std::string reason;
};

// What a double field may hold.
enum class Real : std::uint8_t {
  finite,        // any finite value
  non_negative,  // finite and >= 0
  positive,      // finite and > 0
  not_nan,       // finite or +-infinity (ASF limits)
  trusted,       // writer only: values the server computed from validated inputs, not re-checked
};

enum class Text : std::uint8_t { any, non_empty };

inline constexpr std::size_t kMaxTextBytes = 0xFFFF;  // u16 length prefix

std::string format_real(double value);
bool is_valid_utf8(std::string_view text) noexcept;
// Empty when `value` satisfies `rule`, otherwise the problem ("must be finite, got nan").
std::string_view real_rule_problem(double value, Real rule) noexcept;
bool is_axis_order(const std::array<char, 3>& order) noexcept;

// Number of values of each enum (they are dense from 0).
constexpr std::uint8_t enum_count(QueryMode) { return 3; }
constexpr std::uint8_t enum_count(PoseKind) { return 4; }
constexpr std::uint8_t enum_count(Dof) { return 7; }
constexpr std::uint8_t enum_count(AngleUnit) { return 2; }
constexpr std::uint8_t enum_count(RigCommand) { return 7; }
constexpr std::uint8_t enum_count(RigState) { return 5; }

// Message name plus the element indices being visited, turned into "CLIPS.clips[2].fps".
class FieldPath {
 public:
  explicit FieldPath(std::string_view message) : message_(message) {}
  void push(const char* name, std::size_t index) noexcept {
    if (depth_ < levels_.size()) levels_[depth_] = {name, index};
    ++depth_;
  }
  void pop() noexcept { --depth_; }
  std::string describe(std::string_view field) const;

 private:
  struct Level {
    const char* name = "";
    std::size_t index = 0;
  };
  std::string_view message_;
  std::array<Level, 4> levels_{};
  std::size_t depth_ = 0;
};

class CodecBase {
 public:
  CodecBase(std::string_view message, std::uint16_t version) : path_(message), version_(version) {}

  [[noreturn]] void fail(std::string_view field, std::string_view problem) const;
  // The negotiated protocol version: the layout of a message that differs between versions.
  std::uint16_t version() const noexcept { return version_; }

  // While alive, field names are reported as inside element `index` of `name`.
  class [[nodiscard]] Element {
   public:
    Element(CodecBase& codec, const char* name, std::size_t index) noexcept : codec_(codec) {
      codec_.path_.push(name, index);
    }
    ~Element() { codec_.path_.pop(); }
    Element(const Element&) = delete;
    Element& operator=(const Element&) = delete;

   private:
    CodecBase& codec_;
  };
  Element element(const char* name, std::size_t index) noexcept { return {*this, name, index}; }

 protected:
  void check_real(const char* field, double value, Real rule) const;
  void check_count(const char* field, std::size_t count, std::size_t min_count,
                   std::size_t max_count) const;

 private:
  FieldPath path_;
  std::uint16_t version_;
};

class Writer : public CodecBase {
 public:
  static constexpr bool reading = false;

  Writer(std::vector<std::byte>& out, std::string_view message,
         std::uint16_t version = kProtocolVersion)
      : CodecBase(message, version), out_(out) {}

  template <class T>
  void number(const char* /*field*/, T value) {
    static_assert(std::is_integral_v<T>);
    put(value);
  }
  void real(const char* field, double value, Real rule = Real::finite) {
    check_real(field, value, rule);
    put(value);
  }
  void boolean(const char* /*field*/, bool value) { put(static_cast<std::uint8_t>(value ? 1 : 0)); }
  template <class E>
  void enumeration(const char* field, E value) {
    const auto raw = static_cast<std::uint8_t>(value);
    if (raw >= enum_count(E{})) fail(field, "enum value " + std::to_string(raw) + " out of range");
    put(raw);
  }
  void flags(const char* field, std::uint8_t bits, std::uint8_t allowed) {
    if ((bits & ~allowed) != 0) fail(field, "undefined flag bits set");
    put(bits);
  }
  void text(const char* field, const std::string& value, Text rule = Text::any);
  void axis_order(const char* field, const std::array<char, 3>& order);

  // Writes the element count of `elements` as a u16/u32 after checking its range.
  template <class Container>
  std::size_t count16(const char* field, const Container& elements, std::size_t /*min_bytes*/,
                      std::size_t min_count = 0, std::size_t max_count = 0xFFFF) {
    check_count(field, elements.size(), min_count, max_count);
    put(static_cast<std::uint16_t>(elements.size()));
    return elements.size();
  }
  template <class Container>
  std::size_t count32(const char* field, const Container& elements, std::size_t /*min_bytes*/,
                      std::size_t min_count = 0, std::size_t max_count = 0xFFFFFFFF) {
    check_count(field, elements.size(), min_count, max_count);
    put(static_cast<std::uint32_t>(elements.size()));
    return elements.size();
  }

  void u16_array(const char* /*field*/, std::span<const std::uint16_t> values);
  void u8_array(const char* /*field*/, std::span<const std::uint8_t> values);
  void real_array(const char* field, std::span<const double> values, Real rule = Real::finite);

  void finish() const noexcept {}

 private:
  template <class T>
  void put(T value) {
    const std::size_t at = out_.size();
    out_.resize(at + sizeof(T));
    store_le(out_.data() + at, value);
  }
  std::byte* grow(std::size_t bytes) {
    const std::size_t at = out_.size();
    out_.resize(at + bytes);
    return out_.data() + at;
  }

  std::vector<std::byte>& out_;
};

class Reader : public CodecBase {
 public:
  static constexpr bool reading = true;

  Reader(std::span<const std::byte> payload, std::string_view message,
         std::uint16_t version = kProtocolVersion)
      : CodecBase(message, version), payload_(payload) {}

  template <class T>
  void number(const char* field, T& value) {
    static_assert(std::is_integral_v<T>);
    value = take<T>(field);
  }
  void real(const char* field, double& value, Real rule = Real::finite) {
    value = take<double>(field);
    check_real(field, value, rule);
  }
  void boolean(const char* field, bool& value) {
    const auto raw = take<std::uint8_t>(field);
    if (raw > 1) fail(field, "boolean must be 0 or 1, got " + std::to_string(raw));
    value = raw == 1;
  }
  template <class E>
  void enumeration(const char* field, E& value) {
    const auto raw = take<std::uint8_t>(field);
    if (raw >= enum_count(E{})) {
      fail(field,
           "must be 0.." + std::to_string(enum_count(E{}) - 1) + ", got " + std::to_string(raw));
    }
    value = static_cast<E>(raw);
  }
  void flags(const char* field, std::uint8_t& bits, std::uint8_t allowed) {
    bits = take<std::uint8_t>(field);
    if ((bits & ~allowed) != 0) fail(field, "undefined flag bits set: " + std::to_string(bits));
  }
  void text(const char* field, std::string& value, Text rule = Text::any);
  void axis_order(const char* field, std::array<char, 3>& order);

  // Reads a u16/u32 count, checks it against the bytes left (each element needs at least
  // `min_bytes`) before resizing `elements`, so a hostile count cannot force a huge allocation.
  template <class Container>
  std::size_t count16(const char* field, Container& elements, std::size_t min_bytes,
                      std::size_t min_count = 0, std::size_t max_count = 0xFFFF) {
    const std::size_t n = take<std::uint16_t>(field);
    admit_count(field, n, min_bytes, min_count, max_count);
    elements.resize(n);
    return n;
  }
  template <class Container>
  std::size_t count32(const char* field, Container& elements, std::size_t min_bytes,
                      std::size_t min_count = 0, std::size_t max_count = 0xFFFFFFFF) {
    const std::size_t n = take<std::uint32_t>(field);
    admit_count(field, n, min_bytes, min_count, max_count);
    elements.resize(n);
    return n;
  }

  void u16_array(const char* field, std::span<std::uint16_t> values);
  void u8_array(const char* field, std::span<std::uint8_t> values);
  void real_array(const char* field, std::span<double> values, Real rule = Real::finite);

  std::size_t remaining() const noexcept { return payload_.size() - offset_; }
  void finish() const;

 private:
  const std::byte* need(const char* field, std::size_t bytes);
  void admit_count(const char* field, std::size_t count, std::size_t min_bytes,
                   std::size_t min_count, std::size_t max_count) const;
  template <class T>
  T take(const char* field) {
    return load_le<T>(need(field, sizeof(T)));
  }

  std::span<const std::byte> payload_;
  std::size_t offset_ = 0;
};

// The message type as seen by the codec: const for writing, mutable for reading.
template <class Io, class T>
using Field = std::conditional_t<Io::reading, T, const T>;

}  // namespace mocap::protocol::detail
