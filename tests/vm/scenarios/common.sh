# Sourced by the scenarios (busybox sh, /mocap/common.sh in the VM): failure counting, polling
# (never a fixed sleep), mocapd start-up and mocapctl helpers, and the tampered-log check.
failures=0
fail() { echo "scenario: FAIL: $*"; failures=$((failures + 1)); }

wait_for() {  # wait_for FILE [TENTHS]: poll up to ~10 s (or TENTHS/10 s) for FILE
  i=0 limit=$(( ${2:-100} * 10 ))
  while [ ! -e "$1" ] && [ $i -lt $limit ]; do usleep 10000; i=$((i + 1)); done
  [ -e "$1" ]
}
wait_gone() {  # wait_gone FILE: poll up to ~10 s for FILE to go
  i=0
  while [ -e "$1" ] && [ $i -lt 1000 ]; do usleep 10000; i=$((i + 1)); done
  [ ! -e "$1" ]
}
wait_line() {  # wait_line FILE PATTERN: poll up to ~20 s for a line matching PATTERN
  i=0
  while ! grep -q "$2" "$1" 2>/dev/null && [ $i -lt 2000 ]; do usleep 10000; i=$((i + 1)); done
  grep -q "$2" "$1" 2>/dev/null
}

vcan_up() {  # vcan0 created and up
  ip link add dev vcan0 type vcan || fail "cannot create vcan0"
  ip link set up vcan0 || fail "cannot bring vcan0 up"
  i=0
  while ! ip link show vcan0 | grep -q "UP"; do usleep 10000; i=$((i + 1)); [ $i -gt 500 ] && break; done
}
start_bus() {  # start_bus NAME RIG: mocap-rig-sim answering as RIG's devices, candump recording
  rm -f /tmp/sim.ready
  mocap-rig-sim --rig "$2" --interface vcan0 --ready-file /tmp/sim.ready > /tmp/$1.sim 2>&1 &
  sim_pid=$!
  candump -L vcan0 > /tmp/$1.candump 2>/tmp/$1.candump.err &
  dump_pid=$!
  wait_for /tmp/sim.ready || fail "$1: rig-sim never became ready"
  usleep 100000  # candump has no ready signal; give it a moment to bind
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
expect_state() {  # expect_state WANT COMMAND...: `mocapctl rig COMMAND...` answers state WANT
  want=$1
  shift
  out=$(ctl rig "$@" 2>&1)
  echo "$out" | grep -q ": $want\$" || fail "${name:+$name: }rig $*: expected $want, got: $out"
}

daemon_config() {  # daemon_config NAME RIG [LINE]...: /tmp/NAME.toml, [rig] from RIG + LINEs
  config=/tmp/$1.toml rig_file=$2
  shift 2
  {
    echo '[server]'
    echo 'auth_token = "vm-token"'
    echo '[rig]'
    echo "file = \"$rig_file\""
    # Each `ctl rig ...` is its own mocapctl process and session, so the arming session ends
    # at once; the client deadman (tested on the host by DaemonRigDeadman) would stop the rig.
    echo 'on_client_lost = "continue"'
    for line in "$@"; do echo "$line"; done
  } > "$config"
}
start_mocapd() {  # start_mocapd NAME: mocapd with /tmp/NAME.toml on /tmp/mocapd.sock
  rm -f /tmp/mocapd.ports /tmp/mocapd.sock
  mocapd --config /tmp/$1.toml --listen unix:/tmp/mocapd.sock --port-file /tmp/mocapd.ports \
    --log-level info > /tmp/$1.mocapd 2>&1 &
  mocapd_pid=$!
  # Under TCG building the demo clip (fit + loop) alone takes several seconds; a mocapd that
  # exits (e.g. a rig file the demo clip cannot drive) ends the wait at once.
  i=0
  while [ ! -e /tmp/mocapd.ports ] && [ $i -lt 6000 ] && kill -0 $mocapd_pid 2>/dev/null; do
    usleep 10000
    i=$((i + 1))
  done
  [ -e /tmp/mocapd.ports ] || {
    fail "$1: mocapd never bound"
    sed "s/^/scenario: $1: mocapd: /" /tmp/$1.mocapd | tail -n 3
    return 1
  }
}

arm_and_play() {  # arm_and_play WHEN: RIG_CONTROL arm + play, then tracking
  expect_state armed arm --token vm-token
  expect_state running play --token vm-token
  wait_for_stat rig.envelope_state tracking || fail "never tracking $1"
}
expect_unplugged() {  # expect_unplugged DEVICE: disarmed with a fault that says so, no arming
  wait_for_stat rig.connected 0 || fail "mocapd did not see the unplug"
  wait_for_stat rig.state disarmed || fail "not disarmed after the unplug"
  ctl rig status | grep "^rig.last_fault .*disarmed: arm again" > /dev/null ||
    fail "the fault does not say the rig was disarmed: $(ctl rig status | grep last_fault)"
  ctl rig status | grep -E "^rig\.(state|connected|device_losses|last_fault)" |
    sed "s/^/scenario: unplugged: /"
  out=$(ctl rig arm --token vm-token 2>&1) && fail "arm accepted while the $1 is unplugged: $out"
  echo "$out" | grep -q "unplugged" || fail "arm refusal does not say why: $out"
}
expect_replugged() {  # expect_replugged: reconnected and still disarmed until armed again
  wait_for_stat rig.connected 1 || fail "mocapd did not reconnect"
  ctl rig status | grep -q "^rig.state disarmed$" || fail "the rig did not stay disarmed"
}

replug_and_estop() {  # after the device came back: re-arm, play a second, e-stop, stop mocapd
  expect_replugged
  arm_and_play "after the re-arm"
  usleep 1000000
  ctl rig status | grep -E "^rig\.(state|reconnects|ticks|missed|actuator\.hip\.)" |
    sed "s/^/scenario: replugged: /"
  expect_state estopped estop
  usleep 300000
  kill $mocapd_pid
  wait $mocapd_pid 2>/dev/null
}

device_check() {  # device_check KIND NAME DEVICE-LOG CHECK-ARGS...: usb-check on /tmp/NAME.drive
  kind=$1 name=$2 device_log=$3
  shift 3
  mocap-vm-usb-check --rig $rig --kind $kind --drive-log /tmp/$name.drive \
    --device-log "$device_log" --name "$name" "$@" || {
    fail "$name: device check"
    grep -v -E "^(tick|out|target)" /tmp/$name.drive "$device_log" | sed "s/^/scenario: $name: /"
  }
}

must_fail() {  # must_fail WHAT EXPECTED-TEXT CHECKER...: the checker rejects a tampered log
  what=$1 text=$2
  shift 2
  out=$("$@")
  if [ $? -eq 0 ] || ! echo "$out" | grep -q "$text"; then
    fail "checker accepted a tampered log ($what): $out"
  else
    echo "scenario: checker rejects $what: $(echo "$out" | grep FAIL | head -n 1)"
  fi
}

# A Pololu Mini Maestro 12 (config/rigs/maestro-usb.toml) as a USB gadget: dummy_hcd joins a
# virtual UDC to a virtual host controller; a configfs gadget with the Maestro's VID/PID carries
# one FunctionFS function whose user-space side, mocap-vm-maestro-gadget, answers the Maestro's
# vendor control requests. Unbinding the UDC is an unplug.
g=/sys/kernel/config/usb_gadget/maestro
maestro_present() { grep -qs "^1ffb$" /sys/bus/usb/devices/*/idVendor; }
wait_host() {  # wait_host yes|no: the host side sees the Maestro (or no longer does)
  i=0
  while [ $i -lt 1000 ]; do
    if maestro_present; then [ "$1" = yes ] && return 0; else [ "$1" = no ] && return 0; fi
    usleep 10000
    i=$((i + 1))
  done
  return 1
}

maestro_gadget_setup() {  # the gadget and its FunctionFS mount; sets udc
  mount -t configfs none /sys/kernel/config 2>/dev/null
  mkdir -p $g/strings/0x409 $g/configs/c.1/strings/0x409 $g/functions/ffs.maestro ||
    fail "cannot create the configfs gadget"
  echo 0x1ffb > $g/idVendor
  echo 0x008a > $g/idProduct
  echo "Pololu Corporation" > $g/strings/0x409/manufacturer
  echo "Mini Maestro 12-Channel USB Servo Controller" > $g/strings/0x409/product
  echo "00012345" > $g/strings/0x409/serialnumber
  echo "Maestro" > $g/configs/c.1/strings/0x409/configuration
  ln -s $g/functions/ffs.maestro $g/configs/c.1/
  mkdir -p /dev/ffs-maestro
  mount -t functionfs maestro /dev/ffs-maestro || fail "cannot mount functionfs"
  udc=$(ls /sys/class/udc | head -n 1)
  [ -n "$udc" ] || fail "no UDC (dummy_hcd)"
}
start_gadget() {  # start_gadget NAME: gadget program up, function bound, host enumerated
  rm -f /tmp/gadget.ready
  mocap-vm-maestro-gadget --ffs /dev/ffs-maestro --product-id 138 --start-us 1450 \
    --log /tmp/$1.gadget --ready-file /tmp/gadget.ready > /tmp/$1.gadget.out 2>&1 &
  gadget_pid=$!
  wait_for /tmp/gadget.ready || fail "$1: the gadget never accepted its descriptors"
  echo "$udc" > $g/UDC || fail "$1: cannot bind the gadget to $udc"
  wait_host yes || fail "$1: the host never enumerated the Maestro"
  wait_line /tmp/$1.gadget "^enable" || fail "$1: the host never configured the Maestro"
}
replug_gadget() {  # replug_gadget NAME: bind the UDC again; the gadget program must still be up
  kill -0 $gadget_pid 2>/dev/null ||
    fail "$1: the gadget program exited during the unplug: $(cat /tmp/$1.gadget.out)"
  echo "$udc" > $g/UDC || fail "$1: cannot bind the gadget to $udc again"
}
stop_gadget() {
  echo "" > $g/UDC
  wait_host no
  kill $gadget_pid
  wait $gadget_pid 2>/dev/null
}
