#include "mocap/rig/command_log.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <utility>

namespace mocap::rig::command_log {

namespace {

// The fields of each kind, in order: T rig time, W a word, C a count, N a number, V the rest as
// numbers, S the rest as words. format() and parse() both follow this table.
struct Schema {
  Kind kind;
  std::string_view name;
  std::string_view fields;
};

constexpr Schema kSchemas[] = {
    {Kind::rig, "rig", "WCN"},
    {Kind::channels, "channels", "S"},
    {Kind::clip, "clip", "WW"},
    {Kind::pose, "pose", "TNV"},
    {Kind::tick, "tick", "TWNV"},
    {Kind::envelope_arm, "envelope-arm", "TV"},
    {Kind::envelope_disarm, "envelope-disarm", "T"},
    {Kind::envelope_estop, "envelope-estop", "T"},
    {Kind::envelope_reset, "envelope-reset", "T"},
    {Kind::state, "state", "TW"},
    {Kind::poses_stopped, "poses-stopped", "T"},
    {Kind::lost, "lost", "T"},
    {Kind::reconnected, "reconnected", "T"},
    {Kind::client_lost, "client-lost", "TCW"},
};

const Schema& schema_of(Kind kind) {
  for (const Schema& schema : kSchemas)
    if (schema.kind == kind) return schema;
  throw std::invalid_argument("command log: unknown line kind");
}

bool needs_escape(unsigned char byte) { return byte <= 0x20 || byte == 0x7f || byte == '%'; }

void append_word(std::string& out, const std::string& word) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  if (word.empty()) {  // an empty word would vanish between two spaces
    out += "%00";
    return;
  }
  for (const char ch : word) {
    const auto byte = static_cast<unsigned char>(ch);
    if (needs_escape(byte)) {
      out += '%';
      out += kHex[byte >> 4];
      out += kHex[byte & 0xf];
    } else {
      out += ch;
    }
  }
}

int hex_digit(char ch) {
  if (ch >= '0' && ch <= '9') return ch - '0';
  if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
  if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
  return -1;
}

std::string decode_word(std::string_view text) {
  if (text == "%00") return {};
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '%') {
      out += text[i];
      continue;
    }
    const bool complete = i + 2 < text.size();
    const int high = complete ? hex_digit(text[i + 1]) : -1;
    const int low = complete ? hex_digit(text[i + 2]) : -1;
    if (high < 0 || low < 0)
      throw std::invalid_argument("bad %XX escape in '" + std::string(text) + "'");
    out += static_cast<char>(high * 16 + low);
    i += 2;
  }
  return out;
}

void append_number(std::string& out, double value) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", value);
  out += text;
}

double parse_number(std::string_view word) {
  const std::string text(word);
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size())
    throw std::invalid_argument("'" + text + "' is not a number");
  return value;
}

std::uint64_t parse_count(std::string_view word) {
  std::uint64_t value = 0;
  const auto [end, error] = std::from_chars(word.data(), word.data() + word.size(), value);
  if (error != std::errc() || end != word.data() + word.size())
    throw std::invalid_argument("'" + std::string(word) + "' is not a count");
  return value;
}

std::vector<std::string_view> split_words(std::string_view text) {
  std::vector<std::string_view> words;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = std::min(text.find(' ', start), text.size());
    if (end > start) words.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return words;
}

Line make_line(Kind kind, double t) {
  Line line;
  line.kind = kind;
  line.t = t;
  return line;
}

}  // namespace

std::string_view kind_name(Kind kind) { return schema_of(kind).name; }

std::optional<Kind> kind_from_name(std::string_view name) {
  for (const Schema& schema : kSchemas)
    if (schema.name == name) return schema.kind;
  return std::nullopt;
}

std::string format(const Line& line) {
  const Schema& schema = schema_of(line.kind);
  std::string out(schema.name);
  std::size_t next_word = 0;
  const auto word = [&]() -> const std::string& {
    if (next_word >= line.words.size())
      throw std::invalid_argument("command log: a " + std::string(schema.name) +
                                  " line needs more words");
    return line.words[next_word++];
  };
  for (const char field : schema.fields) {
    switch (field) {
      case 'T':
        out += ' ';
        append_number(out, line.t);
        break;
      case 'W':
        out += ' ';
        append_word(out, word());
        break;
      case 'C':
        out += ' ';
        out += std::to_string(line.count);
        break;
      case 'N':
        out += ' ';
        append_number(out, line.number);
        break;
      case 'V':
        for (const double value : line.values) {
          out += ' ';
          append_number(out, value);
        }
        break;
      case 'S':
        while (next_word < line.words.size()) {
          out += ' ';
          append_word(out, word());
        }
        break;
    }
  }
  out += '\n';
  return out;
}

