#!/bin/sh
# Runs inside the VM (busybox sh): mocap-bench-rig-timing, the rig tick path against a bare
# timer loop in the same run, on the real kernel paths: 12 ODrive axes at 1 kHz on vcan0
# (SocketCAN backend, mocap-rig-sim answering as the drives) and an HID board at 1 kHz reports
# (hid backend over hidraw, mocap-rig-sim --uhid playing the board). Short loops check that
# the path works; mocap_bench=1 on the kernel command line runs 10 s per loop. TCG emulation
# timings, not real-time ones (docs/vm-tests.md).
failures=0
fail() { echo "scenario: FAIL: $*"; failures=$((failures + 1)); }
seconds=1
[ "${mocap_bench:-0}" = 1 ] && seconds=10

wait_for() {  # wait_for FILE: poll (never a fixed sleep) up to ~10 s
  i=0
  while [ ! -e "$1" ] && [ $i -lt 1000 ]; do usleep 10000; i=$((i + 1)); done
  [ -e "$1" ]
}
bench() {  # bench NAME ARGS...: status 3 (a tick overran by itself) is reported, not failed
  name=$1
  shift
  mocap-bench-rig-timing --seconds $seconds --rounds $seconds "$@" > /tmp/$name.bench 2>&1
  status=$?
  sed "s/^/scenario: $name: /" /tmp/$name.bench
  [ $status -eq 0 ] || [ $status -eq 3 ] || fail "$name: mocap-bench-rig-timing exit $status"
  grep -q "^rig-tick " /tmp/$name.bench || fail "$name: no rig-tick figures"
}

ip link add dev vcan0 type vcan || fail "cannot create vcan0"
ip link set up vcan0 || fail "cannot bring vcan0 up"
rm -f /tmp/sim.ready
mocap-rig-sim --rig /mocap/rigs/daemon-odrive-12.toml --interface vcan0 \
  --ready-file /tmp/sim.ready > /tmp/can.sim 2>&1 &
sim_pid=$!
wait_for /tmp/sim.ready || fail "can: mocap-rig-sim never came up"
bench can --backend socketcan --interface vcan0 --rig /mocap/rigs/daemon-odrive-12.toml
kill $sim_pid
wait $sim_pid 2>/dev/null

wait_for /dev/uhid || fail "no /dev/uhid (uhid module)"
rm -f /tmp/board.ready
mocap-rig-sim --rig /mocap/rigs/hid-servo-board.toml --uhid --log /tmp/hid.board \
  --ready-file /tmp/board.ready > /tmp/hid.sim 2>&1 &
sim_pid=$!
wait_for /tmp/board.ready || fail "hid: the uhid board never came up"
wait_for /dev/hidraw0 || fail "hid: no hidraw node for the uhid board"
bench hid --backend hid --rig /mocap/rigs/hid-servo-board.toml --rate 1000
kill $sim_pid
wait $sim_pid 2>/dev/null
echo "scenario: hid: the board decoded $(grep -c '^out' /tmp/hid.board) output reports"

[ $failures -eq 0 ]
