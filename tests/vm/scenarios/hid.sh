#!/bin/sh
# Runs inside the VM (busybox sh): a USB-HID servo board played by `mocap-rig-sim --uhid`
# (/dev/uhid: the kernel's hid core, hid-generic and hidraw see a real HID device) and driven
# by mocap-rig-drive through hidapi's hidraw backend, with config/rigs/hid-servo-board.toml.
# Three runs: ending in an e-stop, ending in a watchdog trip, and one with an unplug + replug
# in the middle; mocap-vm-usb-check compares what the board decoded with what the envelope
# commanded. Also checks the error for a board that is not there. mocap_bench=1 on the kernel
# command line adds a 10 s run at 1 kHz reports.
. /mocap/common.sh
rig=/mocap/rigs/hid-servo-board.toml

wait_for /dev/uhid || fail "no /dev/uhid (uhid module)"

out=$(mocap-rig-drive --rig $rig --duration 0.1 2>&1)
status=$?
if [ $status -ne 1 ] || ! echo "$out" | grep -q "HID device 16c0:05df (transport 'board'): not found"; then
  fail "no board: expected exit 1 and \"not found\", got $status: $out"
else
  echo "scenario: no board -> $out"
fi

start_board() {  # start_board NAME
  rm -f /tmp/board.ready
  mocap-rig-sim --rig $rig --uhid --start-offset 80 --log /tmp/$1.board \
    --ready-file /tmp/board.ready > /tmp/$1.sim 2>&1 &
  sim_pid=$!
  wait_for /tmp/board.ready || fail "$1: the uhid board never came up"
  wait_for /dev/hidraw0 || fail "$1: no hidraw node for the uhid board"
}
stop_board() {  # stop_board NAME: once the board let go after its last report, or after ~20 s
  i=0
  while ! grep -E "^(out|timeout)" /tmp/$1.board | tail -n 1 | grep -q "^timeout" &&
    [ $i -lt 2000 ]; do usleep 10000; i=$((i + 1)); done
  kill $sim_pid
  wait $sim_pid 2>/dev/null
  wait_gone /dev/hidraw0
}
check() {  # check NAME CHECK-ARGS...
  run=$1
  shift
  device_check hid $run /tmp/$run.board --start-offset 80 "$@"
}

start_board hid-estop
mocap-rig-drive --rig $rig --log /tmp/hid-estop.drive --duration 3.0 --frequency 0.5 \
  --amplitude 0.5 --estop-at 2.8 || fail "hid-estop: mocap-rig-drive failed"
stop_board hid-estop
check hid-estop --expect-estop
# The checker must be able to fail: an invented out-of-limits report, a report nobody
# commanded, and a board that never let go (no timeout after the last report) are rejected.
tampered() {  # tampered DEVICE-LOG: the checker on the hid-estop drive log and DEVICE-LOG
  mocap-vm-usb-check --rig $rig --kind hid --drive-log /tmp/hid-estop.drive --device-log "$1" \
    --name hid-estop --expect-estop
}
cp /tmp/hid-estop.board /tmp/invented.board
echo "out 9.0 2500 1500 0 0 0 0 0 0" >> /tmp/invented.board
must_fail out-of-limits "outside" tampered /tmp/invented.board
awk '!done && $1 == "out" { $3 = 1234; done = 1 } { print }' /tmp/hid-estop.board \
  > /tmp/uncommanded.board
must_fail uncommanded "not a commanded setpoint" tampered /tmp/uncommanded.board
grep -v "^timeout" /tmp/hid-estop.board > /tmp/no-timeout.board
must_fail no-stop "did not time out" tampered /tmp/no-timeout.board

start_board hid-watchdog
mocap-rig-drive --rig $rig --log /tmp/hid-watchdog.drive --duration 3.5 --frequency 0.5 \
  --amplitude 0.5 --stop-poses-at 2.0 || fail "hid-watchdog: mocap-rig-drive failed"
stop_board hid-watchdog
check hid-watchdog --expect-watchdog

# Unplug (UHID_DESTROY) once tracking, replug once the drive saw the loss; the drive must
# re-open the new hidraw node, soft-start again from the reported positions and track.
start_board hid-replug
mocap-rig-drive --rig $rig --log /tmp/hid-replug.drive --duration 7.0 --frequency 0.5 \
  --amplitude 0.5 --estop-at 6.8 > /tmp/hid-replug.out 2>&1 &
drive_pid=$!
wait_line /tmp/hid-replug.drive "tracking" || fail "hid-replug: never tracking"
kill -USR1 $sim_pid
wait_line /tmp/hid-replug.drive "^lost" || fail "hid-replug: the drive did not see the unplug"
wait_gone /dev/hidraw0 || fail "hid-replug: hidraw0 stayed after the unplug"
kill -USR1 $sim_pid
wait_line /tmp/hid-replug.drive "^reconnected" || fail "hid-replug: no reconnect"
wait $drive_pid || fail "hid-replug: mocap-rig-drive failed"
sed "s/^/scenario: hid-replug: /" /tmp/hid-replug.out
stop_board hid-replug
check hid-replug --expect-reconnect --expect-estop

if [ "${mocap_bench:-0}" = 1 ]; then
  start_board hid-bench
  mocap-rig-drive --rig $rig --rate 1000 --duration 10 --frequency 0.5 --amplitude 0.5 \
    --log /tmp/hid-bench.drive | sed 's/^/scenario: bench: /'
  kill $sim_pid
  wait $sim_pid 2>/dev/null
  echo "scenario: bench: commanded $(grep -c ' motion' /tmp/hid-bench.drive) reports, board" \
    "decoded $(grep -c '^out' /tmp/hid-bench.board)"
fi

[ $failures -eq 0 ]