Line parse(std::string_view text) {
  if (!text.empty() && text.back() == '\n') text.remove_suffix(1);
  const std::vector<std::string_view> words = split_words(text);
  if (words.empty()) throw std::invalid_argument("command log: empty line");
  const std::optional<Kind> kind = kind_from_name(words[0]);
  if (!kind)
    throw std::invalid_argument("command log: unknown line kind '" + std::string(words[0]) + "'");
  const Schema& schema = schema_of(*kind);
  Line line;
  line.kind = *kind;
  std::size_t at = 1;
  const auto next = [&](std::string_view what) {
    if (at >= words.size())
      throw std::invalid_argument("command log: " + std::string(schema.name) + " line lacks its " +
                                  std::string(what));
    return words[at++];
  };
  try {
    for (const char field : schema.fields) {
      switch (field) {
        case 'T':
          line.t = parse_number(next("rig time"));
          break;
        case 'W':
          line.words.push_back(decode_word(next("name")));
          break;
        case 'C':
          line.count = parse_count(next("count"));
          break;
        case 'N':
          line.number = parse_number(next("number"));
          break;
        case 'V':
          while (at < words.size()) line.values.push_back(parse_number(words[at++]));
          break;
        case 'S':
          while (at < words.size()) line.words.push_back(decode_word(words[at++]));
          break;
      }
    }
  } catch (const std::invalid_argument& error) {
    const std::string message = error.what();
    if (message.starts_with("command log: ")) throw;
    throw std::invalid_argument("command log: " + std::string(schema.name) + " line: " + message);
  }
  if (at < words.size())
    throw std::invalid_argument("command log: " + std::string(schema.name) +
                                " line has trailing words");
  if (line.kind == Kind::tick && line.values.size() % 2 != 0)
    throw std::invalid_argument("command log: tick line needs position, velocity pairs");
  return line;
}

Line rig_line(const std::string& name, std::size_t actuators, double rate_hz) {
  Line line = make_line(Kind::rig, 0.0);
  line.words = {name};
  line.count = actuators;
  line.number = rate_hz;
  return line;
}

Line channels_line(const std::vector<std::string>& channels) {
  Line line = make_line(Kind::channels, 0.0);
  line.words = channels;
  return line;
}

Line clip_line(const std::string& clip, const std::string& mode) {
  Line line = make_line(Kind::clip, 0.0);
  line.words = {clip, mode};
  return line;
}

Line pose_line(double t, double clip_time, std::span<const double> values) {
  Line line = make_line(Kind::pose, t);
  line.number = clip_time;
  line.values.assign(values.begin(), values.end());
  return line;
}

Line tick_line(double t, const EnvelopeOutput& output, double dt) {
  Line line = make_line(Kind::tick, t);
  line.words = {to_string(output.command)};
  line.number = dt;
  line.values.reserve(2 * output.setpoints.size());
  for (const ActuatorSetpoint& setpoint : output.setpoints) {
    line.values.push_back(setpoint.position);
    line.values.push_back(setpoint.velocity);
  }
  return line;
}

Line arm_line(double t, std::span<const std::optional<double>> positions) {
  Line line = make_line(Kind::envelope_arm, t);
  for (const auto& position : positions) line.values.push_back(position.value_or(NAN));
  return line;
}

Line event_line(Kind kind, double t) {
  if (schema_of(kind).fields != "T")
    throw std::invalid_argument("command log: " + std::string(kind_name(kind)) +
                                " is not a plain event");
  return make_line(kind, t);
}

Line state_line(double t, EnvelopeState state) {
  Line line = make_line(Kind::state, t);
  line.words = {to_string(state)};
  return line;
}

Line client_lost_line(double t, std::uint64_t session, const std::string& policy) {
  Line line = make_line(Kind::client_lost, t);
  line.count = session;
  line.words = {policy};
  return line;
}

std::vector<double> tick_positions(const Line& tick) {
  std::vector<double> positions;
  for (std::size_t i = 0; i < tick.values.size(); i += 2) positions.push_back(tick.values[i]);
  return positions;
}

}  // namespace mocap::rig::command_log
