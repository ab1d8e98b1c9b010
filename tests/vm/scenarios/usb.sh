#!/bin/sh
# Runs inside the VM (busybox sh): a Pololu Maestro played by a USB gadget. dummy_hcd joins a
# virtual UDC to a virtual host controller; a configfs gadget with the Maestro's VID/PID
# (config/rigs/maestro-usb.toml: Mini Maestro 12) carries one FunctionFS function, whose
# user-space side, mocap-vm-maestro-gadget, answers the Maestro's vendor control requests.
# mocap-rig-drive drives it through libusb and the kernel's usbfs, like a real Maestro. Three
# runs: ending in an e-stop, in a watchdog trip, and with an unplug (UDC unbound) + replug in
# the middle; mocap-vm-usb-check compares what the gadget received with what the envelope
# commanded. Also checks the error for a Maestro that is not there.
failures=0
fail() { echo "scenario: FAIL: $*"; failures=$((failures + 1)); }
rig=/mocap/rigs/maestro-usb.toml
g=/sys/kernel/config/usb_gadget/maestro

wait_for() {  # wait_for FILE: poll (never a fixed sleep) up to ~10 s
  i=0
  while [ ! -e "$1" ] && [ $i -lt 1000 ]; do usleep 10000; i=$((i + 1)); done
  [ -e "$1" ]
}
wait_line() {  # wait_line FILE PATTERN: poll up to ~20 s for a line matching PATTERN
  i=0
  while ! grep -q "$2" "$1" 2>/dev/null && [ $i -lt 2000 ]; do usleep 10000; i=$((i + 1)); done
  grep -q "$2" "$1" 2>/dev/null
}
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

out=$(mocap-rig-drive --rig $rig --duration 0.1 2>&1)
status=$?
if [ $status -ne 1 ] || ! echo "$out" | grep -q "Maestro 1ffb:008a (transport 'maestro'): not found"; then
  fail "no Maestro: expected exit 1 and \"not found\", got $status: $out"
else
  echo "scenario: no Maestro -> $out"
fi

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
stop_gadget() {
  echo "" > $g/UDC
  wait_host no
  kill $gadget_pid
  wait $gadget_pid 2>/dev/null
}
check() {  # check NAME CHECK-ARGS...
  name=$1
  shift
  mocap-vm-usb-check --rig $rig --kind maestro --drive-log /tmp/$name.drive \
    --device-log /tmp/$name.gadget --name "$name" --start-position 1450 "$@" || {
    fail "$name: device check"
    grep -v -E "^(tick|target)" /tmp/$name.drive /tmp/$name.gadget | sed "s/^/scenario: $name: /"
  }
}

start_gadget usb-estop
mocap-rig-drive --rig $rig --log /tmp/usb-estop.drive --duration 3.0 --frequency 0.5 \
  --amplitude 0.5 --estop-at 2.8 || fail "usb-estop: mocap-rig-drive failed"
stop_gadget
check usb-estop --expect-estop
# The checker must be able to fail: an invented out-of-limits target, one nobody commanded,
# and a run whose e-stop never reached the device (final target 0 removed) are rejected.
must_fail() {  # must_fail NAME DEVICE-LOG EXPECTED-TEXT
  out=$(mocap-vm-usb-check --rig $rig --kind maestro --drive-log /tmp/usb-estop.drive \
    --device-log "$2" --name "$1" --expect-estop)
  if [ $? -eq 0 ] || ! echo "$out" | grep -q "$3"; then
    fail "checker accepted a tampered log ($1): $out"
  else
    echo "scenario: checker rejects $1: $(echo "$out" | grep FAIL | head -n 1)"
  fi
}
cp /tmp/usb-estop.gadget /tmp/invented.gadget
echo "target 9.0 0 9999" >> /tmp/invented.gadget
must_fail out-of-limits /tmp/invented.gadget "outside"
awk '!done && $1 == "target" && $3 == 0 { $4 = 5555; done = 1 } { print }' \
  /tmp/usb-estop.gadget > /tmp/uncommanded.gadget
must_fail uncommanded /tmp/uncommanded.gadget "not a commanded setpoint"
grep -v -E "^target [^ ]+ [0-9]+ 0$" /tmp/usb-estop.gadget > /tmp/no-stop.gadget
must_fail no-stop /tmp/no-stop.gadget "not 0"

start_gadget usb-watchdog
mocap-rig-drive --rig $rig --log /tmp/usb-watchdog.drive --duration 3.5 --frequency 0.5 \
  --amplitude 0.5 --stop-poses-at 2.0 || fail "usb-watchdog: mocap-rig-drive failed"
stop_gadget
check usb-watchdog --expect-watchdog

# Unplug by unbinding the UDC once tracking, rebind once the drive saw the loss: the drive must
# find the Maestro again, soft-start from the positions it reports and track.
start_gadget usb-replug
mocap-rig-drive --rig $rig --log /tmp/usb-replug.drive --duration 7.0 --frequency 0.5 \
  --amplitude 0.5 --estop-at 6.8 > /tmp/usb-replug.out 2>&1 &
drive_pid=$!
wait_line /tmp/usb-replug.drive "tracking" || fail "usb-replug: never tracking"
echo "" > $g/UDC
wait_line /tmp/usb-replug.drive "^lost" || fail "usb-replug: the drive did not see the unplug"
wait_host no || fail "usb-replug: the Maestro stayed on the bus after the unbind"
echo "$udc" > $g/UDC
wait_line /tmp/usb-replug.drive "^reconnected" || fail "usb-replug: no reconnect"
wait $drive_pid || fail "usb-replug: mocap-rig-drive failed"
sed "s/^/scenario: usb-replug: /" /tmp/usb-replug.out
stop_gadget
check usb-replug --expect-reconnect --expect-estop

[ $failures -eq 0 ]
