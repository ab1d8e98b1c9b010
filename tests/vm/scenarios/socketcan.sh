#!/bin/sh
# Runs inside the VM (busybox sh): SocketCAN on vcan0. For the ODrive and the MIT rig, runs
# mocap-rig-sim as the devices, candump as the bus recorder and mocap-rig-drive as the host,
# once ending in an e-stop and once in a watchdog trip (poses stop), and checks each bus log.
# Also checks the backend's errors for a missing, a non-CAN and a down interface.
# mocap_bench=1 on the kernel command line adds the 12-actuator 1 kHz measurement.
failures=0
fail() { echo "scenario: FAIL: $*"; failures=$((failures + 1)); }

wait_for() {  # wait_for FILE: poll (never a fixed sleep) up to ~10 s
  i=0
  while [ ! -e "$1" ] && [ $i -lt 1000 ]; do usleep 10000; i=$((i + 1)); done
  [ -e "$1" ]
}

ip link add dev vcan0 type vcan || fail "cannot create vcan0"
ip link set up vcan0 || fail "cannot bring vcan0 up"
i=0
while ! ip link show vcan0 | grep -q "UP"; do usleep 10000; i=$((i + 1)); [ $i -gt 500 ] && break; done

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
  rm -f /tmp/sim.ready
  mocap-rig-sim --rig "$rig" --interface vcan0 --ready-file /tmp/sim.ready > /tmp/$name.sim 2>&1 &
  sim_pid=$!
  candump -L vcan0 > /tmp/$name.candump 2>/tmp/$name.candump.err &
  dump_pid=$!
  wait_for /tmp/sim.ready || fail "$name: rig-sim never became ready"
  usleep 100000  # candump has no ready signal; give it a moment to bind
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
must_fail() {  # must_fail NAME CANDUMP EXPECTED-TEXT
  out=$(mocap-vm-candump-check --rig /mocap/rigs/odrive-can.toml --candump "$2" \
    --drive-log /tmp/odrive-estop.drive --name "$1")
  if [ $? -eq 0 ] || ! echo "$out" | grep -q "$3"; then
    fail "checker accepted a tampered log ($1): $out"
  else
    echo "scenario: checker rejects $1: $(echo "$out" | head -n 1)"
  fi
}
grep -v -E " 0(22|42)#" /tmp/odrive-estop.candump > /tmp/no-estop.candump
must_fail no-estop /tmp/no-estop.candump "no e-stop frame reached the bus"
cp /tmp/odrive-estop.candump /tmp/invented.candump
echo "(0.000000) vcan0 02C#0000B44300000000" >> /tmp/invented.candump
must_fail invented-setpoint /tmp/invented.candump "outside"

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
