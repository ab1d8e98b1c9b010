#include "mocap/rig/rig_validation.hpp"

#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "mocap/rig/codec/maestro_usb.hpp"
#include "mocap/rig/units.hpp"

namespace mocap::rig {

namespace {

std::string format_number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

TransportKind transport_kind_for(Protocol protocol) {
  switch (protocol) {
    case Protocol::odrive:
    case Protocol::mit:
    case Protocol::cia402:
      return TransportKind::socketcan;
    case Protocol::hid:
      return TransportKind::hid;
    case Protocol::maestro:
      return TransportKind::usb;
    case Protocol::sim:
      return TransportKind::sim;
  }
  return TransportKind::sim;
}

std::optional<std::string> units_problem(Protocol protocol, Units units) {
  switch (protocol) {
    case Protocol::odrive:
    case Protocol::mit:
      if (!is_angular(units)) return "protocol " + to_string(protocol) + " needs deg, rad or turns";
      break;
    case Protocol::cia402:
    case Protocol::hid:
      if (units != Units::counts) return "protocol " + to_string(protocol) + " needs counts";
      break;
    case Protocol::maestro:
      if (units != Units::us) return "protocol maestro needs us (microseconds)";
      break;
    case Protocol::sim:
      break;
  }
  return std::nullopt;
}

std::optional<RigProblem> actuator_problem(const RigConfig& config, const ActuatorConfig& actuator,
                                           int index) {
  auto problem = [index](std::string key, std::string message) {
    return RigProblem{index, std::move(key), std::move(message)};
  };
  const double values[] = {actuator.scale,        actuator.offset,        actuator.min_position,
                           actuator.max_position, actuator.max_velocity,  actuator.max_acceleration,
                           actuator.deadband,     actuator.home_position, actuator.mit_kp,
                           actuator.mit_kd};
  for (double value : values)
    if (!std::isfinite(value))
      return problem("", "actuator '" + actuator.name + "' has a non-finite number");
  if (actuator.name.empty()) return problem("name", "must not be empty");
  if (actuator.source.empty()) return problem("source", "names no channel");
  for (const SourceTerm& term : actuator.source)
    if (term.channel.empty() || !std::isfinite(term.weight))
      return problem("source", "needs channel names with finite weights");
  if (actuator.scale == 0.0) return problem("scale", "must not be 0");
  if (!(actuator.min_position < actuator.max_position))
    return problem("max_position", "must be greater than min_position");
  if (actuator.home_position < actuator.min_position ||
      actuator.home_position > actuator.max_position)
    return problem("home_position", "must lie within [min_position, max_position]");
  if (!(actuator.max_velocity > 0.0)) return problem("max_velocity", "must be > 0");
  if (!(actuator.max_acceleration > 0.0)) return problem("max_acceleration", "must be > 0");
  if (actuator.deadband < 0.0) return problem("deadband", "must be >= 0");
  if (!(actuator.sim.time_constant_s >= 0.0 &&
        actuator.sim.time_constant_s <= kMaxSimTimeConstant_s))
    return problem("sim.time_constant_s", "must be in [0, " + format_number(kMaxSimTimeConstant_s) +
                                              "] s, got " +
                                              format_number(actuator.sim.time_constant_s));

  auto transport = config.transports.find(actuator.transport);
  if (transport == config.transports.end())
    return problem("transport", "unknown transport '" + actuator.transport + "'");
  TransportKind needed = transport_kind_for(actuator.protocol);
  // A sim transport can stand in for a CAN bus or a Maestro, but an HID board needs its
  // report layout, which only an hid transport has.
  const bool sim_stand_in =
      transport->second.kind == TransportKind::sim && actuator.protocol != Protocol::hid;
  if (transport->second.kind != needed && !sim_stand_in)
    return problem("transport", "protocol " + to_string(actuator.protocol) + " needs a " +
                                    to_string(needed) + " transport, '" + actuator.transport +
                                    "' is " + to_string(transport->second.kind));
  if (auto units = units_problem(actuator.protocol, actuator.units))
    return problem("units", *units);

  // Integer wire positions (counts, quarter-microseconds) are rounded inwards, so the limits
  // must contain at least one representable value.
  const double wire_step = actuator.protocol == Protocol::maestro ? 0.25 : 1.0;
  if ((actuator.protocol == Protocol::cia402 || actuator.protocol == Protocol::hid ||
       actuator.protocol == Protocol::maestro) &&
      std::ceil(actuator.min_position / wire_step) > std::floor(actuator.max_position / wire_step))
    return problem("max_position", "limits contain no position the wire format can represent");

  const int address = actuator.address;
  switch (actuator.protocol) {
    case Protocol::odrive:
      if (address < 0 || address > 0x3F) return problem("address", "ODrive node id must be 0..63");
      break;
    case Protocol::mit: {
      if (address < 1 || address > 0xFF) return problem("address", "MIT motor id must be 1..255");
      auto model = config.mit_models.find(actuator.mit_model);
      if (model == config.mit_models.end())
        return problem("mit_model", "unknown MIT model '" + actuator.mit_model + "'");
      const MitModel& mit = model->second;
      if (to_radians(actuator.min_position, actuator.units) < mit.position_min ||
          to_radians(actuator.max_position, actuator.units) > mit.position_max)
        return problem("max_position",
                       "limits exceed the position range of MIT model '" + mit.name + "'");
      if (actuator.mit_kp < mit.kp_min || actuator.mit_kp > mit.kp_max)
        return problem("mit_kp", "outside the kp range of MIT model '" + mit.name + "'");
      if (actuator.mit_kd < mit.kd_min || actuator.mit_kd > mit.kd_max)
        return problem("mit_kd", "outside the kd range of MIT model '" + mit.name + "'");
      break;
    }
    case Protocol::cia402:
      if (address < 1 || address > 127) return problem("address", "CANopen node id must be 1..127");
      if (actuator.min_position < std::numeric_limits<std::int32_t>::min() ||
          actuator.max_position > std::numeric_limits<std::int32_t>::max())
        return problem("max_position", "limits exceed the int32 target position range");
      break;
    case Protocol::hid: {
      const HidReportLayout& layout = transport->second.hid_layout;
      if (transport->second.kind == TransportKind::hid && address >= layout.slots)
        return problem("address",
                       "HID slot must be < slots (" + std::to_string(layout.slots) + ")");
      double low = layout.sample_type == SampleType::int16 ? -32768.0 : 0.0;
      double high = layout.sample_type == SampleType::int16 ? 32767.0 : 65535.0;
      if (actuator.min_position < low || actuator.max_position > high)
        return problem("max_position", "limits exceed the report's sample type range");
      break;
    }
    case Protocol::maestro: {
      int channels = transport->second.kind == TransportKind::usb
                         ? codec::maestro_channel_count(transport->second.product_id)
                         : 24;
      if (address < 0 || address >= channels)
        return problem("address", "Maestro channel must be < " + std::to_string(channels));
      // Target 0 means "stop pulses", so a position must stay above it.
      if (actuator.min_position < 0.25 || actuator.max_position > 65535.0 / 4.0)
        return problem("max_position", "Maestro limits must lie within [0.25, 16383.75] us");
      break;
    }
    case Protocol::sim:
      break;
  }
  return std::nullopt;
}

// The rig thread's period and the watchdog timeout derived from it (docs/rig-safety.md).
std::optional<RigProblem> rate_problem(const RigConfig& config) {
  const double rate = config.update_rate_hz;
  if (!(rate >= kMinUpdateRateHz && rate <= kMaxUpdateRateHz))
    return RigProblem{-1, "rig.update_rate_hz",
                      "must be in [" + format_number(kMinUpdateRateHz) + ", " +
                          format_number(kMaxUpdateRateHz) + "] Hz, got " + format_number(rate)};
  if (config.watchdog_periods < 1) return RigProblem{-1, "rig.watchdog_periods", "must be >= 1"};
  if (config.watchdog_timeout_s() > kMaxWatchdogTimeout_s)
    return RigProblem{
        -1, "rig.watchdog_periods",
        "watchdog_periods / update_rate_hz = " + format_number(config.watchdog_timeout_s()) +
            " s; must be at most " + format_number(kMaxWatchdogTimeout_s) + " s"};
  return std::nullopt;
}

}  // namespace

std::optional<RigProblem> find_rig_problem(const RigConfig& config) {
  if (config.name.empty()) return RigProblem{-1, "rig.name", "must not be empty"};
  if (auto problem = rate_problem(config)) return problem;
  if (!(config.soft_start_speed_scale > 0.0 && config.soft_start_speed_scale <= 1.0))
    return RigProblem{-1, "rig.soft_start_speed_scale", "must be in (0, 1]"};
  if (config.actuators.empty()) return RigProblem{-1, "actuators", "the rig has no actuator"};

  std::set<std::string> names;
  std::map<std::string, Protocol> bus_protocol;
  std::set<std::pair<std::string, int>> addresses;
  for (std::size_t i = 0; i < config.actuators.size(); ++i) {
    const ActuatorConfig& actuator = config.actuators[i];
    const int index = static_cast<int>(i);
    if (auto problem = actuator_problem(config, actuator, index)) return problem;
    if (!names.insert(actuator.name).second)
      return RigProblem{index, "name", "duplicate actuator name '" + actuator.name + "'"};
    // Mixed protocols on one CAN bus would collide (MIT ids overlap ODrive and CANopen ids).
    auto [bus, inserted] = bus_protocol.emplace(actuator.transport, actuator.protocol);
    if (!inserted && bus->second != actuator.protocol)
      return RigProblem{index, "protocol",
                        "transport '" + actuator.transport + "' already carries protocol " +
                            to_string(bus->second) + "; one protocol per transport"};
    if (!addresses.insert({actuator.transport, actuator.address}).second)
      return RigProblem{index, "address",
                        "address " + std::to_string(actuator.address) +
                            " is already used on transport '" + actuator.transport + "'"};
  }
  return std::nullopt;
}

void validate_rig(const RigConfig& config) {
  if (auto problem = find_rig_problem(config)) {
    std::string where =
        problem->actuator_index >= 0
            ? "actuators[" + std::to_string(problem->actuator_index) + "]." + problem->key
            : problem->key;
    throw std::invalid_argument("rig '" + config.name + "': '" + where + "': " + problem->message);
  }
}

}  // namespace mocap::rig
