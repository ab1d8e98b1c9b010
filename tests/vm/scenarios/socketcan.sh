#!/bin/sh
# Runs inside the VM (busybox sh): SocketCAN on vcan0. For the ODrive and the MIT rig, runs
# mocap-rig-sim as the devices, candump as the bus recorder and mocap-rig-drive as the host,
# once ending in an e-stop and once in a watchdog trip (poses stop), and checks each bus log.
# Also checks the backend's errors for a missing, a non-CAN and a down interface.
# mocap_bench=1 on the kernel command line adds the 12-actuator 1 kHz measurement.
. /mocap/common.sh

vcan_up

expect_error() {  # expect_error INTERFACE TEXT
  out=$(mocap-rig-drive --rig /mocap/rigs/odrive-can.toml --interface "$1" --duration 0.1 2>&1)
  status=$?
  if [ $status -ne 1 ] || ! echo "$out" | grep -q "CAN interface '$1': $2"; then
    fail "interface $1: expected exit 1 and \"$2\", got $status: $out"
  else
    echo "scenario: interface $1 -> $out"
  fi
}
expect_error nosuch0 "no such interface"
expect_error lo "not a CAN interface"
ip link add dev vcan1 type vcan
expect_error vcan1 "interface is down"

run_case() {  # run_case NAME RIG DRIVE-ARGS...
  name=$1 rig=/mocap/rigs/$2
  shift 2
  start_bus $name "$rig"
  if ! mocap-rig-drive --rig "$rig" --interface vcan0 --log /tmp/$name.drive "$@"; then
    fail "$name: mocap-rig-drive failed"
  fi
  usleep 50000
  kill $dump_pid $sim_pid
  wait $dump_pid $sim_pid 2>/dev/null
  grep -E "estop|idle|exit|received" /tmp/$name.sim | tail -n 4 | sed "s/^/scenario: $name: /"
  mocap-vm-candump-check --rig "$rig" --candump /tmp/$name.candump --drive-log /tmp/$name.drive \
    --name "$name" || {
    fail "$name: bus check"
    grep -v "^tick" /tmp/$name.drive | sed "s/^/scenario: $name: drive log: /"
  }
}

# ODrive leg: 200 Hz, watchdog 0.1 s, hold. MIT arm: 500 Hz, watchdog 0.05 s, home.
run_case odrive-estop odrive-can.toml --duration 2.2 --frequency 0.5 --amplitude 0.5 --estop-at 2.0
# The checker must be able to fail: a bus log without the ODrive Estop frames (ids 0x022,
# 0x042), and one with an invented out-of-limits setpoint (node 1, 360 turns), are rejected.
tampered() {  # tampered CANDUMP: the checker on the odrive-estop drive log and CANDUMP
  mocap-vm-candump-check --rig /mocap/rigs/odrive-can.toml --candump "$1" \
    --drive-log /tmp/odrive-estop.drive --name tampered
}
grep -v -E " 0(22|42)#" /tmp/odrive-estop.candump > /tmp/no-estop.candump
must_fail no-estop "no e-stop frame reached the bus" tampered /tmp/no-estop.candump
cp /tmp/odrive-estop.candump /tmp/invented.candump
echo "(0.000000) vcan0 02C#0000B44300000000" >> /tmp/invented.candump
must_fail invented-setpoint "outside" tampered /tmp/invented.candump

run_case odrive-watchdog odrive-can.toml --duration 3.0 --frequency 0.5 --amplitude 0.5 \
  --stop-poses-at 2.0
run_case mit-estop mit-can.toml --duration 3.0 --frequency 0.5 --amplitude 0.4 --estop-at 2.8
run_case mit-watchdog mit-can.toml --duration 4.5 --frequency 0.5 --amplitude 0.4 \
  --stop-poses-at 2.8

if [ "${mocap_bench:-0}" = 1 ]; then
  rm -f /tmp/sim.ready
  mocap-rig-sim --rig /mocap/rigs/odrive-12.toml --interface vcan0 --quiet \
    --ready-file /tmp/sim.ready > /tmp/bench.sim 2>&1 &
  sim_pid=$!
  wait_for /tmp/sim.ready
  mocap-rig-drive --rig /mocap/rigs/odrive-12.toml --interface vcan0 --rate 1000 \
    --duration 10 --frequency 0.5 --amplitude 0.5 | sed 's/^/scenario: bench: /'
  kill $sim_pid
  wait $sim_pid 2>/dev/null
fi

[ $failures -eq 0 ]
