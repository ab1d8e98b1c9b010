#pragma once
// Small rig files built in code for the rig tests.

#include <string>

#include "mocap/rig/rig_config.hpp"

namespace mocap::rig::test {

// One actuator of every protocol, each on its own transport (so all codecs are exercised).
inline std::string all_protocols_rig_toml() {
  return R"(
[rig]
name = "all"
update_rate_hz = 100.0
watchdog_periods = 10
watchdog_action = "hold"

[transports.can_odrive]
kind = "socketcan"
interface = "vcan0"
[transports.can_mit]
kind = "socketcan"
interface = "vcan1"
[transports.can_open]
kind = "socketcan"
interface = "vcan2"
[transports.board]
kind = "hid"
vendor_id = 0x16C0
product_id = 0x05DF
report_id = 3
slots = 4
sample_type = "int16"
byte_order = "big"
[transports.maestro]
kind = "usb"
product_id = 0x0089
[transports.sim]
kind = "sim"

[mit_models.ak]
position = [-12.5, 12.5]
velocity = [-50.0, 50.0]
kp = [0.0, 500.0]
kd = [0.0, 5.0]
torque = [-18.0, 18.0]

[[actuators]]
name = "odrive_axis"
source = "a.rx"
transport = "can_odrive"
address = 5
protocol = "odrive"
units = "deg"
min_position = -33.3
max_position = 47.7
max_velocity = 200.0
max_acceleration = 2000.0
home_position = 0.0

[[actuators]]
name = "mit_axis"
source = { "a.rx" = 0.5, "b.ry" = 0.5 }
transport = "can_mit"
address = 7
protocol = "mit"
mit_model = "ak"
mit_kp = 50.0
mit_kd = 1.0
units = "deg"
invert = true
min_position = -71.1
max_position = 29.9
max_velocity = 150.0
max_acceleration = 1200.0
home_position = 0.0

[[actuators]]
name = "cia_axis"
source = "b.ry"
transport = "can_open"
address = 9
protocol = "cia402"
units = "counts"
scale = 100.0
min_position = -9000.4
max_position = 12000.6
max_velocity = 20000.0
max_acceleration = 200000.0
home_position = 0
deadband = 3

[[actuators]]
name = "hid_axis"
source = "c.rz"
transport = "board"
address = 2
protocol = "hid"
units = "counts"
scale = 10.0
offset = 100.0
min_position = -1200.5
max_position = 900.5
max_velocity = 3000.0
max_acceleration = 30000.0
home_position = 100

[[actuators]]
name = "maestro_axis"
source = "c.rz"
transport = "maestro"
address = 4
protocol = "maestro"
units = "us"
scale = 10.0
offset = 1500.0
min_position = 1000.1
max_position = 1999.9
max_velocity = 1500.0
max_acceleration = 15000.0
home_position = 1500.0

[[actuators]]
name = "sim_axis"
source = "a.rx"
transport = "sim"
address = 0
protocol = "sim"
units = "rad"
scale = 0.0174532925
min_position = -1.0
max_position = 1.5
max_velocity = 3.0
max_acceleration = 30.0
home_position = 0.0
)";
}

}  // namespace mocap::rig::test
