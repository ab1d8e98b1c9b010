#include "mocap/rig/rig_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <utility>

#include <toml++/toml.h>

#include "mocap/rig/codec/maestro_usb.hpp"
#include "mocap/rig/rig_validation.hpp"

namespace mocap::rig {

namespace {

std::string format_what(const std::string& file, int line, int column, const std::string& key,
                        const std::string& message) {
  std::ostringstream out;
  out << file;
  if (line > 0) out << ':' << line;
  if (line > 0 && column > 0) out << ':' << column;
  out << ": ";
  if (!key.empty()) out << "'" << key << "': ";
  out << message;
  return out.str();
}

// Reads one TOML table, remembering which keys were consumed so that unknown (typically
// misspelt) keys are reported instead of silently ignored.
class TableReader {
 public:
  TableReader(const std::string& file, const toml::table& table, std::string path)
      : file_(file), table_(table), path_(std::move(path)) {}

  [[noreturn]] void fail_at(const toml::node* node, const std::string& key,
                            const std::string& message) const {
    const toml::source_region& where = node ? node->source() : table_.source();
    throw RigFileError(file_, static_cast<int>(where.begin.line),
                       static_cast<int>(where.begin.column), key_path(key), message);
  }

  std::string key_path(const std::string& key) const {
    if (key.empty()) return path_;
    return path_.empty() ? key : path_ + "." + key;
  }

  const toml::node* find(const std::string& key) {
    consumed_.insert(key);
    return table_.get(key);
  }

  bool has(const std::string& key) const { return table_.contains(key); }

  const toml::node& require(const std::string& key) {
    const toml::node* node = find(key);
    if (!node) fail_at(nullptr, key, "missing required key");
    return *node;
  }

  std::string string(const std::string& key) {
    const toml::node& node = require(key);
    if (!node.is_string()) fail_at(&node, key, "expected a string");
    return std::string(*node.as_string());
  }

  std::string string_or(const std::string& key, const std::string& fallback) {
    return has(key) ? string(key) : (find(key), fallback);
  }

  double number(const std::string& key) {
    const toml::node& node = require(key);
    double value = 0.0;
    if (auto integer = node.as_integer())
      value = static_cast<double>(integer->get());
    else if (auto floating = node.as_floating_point())
      value = floating->get();
    else
      fail_at(&node, key, "expected a number");
    if (!std::isfinite(value)) fail_at(&node, key, "must be a finite number");
    return value;
  }

  double number_or(const std::string& key, double fallback) {
    return has(key) ? number(key) : (find(key), fallback);
  }

  double positive(const std::string& key) {
    double value = number(key);
    if (!(value > 0.0)) fail_at(table_.get(key), key, "must be > 0");
    return value;
  }

  double non_negative_or(const std::string& key, double fallback) {
    double value = number_or(key, fallback);
    if (value < 0.0) fail_at(table_.get(key), key, "must be >= 0");
    return value;
  }

  std::int64_t integer(const std::string& key, std::int64_t min, std::int64_t max) {
    const toml::node& node = require(key);
    auto value = node.as_integer();
    if (!value) fail_at(&node, key, "expected an integer");
    if (value->get() < min || value->get() > max)
      fail_at(&node, key, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    return value->get();
  }

  std::int64_t integer_or(const std::string& key, std::int64_t fallback, std::int64_t min,
                          std::int64_t max) {
    return has(key) ? integer(key, min, max) : (find(key), fallback);
  }

  bool boolean_or(const std::string& key, bool fallback) {
    const toml::node* node = find(key);
    if (!node) return fallback;
    if (!node->is_boolean()) fail_at(node, key, "expected true or false");
    return node->as_boolean()->get();
  }

  const toml::table& subtable(const std::string& key) {
    const toml::node& node = require(key);
    if (!node.is_table()) fail_at(&node, key, "expected a table");
    return *node.as_table();
  }

  template <typename Enum>
  Enum choice(const std::string& key, const std::vector<std::pair<std::string, Enum>>& options) {
    std::string text = string(key);
    std::string known;
    for (const auto& [name, value] : options) {
      if (name == text) return value;
      known += (known.empty() ? "" : "|") + name;
    }
    fail_at(table_.get(key), key, "unknown value '" + text + "' (expected " + known + ")");
  }

  template <typename Enum>
  Enum choice_or(const std::string& key, const std::vector<std::pair<std::string, Enum>>& options,
                 Enum fallback) {
    return has(key) ? choice(key, options) : (find(key), fallback);
  }

  void reject_unknown_keys() const {
    for (const auto& [key, node] : table_) {
      std::string name(key.str());
      if (!consumed_.count(name)) fail_at(&node, name, "unknown key");
    }
  }

  const toml::table& table() const { return table_; }
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }

