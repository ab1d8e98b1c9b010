#pragma once
// The rig command log's line format, defined once for the writer (mocapd's `[rig] command_log`)
// and every reader (tests, the VM bus and board checkers). One line per event, words separated
// by single spaces, numbers written to round-trip (%.17g; "nan" for an unknown position):
//
//   rig NAME ACTUATORS RATE_HZ          channels NAME...            clip NAME MODE
//   pose T CLIP_T VALUE...              tick T COMMAND DT [POSITION VELOCITY]...
//   envelope-arm T POSITION...          envelope-disarm T    envelope-estop T    envelope-reset T
//   state T STATE                       poses-stopped T      lost T              reconnected T
//   client-lost T SESSION POLICY
//
// T is the rig time (the sum of the tick periods, seconds). Names are written with every byte
// that could split a word or a line (space, control characters, '%', DEL) as %XX, so a clip
// called "my run" stays one word and no name can break a line.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/rig/safety_envelope.hpp"

namespace mocap::rig::command_log {

enum class Kind {
  rig,
  channels,
  clip,
  pose,
  tick,
  envelope_arm,
  envelope_disarm,
  envelope_estop,
  envelope_reset,
  state,
  poses_stopped,
  lost,
  reconnected,
  client_lost,
};

// The first word of a line of this kind ("envelope-arm", ...).
std::string_view kind_name(Kind kind);
std::optional<Kind> kind_from_name(std::string_view name);

// One line, whatever its kind; which fields a kind uses is in the table above (and in the
// schema in command_log.cpp, which both format() and parse() follow).
struct Line {
  Kind kind = Kind::rig;
  double t = 0.0;                  // rig time (every kind but rig, channels, clip)
  std::vector<std::string> words;  // rig: NAME; channels: NAMEs; clip: NAME MODE;
                                   // tick: COMMAND; state: STATE; client-lost: POLICY
  std::uint64_t count = 0;         // rig: ACTUATORS; client-lost: SESSION
  double number = 0.0;             // rig: RATE_HZ; pose: CLIP_T; tick: DT
  std::vector<double> values;      // pose: channel values; tick: position, velocity pairs;
                                   // envelope-arm: positions (NaN: unknown)
};

// The line with its trailing '\n'.
std::string format(const Line& line);
// A line without its '\n'. Throws std::invalid_argument naming what is wrong (an unknown kind,
// a missing or malformed field, trailing words).
Line parse(std::string_view text);

// Builders for the writer.
Line rig_line(const std::string& name, std::size_t actuators, double rate_hz);
Line channels_line(const std::vector<std::string>& channels);
Line clip_line(const std::string& clip, const std::string& mode);
Line pose_line(double t, double clip_time, std::span<const double> values);
Line tick_line(double t, const EnvelopeOutput& output, double dt);
Line arm_line(double t, std::span<const std::optional<double>> positions);
Line event_line(Kind kind, double t);  // envelope-disarm/-estop/-reset, poses-stopped, lost,
                                       // reconnected
Line state_line(double t, EnvelopeState state);
Line client_lost_line(double t, std::uint64_t session, const std::string& policy);

// The positions of a tick line (every other value).
std::vector<double> tick_positions(const Line& tick);

}  // namespace mocap::rig::command_log
