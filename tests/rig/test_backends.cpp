// rig::make_backend, the one place that builds a backend by kind (mocapd, mocap-rig-drive and
// mocap-bench-rig-timing call it), and what every backend shares through ActuatorBackend:
// between_ticks(), connected(), statistics_text() and the fault queue. Only the shared headers
// are included: what a test sees here is what those callers see.

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/rig/backends.hpp"
#include "mocap/rig/rig_file.hpp"
#include "mocap/rig/serviced_backend.hpp"
#include "rig_test_helpers.hpp"

namespace mocap::rig {
namespace {

using std::chrono::milliseconds;

RigConfig rig_from_file(const char* name) {
  return load_rig_file(std::filesystem::path(MOCAP_RIG_CONFIG_DIR) / name);
}

std::string message_of_make_backend(std::string_view kind, const RigConfig& config) {
  try {
    make_backend(kind, config);
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "";
}

bool built_in(std::string_view kind) {
  const std::vector<std::string_view> kinds = built_in_backends();
  return std::find(kinds.begin(), kinds.end(), kind) != kinds.end();
}

// Every kind a build can have, a rig it drives, and how its counters read before open()
// (which tells the backends apart without their own headers).
struct KindCase {
  const char* kind;
  const char* rig_file;
  const char* statistics;
};
constexpr KindCase kKinds[] = {
    {"sim", "sim.toml", ""},
    {"socketcan", "odrive-can.toml",
     "frames sent 0, received 0, error frames 0, tx-queue-full 0, superseded 0"},
    {"hid", "hid-servo-board.toml", "reports sent 0, received 0, io failures 0, reconnects 0"},
    {"usb", "maestro-usb.toml", "control transfers 0, failed 0, reconnects 0"},
};

TEST(Backends, BuiltInKindsAreKnownAndInOrder) {
  const std::vector<std::string_view> kinds = built_in_backends();
  std::size_t next = 0;
  for (const KindCase& item : kKinds)
    if (next < kinds.size() && kinds[next] == item.kind) ++next;
  EXPECT_EQ(next, kinds.size()) << "a kind that is not sim, socketcan, hid or usb, or out of order";
}

// A kind built in builds its backend; one the build left out is refused naming its option.
TEST(Backends, EachKindBuildsItsBackendOrNamesItsCmakeOption) {
  for (const KindCase& item : kKinds) {
    SCOPED_TRACE(item.kind);
    const RigConfig rig = rig_from_file(item.rig_file);
    if (built_in(item.kind)) {
      EXPECT_EQ(make_backend(item.kind, rig)->statistics_text(), item.statistics);
      continue;
    }
    std::string option = "MOCAP_RIG_";
    for (const char* c = item.kind; *c != 0; ++c)
      option += static_cast<char>(std::toupper(static_cast<unsigned char>(*c)));
    const std::string message = message_of_make_backend(item.kind, rig);
    EXPECT_EQ(message.rfind("rig backend \"" + std::string(item.kind) + "\" is not built in", 0),
              0u)
        << message;
    EXPECT_NE(message.find(option), std::string::npos) << message;
  }
}

TEST(Backends, UnknownKindIsNamedWithTheKindsBuiltIn) {
  const std::string message = message_of_make_backend("serial", rig_from_file("sim.toml"));
  EXPECT_EQ(message.rfind("unknown rig backend \"serial\" (built in: ", 0), 0u) << message;
  for (std::string_view kind : built_in_backends())
    EXPECT_NE(message.find(kind), std::string::npos) << kind << " missing from: " << message;
}

TEST(Backends, ABackendRefusesARigOfAnotherKind) {
  if (!built_in("socketcan")) GTEST_SKIP() << "socketcan is not built in";
  const std::string message = message_of_make_backend("socketcan", rig_from_file("sim.toml"));
  EXPECT_NE(message.find("not socketcan"), std::string::npos) << message;
}

// A backend with its own I/O services it between ticks: before open() that is a logic error.
TEST(Backends, BetweenTicksServicesABackendWithItsOwnIo) {
  if (!built_in("socketcan")) GTEST_SKIP() << "socketcan is not built in";
  const auto backend = make_backend("socketcan", rig_from_file("odrive-can.toml"));
  EXPECT_NE(dynamic_cast<ServicedBackend*>(backend.get()), nullptr);
  EXPECT_THROW(backend->between_ticks(0.01, milliseconds(0)), std::logic_error);
  EXPECT_TRUE(backend->connected());  // a bus has no device to lose
  EXPECT_EQ(backend->reconnects(), 0u);
}

// The options reach the backend: with hid_path set the board is not looked up, that node is
// opened (and here missing).
TEST(Backends, HidPathOptionOpensThatNode) {
  if (!built_in("hid")) GTEST_SKIP() << "hid is not built in";
  BackendOptions options;
  options.hid_path = "/nonexistent/hidraw7";
  const auto backend = make_backend("hid", rig_from_file("hid-servo-board.toml"), options);
  try {
    backend->open();
    FAIL() << "opened " << options.hid_path;
  } catch (const BackendError& error) {
    EXPECT_NE(std::string(error.what()).find("cannot open /nonexistent/hidraw7"), std::string::npos)
        << error.what();
  }
  EXPECT_FALSE(backend->connected());
}

// The sim backend moves its servos on between ticks by the rig time given.
TEST(Backends, BetweenTicksAdvancesTheSimulation) {
  if (!built_in("sim")) GTEST_SKIP() << "sim is not built in";
  const RigConfig rig = rig_from_file("sim.toml");
  const auto backend = make_backend("sim", rig);
  backend->open();
  backend->arm();
  std::vector<ActuatorSetpoint> setpoints;
  for (const ActuatorConfig& actuator : rig.actuators)
    setpoints.push_back({actuator.home_position + 5.0, 0.0});
  backend->send_setpoints(setpoints);
  auto position = [&] {
    return reported_positions(backend->read_feedback(), rig.actuators.size()).at(0).value();
  };
  const double before = position();
  backend->between_ticks(0.0, milliseconds(0));
  EXPECT_DOUBLE_EQ(position(), before);
  backend->between_ticks(0.5, milliseconds(0));
  EXPECT_GT(position(), before + 1.0);
}

// Device error bits in feedback become one fault per actuator, naming it and the bits; a poll
// takes the faults queued since the last one.
TEST(Backends, DeviceErrorsAreFaultsUntilPolled) {
  if (!built_in("sim")) GTEST_SKIP() << "sim is not built in";
  const RigConfig rig = parse_rig(test::all_protocols_rig_toml());
  const auto backend = make_backend("sim", rig);
  backend->open();
  backend->arm();
  backend->estop();  // the simulated ODrive latches ESTOP_REQUESTED in its heartbeat
  backend->between_ticks(0.01, milliseconds(0));
  std::uint32_t odrive_error = 0;
  for (const ActuatorFeedback& item : backend->read_feedback())
    if (rig.actuators[item.actuator].protocol == Protocol::odrive) odrive_error = item.device_error;
  ASSERT_NE(odrive_error, 0u);
  char bits[16];
  std::snprintf(bits, sizeof bits, "%X", odrive_error);
  const std::vector<BackendFault> faults = backend->poll_faults();
  ASSERT_EQ(faults.size(), 1u);
  EXPECT_EQ(rig.actuators[faults[0].actuator].protocol, Protocol::odrive);
  EXPECT_EQ(faults[0].message, "actuator '" + rig.actuators[faults[0].actuator].name +
                                   "' reports device error 0x" + bits);
  EXPECT_TRUE(backend->poll_faults().empty());
}

}  // namespace
}  // namespace mocap::rig