 private:
  const std::string& file_;
  const toml::table& table_;
  std::string path_;
  std::set<std::string> consumed_;
};

const std::vector<std::pair<std::string, Protocol>> kProtocols{
    {"odrive", Protocol::odrive}, {"mit", Protocol::mit},         {"cia402", Protocol::cia402},
    {"hid", Protocol::hid},       {"maestro", Protocol::maestro}, {"sim", Protocol::sim}};
const std::vector<std::pair<std::string, Units>> kUnits{{"deg", Units::deg},
                                                        {"rad", Units::rad},
                                                        {"turns", Units::turns},
                                                        {"us", Units::us},
                                                        {"counts", Units::counts}};
const std::vector<std::pair<std::string, TransportKind>> kTransportKinds{
    {"socketcan", TransportKind::socketcan},
    {"hid", TransportKind::hid},
    {"usb", TransportKind::usb},
    {"sim", TransportKind::sim}};

std::vector<PdoEntry> read_pdo_mapping(TableReader& reader, const std::string& key) {
  const toml::node& node = reader.require(key);
  const toml::array* array = node.as_array();
  if (!array || array->empty()) reader.fail_at(&node, key, "expected a non-empty array of tables");
  std::vector<PdoEntry> mapping;
  int total_bits = 0;
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::node& item = *array->get(i);
    std::string item_path = key + "[" + std::to_string(i) + "]";
    if (!item.is_table()) reader.fail_at(&item, item_path, "expected a table");
    TableReader entry(reader.file(), *item.as_table(), reader.key_path(item_path));
    PdoEntry pdo;
    pdo.index = static_cast<std::uint16_t>(entry.integer("index", 0x1000, 0xFFFF));
    pdo.subindex = static_cast<std::uint8_t>(entry.integer_or("subindex", 0, 0, 0xFF));
    pdo.bits = static_cast<std::uint8_t>(entry.integer("bits", 8, 32));
    if (pdo.bits != 8 && pdo.bits != 16 && pdo.bits != 32)
      entry.fail_at(item.as_table()->get("bits"), "bits", "must be 8, 16 or 32");
    entry.reject_unknown_keys();
    total_bits += pdo.bits;
    mapping.push_back(pdo);
  }
  if (total_bits > 64) reader.fail_at(&node, key, "mapping exceeds the 8 data bytes of a frame");
  return mapping;
}

bool maps_object(const std::vector<PdoEntry>& mapping, std::uint16_t index) {
  for (const PdoEntry& entry : mapping)
    if (entry.index == index) return true;
  return false;
}

TransportConfig read_transport(const std::string& file, const std::string& name,
                               const toml::node& node) {
  std::string path = "transports." + name;
  if (!node.is_table())
    throw RigFileError(file, static_cast<int>(node.source().begin.line),
                       static_cast<int>(node.source().begin.column), path, "expected a table");
  TableReader reader(file, *node.as_table(), path);
  TransportConfig transport;
  transport.name = name;
  transport.kind = reader.choice("kind", kTransportKinds);
  switch (transport.kind) {
    case TransportKind::socketcan: {
      transport.interface = reader.string("interface");
      transport.bitrate = static_cast<int>(reader.integer_or("bitrate", 0, 0, 8'000'000));
      if (reader.has("cia402")) {
        TableReader cia(file, reader.subtable("cia402"), reader.key_path("cia402"));
        Cia402Settings& settings = transport.cia402;
        settings.sync_cob_id =
            static_cast<std::uint16_t>(cia.integer_or("sync_cob_id", 0x080, 1, 0x7FF));
        settings.rpdo_cob_id_base =
            static_cast<std::uint16_t>(cia.integer_or("rpdo_cob_id_base", 0x200, 0x180, 0x580));
        settings.tpdo_cob_id_base =
            static_cast<std::uint16_t>(cia.integer_or("tpdo_cob_id_base", 0x180, 0x180, 0x580));
        if (cia.has("rpdo_mapping")) settings.rpdo_mapping = read_pdo_mapping(cia, "rpdo_mapping");
        if (cia.has("tpdo_mapping")) settings.tpdo_mapping = read_pdo_mapping(cia, "tpdo_mapping");
        if (!maps_object(settings.rpdo_mapping, 0x6040) ||
            !maps_object(settings.rpdo_mapping, 0x607A))
          cia.fail_at(cia.table().get("rpdo_mapping"), "rpdo_mapping",
                      "must map controlword 0x6040 and target position 0x607A");
        if (!maps_object(settings.tpdo_mapping, 0x6041) ||
            !maps_object(settings.tpdo_mapping, 0x6064))
          cia.fail_at(cia.table().get("tpdo_mapping"), "tpdo_mapping",
                      "must map statusword 0x6041 and position actual value 0x6064");
        cia.reject_unknown_keys();
      }
      break;
    }
    case TransportKind::hid: {
      transport.vendor_id = static_cast<std::uint16_t>(reader.integer("vendor_id", 0, 0xFFFF));
      transport.product_id = static_cast<std::uint16_t>(reader.integer("product_id", 0, 0xFFFF));
      transport.serial = reader.string_or("serial", "");
      HidReportLayout& layout = transport.hid_layout;
      layout.report_id = static_cast<std::uint8_t>(reader.integer("report_id", 0, 0xFF));
      layout.slots = static_cast<int>(reader.integer("slots", 1, 32));
      layout.sample_type = reader.choice<SampleType>(
          "sample_type", {{"int16", SampleType::int16}, {"uint16", SampleType::uint16}});
      layout.byte_order = reader.choice_or<ByteOrder>(
          "byte_order", {{"little", ByteOrder::little}, {"big", ByteOrder::big}},
          ByteOrder::little);
      break;
    }
    case TransportKind::usb: {
      transport.vendor_id = static_cast<std::uint16_t>(
          reader.integer_or("vendor_id", codec::kMaestroVendorId, 0, 0xFFFF));
      transport.product_id = static_cast<std::uint16_t>(reader.integer("product_id", 0, 0xFFFF));
      if (transport.vendor_id != codec::kMaestroVendorId)
        reader.fail_at(reader.table().get("vendor_id"), "vendor_id",
                       "only Pololu Maestro (0x1FFB) is supported");
      if (codec::maestro_channel_count(transport.product_id) == 0)
        reader.fail_at(reader.table().get("product_id"), "product_id",
                       "not a Maestro product id (0x0089, 0x008A, 0x008B, 0x008C)");
      transport.serial = reader.string_or("serial", "");
      break;
    }
    case TransportKind::sim:
      break;
  }
  reader.reject_unknown_keys();
  return transport;
}

MitModel read_mit_model(const std::string& file, const std::string& name, const toml::node& node) {
  std::string path = "mit_models." + name;
  if (!node.is_table())
    throw RigFileError(file, static_cast<int>(node.source().begin.line),
                       static_cast<int>(node.source().begin.column), path, "expected a table");
  TableReader reader(file, *node.as_table(), path);
  MitModel model;
  model.name = name;
  auto range = [&](const std::string& key, double& low, double& high) {
    const toml::node& value = reader.require(key);
    const toml::array* array = value.as_array();
    if (!array || array->size() != 2 || !array->get(0)->is_number() || !array->get(1)->is_number())
      reader.fail_at(&value, key, "expected [min, max]");
    low = array->get(0)->value<double>().value_or(0.0);
    high = array->get(1)->value<double>().value_or(0.0);
    if (!std::isfinite(low) || !std::isfinite(high) || !(low < high))
      reader.fail_at(&value, key, "expected finite [min, max] with min < max");
  };
  range("position", model.position_min, model.position_max);
  range("velocity", model.velocity_min, model.velocity_max);
  range("kp", model.kp_min, model.kp_max);
  range("kd", model.kd_min, model.kd_max);
  range("torque", model.torque_min, model.torque_max);
  reader.reject_unknown_keys();
  return model;
}

std::vector<SourceTerm> read_source(TableReader& reader) {
  const toml::node& node = reader.require("source");
  std::vector<SourceTerm> terms;
  if (node.is_string()) {
    terms.push_back({std::string(*node.as_string()), 1.0});
  } else if (const toml::table* table = node.as_table()) {
    for (const auto& [channel, weight] : *table) {
      std::string term_key = "source." + std::string(channel.str());
      if (!weight.is_number()) reader.fail_at(&weight, term_key, "weight must be a number");
      double value = weight.value<double>().value_or(0.0);
      if (!std::isfinite(value)) reader.fail_at(&weight, term_key, "weight must be finite");
      terms.push_back({std::string(channel.str()), value});
    }
  } else {
    reader.fail_at(&node, "source",
                   "expected a channel name or a table of channel = weight (linear combination)");
  }
  if (terms.empty()) reader.fail_at(&node, "source", "names no channel");
  for (const SourceTerm& term : terms)
    if (term.channel.empty()) reader.fail_at(&node, "source", "empty channel name");
  return terms;
}

ActuatorConfig read_actuator(const std::string& file, const toml::table& table,
                             const std::string& path) {
  TableReader reader(file, table, path);
  ActuatorConfig actuator;
  actuator.name = reader.string("name");
  if (actuator.name.empty()) reader.fail_at(table.get("name"), "name", "must not be empty");
  actuator.source = read_source(reader);
  actuator.transport = reader.string("transport");
  actuator.address = static_cast<int>(reader.integer("address", 0, 0x7FF));
  actuator.protocol = reader.choice("protocol", kProtocols);
  actuator.scale = reader.number_or("scale", 1.0);
  if (actuator.scale == 0.0) reader.fail_at(table.get("scale"), "scale", "must not be 0");
  actuator.offset = reader.number_or("offset", 0.0);
  actuator.invert = reader.boolean_or("invert", false);
  actuator.units = reader.choice("units", kUnits);
  actuator.min_position = reader.number("min_position");
  actuator.max_position = reader.number("max_position");
  if (!(actuator.min_position < actuator.max_position))
    reader.fail_at(table.get("max_position"), "max_position", "must be greater than min_position");
  actuator.max_velocity = reader.positive("max_velocity");
  actuator.max_acceleration = reader.positive("max_acceleration");
  actuator.deadband = reader.non_negative_or("deadband", 0.0);
  actuator.home_position = reader.number("home_position");
  if (actuator.home_position < actuator.min_position ||
      actuator.home_position > actuator.max_position)
    reader.fail_at(table.get("home_position"), "home_position",
                   "must lie within [min_position, max_position]");
  if (actuator.protocol == Protocol::mit) {
    actuator.mit_model = reader.string("mit_model");
    actuator.mit_kp = reader.number("mit_kp");
    actuator.mit_kd = reader.number("mit_kd");
  }
  if (reader.has("sim")) {
    TableReader sim(file, reader.subtable("sim"), reader.key_path("sim"));
    actuator.sim.time_constant_s = sim.non_negative_or("time_constant_s", 0.02);
    actuator.sim.max_velocity = sim.non_negative_or("max_velocity", 0.0);
    actuator.sim.max_acceleration = sim.non_negative_or("max_acceleration", 0.0);
    actuator.sim.backlash = sim.non_negative_or("backlash", 0.0);
    sim.reject_unknown_keys();
  }
  reader.reject_unknown_keys();
  return actuator;
}

}  // namespace

