#pragma once
// A USB-HID servo board played through /dev/uhid (Linux user-space HID): the kernel sees a real
// HID device (hidraw node included), so the hid backend drives it through hidapi unchanged.
// Output reports set the servo targets (servo models, sim/servo_model.hpp); input reports with
// the same layout carry the servo positions back; a board timeout (no report for a while)
// lets the servos go limp, as the boards do. Unplug/replug destroys/re-creates the device.

#include <cstdio>
#include <string>
#include <vector>

#include "mocap/rig/rig_config.hpp"
#include "mocap/rig/sim/servo_model.hpp"

namespace mocap::rig::tools {

struct UhidBoardOptions {
  double input_rate_hz = 100.0;  // input reports per second (0: none)
  double board_timeout_s = 0.1;  // servos go limp after this long without an output report
  double start_offset = 0.0;     // servos start this far (actuator units) from home
};

class UhidBoard {
 public:
  // Plays `transport` (an hid transport of `config`). Opens /dev/uhid; throws
  // std::runtime_error naming it when that fails.
  UhidBoard(const RigConfig& config, const std::string& transport, UhidBoardOptions options,
            std::FILE* log);
  ~UhidBoard();
  UhidBoard(const UhidBoard&) = delete;
  UhidBoard& operator=(const UhidBoard&) = delete;

  void plug();    // UHID_CREATE2
  void unplug();  // UHID_DESTROY
  bool plugged() const { return plugged_; }
  int fd() const { return fd_; }
  // Handles every pending uhid event (output reports, get/set report requests).
  void handle_events(double now_s);
  // Moves the servos, applies the board timeout and sends an input report when due.
  void advance(double now_s);

  std::size_t output_reports() const { return output_reports_; }
  std::size_t input_reports() const { return input_reports_; }

 private:
  void write_event(const void* event, std::size_t size, const char* what);
  void on_output(const std::uint8_t* data, std::size_t size, double now_s);

  const TransportConfig& transport_;
  UhidBoardOptions options_;
  std::FILE* log_;
  std::vector<int> slot_actuator_;  // per slot: actuator index, -1 when unused
  std::vector<ActuatorConfig> actuators_;
  std::vector<sim::ServoModel> servos_;  // per actuator of this transport
  std::vector<std::size_t> servo_slot_;
  int fd_ = -1;
  bool plugged_ = false;
  bool limp_ = true;
  double last_output_s_ = -1.0;
  double last_advance_s_ = 0.0;
  double next_input_s_ = 0.0;
  std::size_t output_reports_ = 0, input_reports_ = 0;
};

// The HID report descriptor of such a board: vendor page, one output and one input report of
// the layout's size (report id when not 0), byte-wide fields.
std::vector<std::uint8_t> board_report_descriptor(const HidReportLayout& layout);

// mocap-rig-sim --uhid: plays the rig's hid transport (the first one when `transport` is
// empty) until SIGINT/SIGTERM or `duration_s`; SIGUSR1 unplugs the board, the next replugs it.
// Logs to `log_file` (stdout when empty); writes `ready_file` once the device exists.
int run_uhid_board(const std::string& rig_file, std::string transport, double duration_s,
                   const std::string& ready_file, const std::string& log_file,
                   const UhidBoardOptions& options);

}  // namespace mocap::rig::tools
