#include "codec_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "mocap/protocol/text.hpp"

namespace mocap::protocol::detail {

std::string format_real(double value) {
  std::array<char, 32> text{};
  std::snprintf(text.data(), text.size(), "%.17g", value);
  return text.data();
}

bool is_valid_utf8(std::string_view text) noexcept { return protocol::is_valid_utf8(text); }

std::string_view real_rule_problem(double value, Real rule) noexcept {
  switch (rule) {
    case Real::finite:
      if (!std::isfinite(value)) return "must be finite";
      break;
    case Real::non_negative:
      if (!std::isfinite(value) || value < 0.0) return "must be finite and >= 0";
      break;
    case Real::positive:
      if (!std::isfinite(value) || value <= 0.0) return "must be finite and > 0";
      break;
    case Real::not_nan:
      if (std::isnan(value)) return "must not be NaN";
      break;
    case Real::trusted:
      break;
  }
  return {};
}

bool is_axis_order(const std::array<char, 3>& order) noexcept {
  std::array<char, 3> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  return sorted == std::array<char, 3>{'X', 'Y', 'Z'};
}

std::string FieldPath::describe(std::string_view field) const {
  std::string text(message_);
  for (std::size_t i = 0; i < std::min(depth_, levels_.size()); ++i) {
    text += '.';
    text += levels_[i].name;
    text += '[' + std::to_string(levels_[i].index) + ']';
  }
  if (!field.empty()) {
    text += '.';
    text += field;
  }
  return text;
}

void CodecBase::fail(std::string_view field, std::string_view problem) const {
  std::string reason = path_.describe(field);
  reason += ": ";
  reason += problem;
  throw CodecFailure{std::move(reason)};
}

void CodecBase::check_real(const char* field, double value, Real rule) const {
  if (const auto problem = real_rule_problem(value, rule); !problem.empty()) {
    fail(field, std::string(problem) + ", got " + format_real(value));
  }
}

void CodecBase::check_count(const char* field, std::size_t count, std::size_t min_count,
                            std::size_t max_count) const {
  if (count < min_count || count > max_count) {
    fail(field, "count " + std::to_string(count) + " outside " + std::to_string(min_count) + ".." +
                    std::to_string(max_count));
  }
}

void Writer::text(const char* field, const std::string& value, Text rule) {
  if (value.size() > kMaxTextBytes) {
    fail(field, "string of " + std::to_string(value.size()) + " bytes exceeds 65535");
  }
  if (rule == Text::non_empty && value.empty()) fail(field, "must not be empty");
  if (!is_valid_utf8(value)) fail(field, "is not valid UTF-8");
  put(static_cast<std::uint16_t>(value.size()));
  if (!value.empty()) std::memcpy(grow(value.size()), value.data(), value.size());
}

void Writer::axis_order(const char* field, const std::array<char, 3>& order) {
  if (!is_axis_order(order)) fail(field, "must be a permutation of XYZ");
  for (char letter : order) put(static_cast<std::uint8_t>(letter));
}

void Writer::u16_array(const char* /*field*/, std::span<const std::uint16_t> values) {
  std::byte* at = grow(values.size() * 2);
  for (std::size_t i = 0; i < values.size(); ++i) store_le(at + 2 * i, values[i]);
}

void Writer::u8_array(const char* /*field*/, std::span<const std::uint8_t> values) {
  if (!values.empty()) std::memcpy(grow(values.size()), values.data(), values.size());
}

void Writer::real_array(const char* field, std::span<const double> values, Real rule) {
  for (std::size_t i = 0; rule != Real::trusted && i < values.size(); ++i) {
    if (!real_rule_problem(values[i], rule).empty()) {
      check_real((std::string(field) + "[" + std::to_string(i) + "]").c_str(), values[i], rule);
    }
  }
  store_le_doubles(grow(values.size() * 8), values.data(), values.size());
}

const std::byte* Reader::need(const char* field, std::size_t bytes) {
  if (remaining() < bytes) {
    fail(field, "truncated: needs " + std::to_string(bytes) + " bytes at payload offset " +
                    std::to_string(offset_) + ", only " + std::to_string(remaining()) + " left");
  }
  const std::byte* at = payload_.data() + offset_;
  offset_ += bytes;
  return at;
}

void Reader::admit_count(const char* field, std::size_t count, std::size_t min_bytes,
                         std::size_t min_count, std::size_t max_count) const {
  check_count(field, count, min_count, max_count);
  if (min_bytes != 0 && count > remaining() / min_bytes) {
    fail(field, "count " + std::to_string(count) + " needs at least " +
                    std::to_string(count * min_bytes) + " bytes, only " +
                    std::to_string(remaining()) + " left");
  }
}

void Reader::text(const char* field, std::string& value, Text rule) {
  const std::size_t length = take<std::uint16_t>(field);
  const auto* bytes = reinterpret_cast<const char*>(need(field, length));
  const std::string_view view(bytes, length);
  if (rule == Text::non_empty && view.empty()) fail(field, "must not be empty");
  if (!is_valid_utf8(view)) fail(field, "is not valid UTF-8");
  value.assign(view);
}

void Reader::axis_order(const char* field, std::array<char, 3>& order) {
  const std::byte* bytes = need(field, 3);
  for (std::size_t i = 0; i < 3; ++i) order[i] = static_cast<char>(bytes[i]);
  if (!is_axis_order(order)) fail(field, "must be a permutation of XYZ");
}

void Reader::u16_array(const char* field, std::span<std::uint16_t> values) {
  const std::byte* at = need(field, values.size() * 2);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = load_le<std::uint16_t>(at + 2 * i);
}

void Reader::u8_array(const char* field, std::span<std::uint8_t> values) {
  const std::byte* at = need(field, values.size());
  if (!values.empty()) std::memcpy(values.data(), at, values.size());
}

void Reader::real_array(const char* field, std::span<double> values, Real rule) {
  load_le_doubles(need(field, values.size() * 8), values.data(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!real_rule_problem(values[i], rule).empty()) {
      check_real((std::string(field) + "[" + std::to_string(i) + "]").c_str(), values[i], rule);
    }
  }
}

void Reader::finish() const {
  if (remaining() != 0) {
    fail("", std::to_string(remaining()) + " trailing bytes after the last field");
  }
}

}  // namespace mocap::protocol::detail