RigFileError::RigFileError(std::string file, int line, int column, std::string key,
                           std::string message)
    : std::runtime_error(format_what(file, line, column, key, message)),
      file_(std::move(file)),
      line_(line),
      column_(column),
      key_(std::move(key)),
      message_(std::move(message)) {}

RigConfig parse_rig(std::string_view toml_text, const std::string& source_name) {
  toml::table root;
  try {
    root = toml::parse(toml_text, source_name);
  } catch (const toml::parse_error& error) {
    throw RigFileError(source_name, static_cast<int>(error.source().begin.line),
                       static_cast<int>(error.source().begin.column), "",
                       std::string(error.description()));
  }

  TableReader top(source_name, root, "");
  RigConfig config;
  {
    TableReader rig(source_name, top.subtable("rig"), "rig");
    config.name = rig.string("name");
    config.update_rate_hz = rig.positive("update_rate_hz");  // range: rig_validation
    config.watchdog_periods = static_cast<int>(rig.integer("watchdog_periods", 1, 1'000'000));
    config.watchdog_action = rig.choice<WatchdogAction>(
        "watchdog_action", {{"hold", WatchdogAction::hold}, {"home", WatchdogAction::home}});
    config.soft_start_speed_scale = rig.number_or("soft_start_speed_scale", 0.25);
    if (!(config.soft_start_speed_scale > 0.0 && config.soft_start_speed_scale <= 1.0))
      rig.fail_at(rig.table().get("soft_start_speed_scale"), "soft_start_speed_scale",
                  "must be in (0, 1]");
    rig.reject_unknown_keys();
  }

  for (const auto& [name, node] : top.subtable("transports"))
    config.transports.emplace(std::string(name.str()),
                              read_transport(source_name, std::string(name.str()), node));

  if (top.has("mit_models"))
    for (const auto& [name, node] : top.subtable("mit_models"))
      config.mit_models.emplace(std::string(name.str()),
                                read_mit_model(source_name, std::string(name.str()), node));

  const toml::node& actuators_node = top.require("actuators");
  const toml::array* actuators = actuators_node.as_array();
  if (!actuators || actuators->empty())
    top.fail_at(&actuators_node, "actuators", "expected a non-empty array of [[actuators]]");
  std::vector<const toml::node*> actuator_nodes;
  for (std::size_t i = 0; i < actuators->size(); ++i) {
    const toml::node& item = *actuators->get(i);
    std::string path = "actuators[" + std::to_string(i) + "]";
    if (!item.is_table()) top.fail_at(&item, path, "expected a table");
    config.actuators.push_back(read_actuator(source_name, *item.as_table(), path));
    actuator_nodes.push_back(&item);
  }
  top.reject_unknown_keys();

  // Cross-checks (names, transports, protocol/units, wire ranges) live in rig_validation so
  // that programmatically built configs get the same checks.
  if (auto problem = find_rig_problem(config)) {
    // Located at the key when the file has it (keys may be dotted: "sim.time_constant_s").
    const toml::node* node = nullptr;
    std::string key = problem->key;
    if (problem->actuator_index >= 0) {
      const toml::table& table =
          *actuator_nodes[static_cast<std::size_t>(problem->actuator_index)]->as_table();
      node = table.at_path(problem->key).node();
      if (!node) node = actuator_nodes[static_cast<std::size_t>(problem->actuator_index)];
      key = "actuators[" + std::to_string(problem->actuator_index) + "]." + problem->key;
    } else {
      node = root.at_path(problem->key).node();
    }
    const toml::source_region& where = node ? node->source() : root.source();
    throw RigFileError(source_name, static_cast<int>(where.begin.line),
                       static_cast<int>(where.begin.column), key, problem->message);
  }
  return config;
}

RigConfig load_rig_file(const std::filesystem::path& path) {
  const auto fail = [&](const std::string& problem) {
    throw RigFileError(path.string(), 0, 0, "", problem);
  };
  // O_NONBLOCK and a regular-file check: a FIFO would otherwise block startup in open().
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) fail(std::string("cannot open rig file: ") + std::strerror(errno));
  std::string text;
  struct stat info {};
  const bool regular = ::fstat(fd, &info) == 0 && S_ISREG(info.st_mode);
  if (regular) {
    char buffer[16384];
    for (;;) {
      const ssize_t got = ::read(fd, buffer, sizeof buffer);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) {
        const int error = got < 0 ? errno : 0;
        ::close(fd);
        if (error != 0) fail(std::string("cannot read rig file: ") + std::strerror(error));
        break;
      }
      text.append(buffer, static_cast<std::size_t>(got));
    }
  } else {
    ::close(fd);
    fail("cannot read rig file: not a regular file (a FIFO, device, socket or directory)");
  }
  return parse_rig(text, path.string());
}

}  // namespace mocap::rig
