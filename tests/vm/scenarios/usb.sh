#!/bin/sh
# Runs inside the VM (busybox sh): a Pololu Maestro played by a USB gadget. dummy_hcd joins a
# virtual UDC to a virtual host controller; a configfs gadget with the Maestro's VID/PID
# (config/rigs/maestro-usb.toml: Mini Maestro 12) carries one FunctionFS function, whose
# user-space side, mocap-vm-maestro-gadget, answers the Maestro's vendor control requests.
# mocap-rig-drive drives it through libusb and the kernel's usbfs, like a real Maestro. Three
# runs: ending in an e-stop, in a watchdog trip, and with an unplug (UDC unbound) + replug in
# the middle; mocap-vm-usb-check compares what the gadget received with what the envelope
# commanded. Also checks the error for a Maestro that is not there.
. /mocap/common.sh
rig=/mocap/rigs/maestro-usb.toml

out=$(mocap-rig-drive --rig $rig --duration 0.1 2>&1)
status=$?
if [ $status -ne 1 ] || ! echo "$out" | grep -q "Maestro 1ffb:008a (transport 'maestro'): not found"; then
  fail "no Maestro: expected exit 1 and \"not found\", got $status: $out"
else
  echo "scenario: no Maestro -> $out"
fi

maestro_gadget_setup

check() {  # check NAME CHECK-ARGS...
  run=$1
  shift
  device_check maestro $run /tmp/$run.gadget --start-position 1450 "$@"
}

start_gadget usb-estop
mocap-rig-drive --rig $rig --log /tmp/usb-estop.drive --duration 3.0 --frequency 0.5 \
  --amplitude 0.5 --estop-at 2.8 || fail "usb-estop: mocap-rig-drive failed"
stop_gadget
check usb-estop --expect-estop
# The checker must be able to fail: an invented out-of-limits target, one nobody commanded,
# and a run whose e-stop never reached the device (final target 0 removed) are rejected.
tampered() {  # tampered DEVICE-LOG: the checker on the usb-estop drive log and DEVICE-LOG
  mocap-vm-usb-check --rig $rig --kind maestro --drive-log /tmp/usb-estop.drive \
    --device-log "$1" --name usb-estop --expect-estop
}
cp /tmp/usb-estop.gadget /tmp/invented.gadget
echo "target 9.0 0 9999" >> /tmp/invented.gadget
must_fail out-of-limits "outside" tampered /tmp/invented.gadget
awk '!done && $1 == "target" && $3 == 0 { $4 = 5555; done = 1 } { print }' \
  /tmp/usb-estop.gadget > /tmp/uncommanded.gadget
must_fail uncommanded "not a commanded setpoint" tampered /tmp/uncommanded.gadget
grep -v -E "^target [^ ]+ [0-9]+ 0$" /tmp/usb-estop.gadget > /tmp/no-stop.gadget
must_fail no-stop "not 0" tampered /tmp/no-stop.gadget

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
replug_gadget usb-replug
wait_line /tmp/usb-replug.drive "^reconnected" || fail "usb-replug: no reconnect"
wait $drive_pid || fail "usb-replug: mocap-rig-drive failed"
sed "s/^/scenario: usb-replug: /" /tmp/usb-replug.out
stop_gadget
check usb-replug --expect-reconnect --expect-estop

[ $failures -eq 0 ]
