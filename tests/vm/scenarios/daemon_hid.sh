#!/bin/sh
# Runs inside the VM (busybox sh): mocapd drives a USB-HID servo board played by
# `mocap-rig-sim --uhid` (/dev/uhid: hid core, hid-generic and hidraw see a real device; mocapd
# opens it through hidapi by VID/PID) from its demo clip, controlled with mocapctl over a Unix
# socket. One run: arm, play, unplug the board while tracking (the rig must come back disarmed
# with a fault that says so, and refuse to arm while the board is away), replug, re-arm (soft
# start from the read-back position), play, RIG_CONTROL e-stop. mocap-vm-daemon-hid-check then
# compares what the board decoded with mocapd's command log and the rig file.
. /mocap/common.sh
rig=/mocap/rigs/daemon-hid.toml
name=daemon-hid

wait_for /dev/uhid || fail "no /dev/uhid (uhid module)"
mocap-rig-sim --rig $rig --uhid --start-offset 80 --log /tmp/$name.board \
  --ready-file /tmp/board.ready > /tmp/$name.sim 2>&1 &
sim_pid=$!
wait_for /tmp/board.ready || fail "the uhid board never came up"
wait_for /dev/hidraw0 || fail "no hidraw node for the uhid board"

daemon_config $name $rig "command_log = \"/tmp/$name.log\""
start_mocapd $name
ctl rig status | grep -q "^rig.backend hid$" || fail "mocapd is not on the hid backend"

arm_and_play ""
usleep 1000000

kill -USR1 $sim_pid  # unplug
expect_unplugged board

kill -USR1 $sim_pid  # replug
replug_and_estop
# The board goes limp once no report came for its timeout; wait for that, then stop it.
i=0
while ! grep -E "^(out|timeout)" /tmp/$name.board | tail -n 1 | grep -q "^timeout" &&
  [ $i -lt 1000 ]; do usleep 10000; i=$((i + 1)); done
kill $sim_pid
wait $sim_pid 2>/dev/null
sed "s/^/scenario: mocapd: /" /tmp/$name.mocapd | grep -v "listening\|clip \"" | tail -n 8
mocap-vm-daemon-hid-check --rig $rig --command-log /tmp/$name.log --board-log /tmp/$name.board \
  --name $name --expect-replug || {
  fail "board check"
  grep -v -E "^(tick|pose)" /tmp/$name.log | sed "s/^/scenario: command log: /"
  grep -v "^out" /tmp/$name.board | sed "s/^/scenario: board: /"
}
# The checker must be able to fail: an out-of-limits report nobody commanded, and a board
# that never let go (no timeout after its last report) are rejected.
tampered() {  # tampered BOARD-LOG: the checker on the real command log and BOARD-LOG
  mocap-vm-daemon-hid-check --rig $rig --command-log /tmp/$name.log --board-log "$1" \
    --name "$name" --expect-replug
}
cp /tmp/$name.board /tmp/invented.board
echo "out 99.0 2500 1500 0 1300 0 0 0 0" >> /tmp/invented.board
must_fail out-of-limits "outside" tampered /tmp/invented.board
grep -v "^timeout" /tmp/$name.board > /tmp/no-timeout.board
must_fail no-stop "did not time out" tampered /tmp/no-timeout.board
grep -v "^unplugged" /tmp/$name.board > /tmp/no-unplug.board
must_fail no-unplug "no unplug" tampered /tmp/no-unplug.board

[ $failures -eq 0 ]
