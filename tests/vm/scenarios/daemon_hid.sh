#!/bin/sh
# Runs inside the VM (busybox sh): mocapd drives a USB-HID servo board played by
# `mocap-rig-sim --uhid` (/dev/uhid: hid core, hid-generic and hidraw see a real device; mocapd
# opens it through hidapi by VID/PID) from its demo clip, controlled with mocapctl over a Unix
# socket. One run: arm, play, unplug the board while tracking (the rig must come back disarmed
# with a fault that says so, and refuse to arm while the board is away), replug, re-arm (soft
# start from the read-back position), play, RIG_CONTROL e-stop. mocap-vm-daemon-hid-check then
# compares what the board decoded with mocapd's command log and the rig file.
failures=0
fail() { echo "scenario: FAIL: $*"; failures=$((failures + 1)); }
rig=/mocap/rigs/daemon-hid.toml
name=daemon-hid

wait_for() {  # wait_for FILE: poll (never a fixed sleep) up to ~10 s
  i=0
  while [ ! -e "$1" ] && [ $i -lt 1000 ]; do usleep 10000; i=$((i + 1)); done
  [ -e "$1" ]
}
ctl() { mocapctl --server unix:/tmp/mocapd.sock "$@"; }
wait_for_stat() {  # wait_for_stat KEY VALUE: poll mocapctl rig status up to ~10 s
  i=0
  while [ $i -lt 200 ]; do
    ctl rig status | grep -q "^$1 $2\$" && return 0
    usleep 50000
    i=$((i + 1))
  done
  return 1
}
expect_state() {  # expect_state WANT COMMAND...
  want=$1
  shift
  out=$(ctl rig "$@" 2>&1)
  echo "$out" | grep -q ": $want\$" || fail "rig $*: expected $want, got: $out"
}

wait_for /dev/uhid || fail "no /dev/uhid (uhid module)"
mocap-rig-sim --rig $rig --uhid --start-offset 80 --log /tmp/$name.board \
  --ready-file /tmp/board.ready > /tmp/$name.sim 2>&1 &
sim_pid=$!
wait_for /tmp/board.ready || fail "the uhid board never came up"
wait_for /dev/hidraw0 || fail "no hidraw node for the uhid board"

{
  echo '[server]'
  echo 'auth_token = "vm-token"'
  echo '[rig]'
  echo "file = \"$rig\""
  echo "command_log = \"/tmp/$name.log\""
} > /tmp/$name.toml
mocapd --config /tmp/$name.toml --listen unix:/tmp/mocapd.sock --port-file /tmp/mocapd.ports \
  --log-level info > /tmp/$name.mocapd 2>&1 &
mocapd_pid=$!
# Under TCG building the demo clip takes several seconds; a mocapd that exits ends the wait.
i=0
while [ ! -e /tmp/mocapd.ports ] && [ $i -lt 6000 ] && kill -0 $mocapd_pid 2>/dev/null; do
  usleep 10000
  i=$((i + 1))
done
[ -e /tmp/mocapd.ports ] || fail "mocapd never bound: $(tail -n 3 /tmp/$name.mocapd)"
ctl rig status | grep -q "^rig.backend hid$" || fail "mocapd is not on the hid backend"

expect_state armed arm --token vm-token
expect_state running play --token vm-token
wait_for_stat rig.envelope_state tracking || fail "never tracking"
usleep 1000000

kill -USR1 $sim_pid  # unplug
wait_for_stat rig.connected 0 || fail "mocapd did not see the unplug"
wait_for_stat rig.state disarmed || fail "not disarmed after the unplug"
ctl rig status | grep "^rig.last_fault .*disarmed: arm again" > /dev/null ||
  fail "the fault does not say the rig was disarmed: $(ctl rig status | grep last_fault)"
ctl rig status | grep -E "^rig\.(state|connected|device_losses|last_fault)" |
  sed "s/^/scenario: unplugged: /"
out=$(ctl rig arm --token vm-token 2>&1) && fail "arm accepted while the board is unplugged: $out"
echo "$out" | grep -q "unplugged" || fail "arm refusal does not say why: $out"

kill -USR1 $sim_pid  # replug
wait_for_stat rig.connected 1 || fail "mocapd did not reconnect"
ctl rig status | grep -q "^rig.state disarmed$" || fail "the rig did not stay disarmed"
expect_state armed arm --token vm-token
expect_state running play --token vm-token
wait_for_stat rig.envelope_state tracking || fail "never tracking after the re-arm"
usleep 1000000
ctl rig status | grep -E "^rig\.(state|reconnects|ticks|missed|actuator\.hip\.)" |
  sed "s/^/scenario: replugged: /"
expect_state estopped estop
usleep 300000

kill $mocapd_pid
wait $mocapd_pid 2>/dev/null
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
must_fail() {  # must_fail NAME BOARD-LOG EXPECTED-TEXT
  out=$(mocap-vm-daemon-hid-check --rig $rig --command-log /tmp/$name.log --board-log "$2" \
    --name "$1" --expect-replug)
  if [ $? -eq 0 ] || ! echo "$out" | grep -q "$3"; then
    fail "checker accepted a tampered log ($1): $out"
  else
    echo "scenario: checker rejects $1: $(echo "$out" | grep FAIL | head -n 1)"
  fi
}
cp /tmp/$name.board /tmp/invented.board
echo "out 99.0 2500 1500 0 1300 0 0 0 0" >> /tmp/invented.board
must_fail out-of-limits /tmp/invented.board "outside"
grep -v "^timeout" /tmp/$name.board > /tmp/no-timeout.board
must_fail no-stop /tmp/no-timeout.board "did not time out"
grep -v "^unplugged" /tmp/$name.board > /tmp/no-unplug.board
must_fail no-unplug /tmp/no-unplug.board "no unplug"

[ $failures -eq 0 ]
