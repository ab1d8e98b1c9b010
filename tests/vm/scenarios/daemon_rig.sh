#!/bin/sh
# Runs inside the VM (busybox sh): mocapd drives rigs on vcan0 from its demo clip while
# mocap-rig-sim answers as the devices and candump records the bus; mocapctl sends RIG_CONTROL
# over a Unix socket. Cases: ODrive ended by a RIG_CONTROL e-stop, ODrive ended by the watchdog
# (a non-looping playback runs out of poses), MIT ended by SIGUSR1, CiA 402 ended by a
# RIG_CONTROL e-stop. mocap-vm-candump-check replays each mocapd command log through a fresh
# envelope and checks the bus against it. mocap_bench=1 adds 12 ODrive axes at 1 kHz for 10 s.
failures=0
fail() { echo "scenario: FAIL: $*"; failures=$((failures + 1)); }

wait_for() {  # wait_for FILE [TENTHS]: poll (never a fixed sleep) up to ~10 s (or TENTHS/10 s)
  i=0 limit=$(( ${2:-100} * 10 ))
  while [ ! -e "$1" ] && [ $i -lt $limit ]; do usleep 10000; i=$((i + 1)); done
  [ -e "$1" ]
}
wait_for_stat() {  # wait_for_stat KEY VALUE: poll mocapctl rig status up to ~10 s
  i=0
  while [ $i -lt 200 ]; do
    mocapctl --server unix:/tmp/mocapd.sock rig status | grep -q "^$1 $2\$" && return 0
    usleep 50000
    i=$((i + 1))
  done
  return 1
}
ctl() { mocapctl --server unix:/tmp/mocapd.sock "$@"; }

ip link add dev vcan0 type vcan || fail "cannot create vcan0"
ip link set up vcan0 || fail "cannot bring vcan0 up"
i=0
while ! ip link show vcan0 | grep -q "UP"; do usleep 10000; i=$((i + 1)); [ $i -gt 500 ] && break; done

start_case() {  # start_case NAME RIG RIG-KEY-LINES [nolog]: sim, candump, mocapd with [rig]
  name=$1 rig=/mocap/rigs/$2
  rm -f /tmp/sim.ready /tmp/mocapd.ports /tmp/mocapd.sock
  {
    echo '[server]'
    echo 'auth_token = "vm-token"'
    echo '[rig]'
    echo "file = \"$rig\""
    echo 'interface = "vcan0"'
    [ "$4" = nolog ] || echo "command_log = \"/tmp/$name.log\""
    echo "$3"
  } > /tmp/$name.toml
  mocap-rig-sim --rig "$rig" --interface vcan0 --ready-file /tmp/sim.ready > /tmp/$name.sim 2>&1 &
  sim_pid=$!
  candump -L vcan0 > /tmp/$name.candump 2>/tmp/$name.candump.err &
  dump_pid=$!
  wait_for /tmp/sim.ready || fail "$name: rig-sim never became ready"
  usleep 100000  # candump has no ready signal; give it a moment to bind
  mocapd --config /tmp/$name.toml --listen unix:/tmp/mocapd.sock --port-file /tmp/mocapd.ports \
    --log-level info > /tmp/$name.mocapd 2>&1 &
  mocapd_pid=$!
  # Under TCG building the demo clip (fit + loop) alone takes several seconds; a mocapd that
  # exits (e.g. a rig file the demo clip cannot drive) ends the wait at once.
  i=0
  while [ ! -e /tmp/mocapd.ports ] && [ $i -lt 6000 ] && kill -0 $mocapd_pid 2>/dev/null; do
    usleep 10000
    i=$((i + 1))
  done
  [ -e /tmp/mocapd.ports ] || {
    fail "$name: mocapd never bound"
    sed "s/^/scenario: $name: mocapd: /" /tmp/$name.mocapd | tail -n 3
  }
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

expect_state() {  # expect_state NAME WANT COMMAND...
  name_=$1 want=$2
  shift 2
  out=$(ctl rig "$@" 2>&1)
  echo "$out" | grep -q ": $want\$" || fail "$name_: rig $*: expected $want, got: $out"
}

# ODrive leg, 200 Hz: token required, arm, play, RIG_CONTROL e-stop (no token needed).
start_case odrive-estop odrive-can.toml ""
out=$(ctl rig arm --token wrong 2>&1) && fail "odrive-estop: arm with a wrong token: $out"
echo "$out" | grep -q "token" || fail "odrive-estop: wrong token not named: $out"
expect_state odrive-estop armed arm --token vm-token
expect_state odrive-estop running play --token vm-token
wait_for_stat rig.envelope_state tracking || fail "odrive-estop: never tracking"
usleep 1500000
ctl rig status | grep -E "^rig\.(state|ticks|missed|period_jitter_p99|actuator\.left_hip\.)" |
  sed "s/^/scenario: odrive-estop: /"
expect_state odrive-estop estopped estop
usleep 300000
finish_case odrive-estop

# ODrive leg: a non-looping playback from 1 s runs out; the watchdog stops and disables.
start_case odrive-watchdog odrive-can.toml "loop = false
start_time = 1.0"
expect_state odrive-watchdog armed arm --token vm-token
expect_state odrive-watchdog running play --token vm-token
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
expect_state cia402-estop armed arm --token vm-token
expect_state cia402-estop running play --token vm-token
wait_for_stat rig.envelope_state tracking || fail "cia402-estop: never tracking"
usleep 1500000
expect_state cia402-estop estopped estop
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
