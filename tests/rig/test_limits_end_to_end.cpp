// "No input can command a position outside the limits": random and adversarial poses go
// through mapping + envelope + every protocol's codec; every byte put on a (simulated) wire is
// decoded again and each decoded position must lie within the configured limits.

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/channel_mapping.hpp"
#include "mocap/rig/codec/cia402.hpp"
#include "mocap/rig/codec/hid_report.hpp"
#include "mocap/rig/codec/mit_can.hpp"
#include "mocap/rig/codec/odrive_can.hpp"
#include "mocap/rig/rig_file.hpp"
#include "mocap/rig/safety_envelope.hpp"
#include "mocap/rig/setpoint_encoding.hpp"
#include "mocap/rig/sim/sim_backend.hpp"
#include "mocap/rig/units.hpp"
#include "rig_test_helpers.hpp"

namespace mocap::rig {
namespace {

namespace odrive = codec::odrive;
namespace mit = codec::mit;
namespace cia402 = codec::cia402;

const ActuatorConfig& actuator_on(const RigConfig& rig, const std::string& transport) {
  for (const ActuatorConfig& actuator : rig.actuators)
    if (actuator.transport == transport) return actuator;
  throw std::logic_error("no actuator on " + transport);
}

// Decodes one wire record; returns how many positions it carried, failing on any outside.
int check_record(const RigConfig& rig, const sim::WireRecord& record) {
  using Kind = sim::WireRecord::Kind;
  if (record.kind == Kind::direct) {
    const ActuatorConfig& a = rig.actuators[record.actuator];
    EXPECT_GE(record.direct_position, a.min_position);
    EXPECT_LE(record.direct_position, a.max_position);
    return 1;
  }
  const ActuatorConfig& a = actuator_on(rig, record.transport);
  if (record.kind == Kind::can && a.protocol == Protocol::odrive) {
    auto input = odrive::decode_set_input_pos(record.can);
    if (!input) return 0;
    const double turns = input->position_turns;
    EXPECT_GE(turns, to_turns(a.min_position, a.units));
    EXPECT_LE(turns, to_turns(a.max_position, a.units));
    EXPECT_GE(from_turns(turns, a.units), a.min_position);
    EXPECT_LE(from_turns(turns, a.units), a.max_position) << turns;
    return 1;
  }
  if (record.kind == Kind::can && a.protocol == Protocol::mit) {
    if (record.can.id != static_cast<std::uint32_t>(a.address)) return 0;
    auto command = mit::decode_command(record.can, rig.mit_model_of(a));
    if (!command) return 0;
    EXPECT_GE(from_radians(command->position_rad, a.units), a.min_position);
    EXPECT_LE(from_radians(command->position_rad, a.units), a.max_position);
    return 1;
  }
  if (record.kind == Kind::can && a.protocol == Protocol::cia402) {
    auto rpdo = cia402::decode_rpdo(rig.transport_of(a).cia402, record.can);
    if (!rpdo) return 0;
    EXPECT_GE(rpdo->target_position, a.min_position);
    EXPECT_LE(rpdo->target_position, a.max_position);
    return 1;
  }
  if (record.kind == Kind::hid_report) {
    auto slots = codec::hid::decode_report(rig.transport_of(a).hid_layout, record.hid_report);
    const std::int32_t value = slots.at(static_cast<std::size_t>(a.address));
    EXPECT_GE(value, a.min_position);
    EXPECT_LE(value, a.max_position);
    return 1;
  }
  if (record.kind == Kind::usb_control && record.usb.request == 0x85 && record.usb.value != 0) {
    EXPECT_EQ(record.usb.index, a.address);
    EXPECT_GE(record.usb.value / 4.0, a.min_position);
    EXPECT_LE(record.usb.value / 4.0, a.max_position);
    return 1;
  }
  return 0;
}

TEST(LimitsEndToEnd, RandomPosesThroughEnvelopeAndEveryCodecStayInLimits) {
  const RigConfig rig = parse_rig(test::all_protocols_rig_toml(), "all.toml");
  const std::vector<std::string> layout{"a.rx", "b.ry", "c.rz"};
  const ChannelMapping mapping(rig, layout);
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  constexpr double kInf = std::numeric_limits<double>::infinity();

  std::map<std::string, int> decoded;
  for (std::uint64_t seed : {7u, 77u, 777u}) {
    SCOPED_TRACE(seed);
    std::mt19937_64 random(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::uniform_real_distribution<double> log_dt(std::log(5e-4), std::log(0.1));
    sim::SimBackend backend(rig);
    backend.record_wire(true);
    SafetyEnvelope envelope(rig);
    backend.open();
    std::vector<double> channels(layout.size(), 0.0);
    for (int tick = 0; tick < 4000; ++tick) {
      const double event = unit(random);
      if (event < 0.002)
        envelope.estop();
      else if (event < 0.004)
        envelope.reset_estop();
      else if (event < 0.005)
        envelope.disarm();
      if (!envelope.armed() && envelope.state() != EnvelopeState::estopped && unit(random) < 0.05) {
        backend.arm();
        backend.advance(0.001);
        std::vector<ActuatorFeedback> feedback = backend.read_feedback();
        envelope.arm(reported_positions(feedback, rig.actuators.size()));
      }
      for (double& value : channels) {
        const double kind = unit(random);
        if (kind < 0.03)
          value = kNaN;
        else if (kind < 0.05)
          value = unit(random) < 0.5 ? kInf : -kInf;
        else if (kind < 0.08)
          value = (unit(random) - 0.5) * 1e300;
        else if (kind < 0.25)
          value = (unit(random) - 0.5) * 2e4;  // jumps far past the limits
        else if (kind < 0.7)
          value = std::isfinite(value) ? value + (unit(random) - 0.5) * 5 : 0.0;
      }
      if (unit(random) < 0.95) envelope.submit_pose(mapping.combine(channels));
      const double dt = std::exp(log_dt(random));
      apply(envelope.tick(dt), backend);
      backend.advance(dt);
      backend.read_feedback();
      for (const sim::WireRecord& record : backend.take_wire_log()) {
        const int positions = check_record(rig, record);
        if (positions > 0) decoded[record.transport] += positions;
        if (::testing::Test::HasFailure()) FAIL() << "seed " << seed << " tick " << tick;
      }
    }
  }
  for (const auto& [name, transport] : rig.transports) {
    SCOPED_TRACE(name);
    EXPECT_GT(decoded[name], 1000);  // every codec really carried positions
  }
}

// The encoders themselves never produce an out-of-limit position, whatever they are handed
// (defence in depth below the envelope): NaN, infinities, huge values, exact limits.
TEST(LimitsEndToEnd, EncodersClampAnyInputIntoLimits) {
  const RigConfig rig = parse_rig(test::all_protocols_rig_toml(), "all.toml");
  std::mt19937_64 random(2024);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (const ActuatorConfig& a : rig.actuators) {
    SCOPED_TRACE(a.name);
    const double range = a.max_position - a.min_position;
    std::vector<double> inputs{a.min_position,
                               a.max_position,
                               std::nextafter(a.max_position, 1e300),
                               std::nextafter(a.min_position, -1e300),
                               std::numeric_limits<double>::quiet_NaN(),
                               std::numeric_limits<double>::infinity(),
                               -std::numeric_limits<double>::infinity(),
                               1e300,
                               -1e300};
    for (int i = 0; i < 20000; ++i)
      inputs.push_back(a.min_position - range + 3 * range * unit(random));
    for (double position : inputs) {
      sim::WireRecord record;
      record.transport = a.transport;
      const ActuatorSetpoint setpoint{position, 0.0};
      switch (a.protocol) {
        case Protocol::odrive:
          record.can = encode_odrive_setpoint(a, setpoint);
          break;
        case Protocol::mit:
          record.can = encode_mit_setpoint(a, rig.mit_model_of(a), setpoint);
          break;
        case Protocol::cia402:
          record.can = encode_cia402_setpoint(a, rig.transport_of(a).cia402, 0x0F, setpoint);
          break;
        case Protocol::hid: {
          std::vector<std::int32_t> slots(4, 0);
          slots[static_cast<std::size_t>(a.address)] = counts_position(a, position);
          record.kind = sim::WireRecord::Kind::hid_report;
          record.hid_report = codec::hid::encode_report(rig.transport_of(a).hid_layout, slots);
          break;
        }
        case Protocol::maestro:
          record.kind = sim::WireRecord::Kind::usb_control;
          record.usb = encode_maestro_setpoint(a, setpoint);
          break;
        case Protocol::sim:
          continue;
      }
      ASSERT_EQ(check_record(rig, record), 1);
      if (::testing::Test::HasFailure()) FAIL() << "input " << position;
    }
  }
}

}  // namespace
}  // namespace mocap::rig
