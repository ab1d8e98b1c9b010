// The usb (Maestro) backend's contract on a host without the device: the speed/acceleration
// limits it programs, which rigs it accepts, and the errors that name a missing controller.
// Driving a controller (targets, state reads, unplug and replug) runs against the kernel's real
// USB stack with a gadget in the VM (tests/vm/scenarios/usb.sh).

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "mocap/rig/rig_file.hpp"
#include "mocap/rig/usb/maestro_backend.hpp"
#include "rig_test_helpers.hpp"

namespace mocap::rig {
namespace {

TEST(MaestroLimits, SpeedInQuarterMicrosecondsPerTenMilliseconds) {
  EXPECT_EQ(usb::maestro_speed_limit(2000.0), 80);  // 2000 us/s = 20 us per 10 ms
  EXPECT_EQ(usb::maestro_speed_limit(1500.0), 60);
  EXPECT_EQ(usb::maestro_speed_limit(26.0), 2);  // rounded up: never slower than the rig
  EXPECT_EQ(usb::maestro_speed_limit(0.0), 0);   // 0 = unlimited on the device
  EXPECT_EQ(usb::maestro_speed_limit(1e7), 0);   // does not fit in 16 bits
  EXPECT_EQ(usb::maestro_speed_limit(std::numeric_limits<double>::quiet_NaN()), 0);
}

TEST(MaestroLimits, AccelerationInQuarterMicrosecondsPerTenMillisecondsPer80Milliseconds) {
  EXPECT_EQ(usb::maestro_acceleration_limit(20000.0), 64);  // 312.5 us/s² per unit
  EXPECT_EQ(usb::maestro_acceleration_limit(15000.0), 48);
  EXPECT_EQ(usb::maestro_acceleration_limit(312.6), 2);
  EXPECT_EQ(usb::maestro_acceleration_limit(255 * 312.5), 255);
  EXPECT_EQ(usb::maestro_acceleration_limit(256 * 312.5), 0);  // above 255: unlimited
}

TEST(MaestroLimits, DeviceLimitNeverBelowTheRigLimit) {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> speed(1.0, 1.6e6), acceleration(1.0, 79000.0);
  for (int i = 0; i < 10000; ++i) {
    const double v = speed(random), a = acceleration(random);
    const std::uint16_t speed_units = usb::maestro_speed_limit(v);
    const std::uint16_t accel_units = usb::maestro_acceleration_limit(a);
    ASSERT_GT(speed_units, 0) << v;
    ASSERT_GE(speed_units * 25.0, v);
    ASSERT_LT((speed_units - 1) * 25.0, v);
    ASSERT_GT(accel_units, 0) << a;
    ASSERT_GE(accel_units * 312.5, a);
    ASSERT_LT((accel_units - 1) * 312.5, a);
  }
}

TEST(MaestroBackend, RejectsActuatorsOfOtherProtocols) {
  const RigConfig all = parse_rig(test::all_protocols_rig_toml());
  try {
    usb::MaestroBackend backend(all);
    FAIL() << "accepted a rig with CAN and HID actuators";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("is not a maestro actuator"), std::string::npos)
        << error.what();
  }
}

TEST(MaestroBackend, MissingControllerIsAnErrorNamingIt) {
  RigConfig rig = load_rig_file(std::string(MOCAP_RIG_CONFIG_DIR) + "/maestro-usb.toml");
  rig.transports.at("maestro").serial = "no-such-maestro";
  usb::MaestroBackend backend(rig);
  try {
    backend.open();
    FAIL() << "opened a Maestro that is not there";
  } catch (const BackendError& error) {
    const std::string what = error.what();
    EXPECT_EQ(what.rfind("Maestro 1ffb:008a serial 'no-such-maestro' (transport 'maestro'): ", 0),
              0u)
        << what;
  }
  EXPECT_FALSE(backend.connected());
  const ActuatorSetpoint setpoints[2] = {{1500.0, 0.0}, {1400.0, 0.0}};
  EXPECT_THROW(backend.send_setpoints(setpoints), std::logic_error);
  EXPECT_THROW(backend.read_feedback(), std::logic_error);
}

}  // namespace
}  // namespace mocap::rig
