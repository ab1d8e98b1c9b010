#!/bin/sh
# Runs inside the VM (busybox sh): mocapd drives rigs on vcan0 from its demo clip while
# mocap-rig-sim answers as the devices and candump records the bus; mocapctl sends RIG_CONTROL
# over a Unix socket. Cases: ODrive ended by a RIG_CONTROL e-stop, ODrive ended by the watchdog
# (a non-looping playback runs out of poses), MIT ended by SIGUSR1, CiA 402 ended by a
# RIG_CONTROL e-stop. mocap-vm-candump-check replays each mocapd command log through a fresh
# envelope and checks the bus against it. mocap_bench=1 adds 12 ODrive axes at 1 kHz for 10 s.
. /mocap/common.sh

vcan_up

start_case() {  # start_case NAME RIG RIG-KEY-LINES [nolog]: sim, candump, mocapd with [rig]
  name=$1 rig=/mocap/rigs/$2
  log_line="command_log = \"/tmp/$name.log\""
  [ "$4" = nolog ] && log_line=""
  daemon_config $name $rig 'interface = "vcan0"' "$log_line" "$3"
  start_bus $name "$rig"
  start_mocapd $name
}

finish_case() {  # finish_case NAME: stop everything, check the bus against the command log
  kill $mocapd_pid
  wait $mocapd_pid 2>/dev/null
  usleep 50000
  kill $dump_pid $sim_pid
  wait $dump_pid $sim_pid 2>/dev/null
  sed "s/^/scenario: $1: mocapd: /" /tmp/$1.mocapd | grep -v "listening\|clip \"" | tail -n 6
  mocap-vm-candump-check --rig "$rig" --candump /tmp/$1.candump --drive-log /tmp/$1.log \
    --name "$1" || {
    fail "$1: bus check"
    grep -v -E "^(tick|pose)" /tmp/$1.log | sed "s/^/scenario: $1: command log: /"
  }
}

# ODrive leg, 200 Hz: token required, arm, play, RIG_CONTROL e-stop (no token needed).
start_case odrive-estop odrive-can.toml ""
out=$(ctl rig arm --token wrong 2>&1) && fail "odrive-estop: arm with a wrong token: $out"
echo "$out" | grep -q "token" || fail "odrive-estop: wrong token not named: $out"
expect_state armed arm --token vm-token
expect_state running play --token vm-token
wait_for_stat rig.envelope_state tracking || fail "odrive-estop: never tracking"
usleep 1500000
ctl rig status | grep -E "^rig\.(state|ticks|missed|period_jitter_p99|actuator\.left_hip\.)" |
  sed "s/^/scenario: odrive-estop: /"
expect_state estopped estop
usleep 300000
finish_case odrive-estop
# The replay must be able to fail: a command log edited off the envelope is rejected.
awk '$1 == "tick" && $3 == "motion" && ++n == 60 { $5 = $5 + 0.5 } { print }' \
  /tmp/odrive-estop.log > /tmp/off-envelope.log
must_fail off-envelope "replay: tick" mocap-vm-candump-check --rig "$rig" \
  --candump /tmp/odrive-estop.candump --drive-log /tmp/off-envelope.log --name off-envelope

# ODrive leg: a non-looping playback from 1 s runs out; the watchdog stops and disables.
start_case odrive-watchdog odrive-can.toml "loop = false
start_time = 1.0"
expect_state armed arm --token vm-token
expect_state running play --token vm-token
wait_for_stat rig.envelope_state watchdog_disabled || fail "odrive-watchdog: never disabled"
finish_case odrive-watchdog

# MIT arm, 500 Hz (mit-can.toml mapped onto the demo clip): armed and playing from the
# config; SIGUSR1 e-stops.
start_case mit-sigusr1 daemon-mit.toml "armed_on_start = true
play_on_start = true"
wait_for_stat rig.envelope_state tracking || fail "mit-sigusr1: never tracking"
usleep 1500000
kill -USR1 $mocapd_pid
wait_for_stat rig.state estopped || fail "mit-sigusr1: SIGUSR1 did not e-stop"
usleep 200000
finish_case mit-sigusr1

# CiA 402 drive, 250 Hz: NMT start, 0x06 -> 0x07 -> 0x0F, RPDO + SYNC per tick, quick stop.
start_case cia402-estop canopen-cia402.toml ""
expect_state armed arm --token vm-token
expect_state running play --token vm-token
wait_for_stat rig.envelope_state tracking || fail "cia402-estop: never tracking"
usleep 1500000
expect_state estopped estop
usleep 300000
grep -E "operation_enabled|quick_stop" /tmp/cia402-estop.sim | head -n 3 | sed "s/^/scenario: /"
finish_case cia402-estop

if [ "${mocap_bench:-0}" = 1 ]; then
  start_case bench daemon-odrive-12.toml "armed_on_start = true
play_on_start = true" nolog
  usleep 10500000
  ctl rig status | grep -E "^rig\.(ticks|missed|period_jitter)" | sed "s/^/scenario: bench: /"
  kill $mocapd_pid $dump_pid $sim_pid
  wait $mocapd_pid $dump_pid $sim_pid 2>/dev/null
fi

[ $failures -eq 0 ]
