#!/bin/sh
# Runs inside the VM (busybox sh): mocapd drives a Pololu Maestro played by the FunctionFS gadget
# (common.sh: dummy_hcd + configfs + mocap-vm-maestro-gadget; mocapd's usb backend opens it
# through libusb and usbfs by VID/PID) from its demo clip, controlled with mocapctl over a Unix
# socket. One run: arm, play, unplug the Maestro while tracking (UDC unbound: the rig must come
# back disarmed with a fault that says so, and refuse to arm while it is away), replug, re-arm
# (soft start from the read-back position), play, RIG_CONTROL e-stop (target 0 on every
# channel). mocap-vm-usb-check --command-log then replays mocapd's command log through a fresh
# envelope and compares what the gadget received with it and the rig file.
. /mocap/common.sh
rig=/mocap/rigs/daemon-maestro.toml
name=daemon-usb

maestro_gadget_setup
start_gadget $name

daemon_config $name $rig "command_log = \"/tmp/$name.log\""
start_mocapd $name
ctl rig status | grep -q "^rig.backend usb$" || fail "mocapd is not on the usb backend"

arm_and_play ""
usleep 1000000

echo "" > $g/UDC  # unplug
wait_host no || fail "the Maestro stayed on the bus after the unbind"
expect_unplugged Maestro

replug_gadget $name
wait_host yes || fail "the host never enumerated the Maestro again"
replug_and_estop
stop_gadget
sed "s/^/scenario: mocapd: /" /tmp/$name.mocapd | grep -v "listening\|clip \"" | tail -n 8
checker() {  # checker COMMAND-LOG GADGET-LOG
  mocap-vm-usb-check --rig $rig --kind maestro --command-log "$1" --device-log "$2" \
    --name $name --start-position 1450 --expect-reconnect --expect-estop
}
checker /tmp/$name.log /tmp/$name.gadget || {
  fail "device check"
  grep -v -E "^(tick|pose)" /tmp/$name.log | sed "s/^/scenario: command log: /"
  grep -v "^target" /tmp/$name.gadget | sed "s/^/scenario: gadget: /"
}
# The checker must be able to fail: an out-of-limits target, one nobody commanded, a stop that
# never reached the Maestro (its final targets 0 removed), a gadget that was never unplugged
# or got nothing after the replug, and a command log whose motion is not the envelope's answer to the logged clip are rejected.
tampered() {  # tampered GADGET-LOG [COMMAND-LOG]
  checker "${2:-/tmp/$name.log}" "$1"
}
cp /tmp/$name.gadget /tmp/invented.gadget
echo "target 99.0 0 9999" >> /tmp/invented.gadget
must_fail out-of-limits "outside" tampered /tmp/invented.gadget
awk '!done && $1 == "target" && $3 == 0 && $4 != 0 { $4 = 7999; done = 1 } { print }' \
  /tmp/$name.gadget > /tmp/uncommanded.gadget
must_fail uncommanded "not a commanded setpoint" tampered /tmp/uncommanded.gadget
grep -v -E "^target [^ ]+ [0-9]+ 0$" /tmp/$name.gadget > /tmp/no-stop.gadget
must_fail no-stop "not 0" tampered /tmp/no-stop.gadget
grep -v "^unbind" /tmp/$name.gadget > /tmp/no-unplug.gadget
must_fail no-unplug "never saw its function unbound" tampered /tmp/no-unplug.gadget
# A Maestro that got nothing after the replug: its targets after the last enable dropped.
last_enable=$(grep -n "^enable" /tmp/$name.gadget | tail -n 1 | cut -d: -f1)
awk -v from="$last_enable" 'NR < from || $1 != "target" { print }' /tmp/$name.gadget \
  > /tmp/no-resume.gadget
must_fail no-resume "after the replug" tampered /tmp/no-resume.gadget
awk '$1 == "tick" && $3 == "motion" && ++n == 60 { $5 = $5 + 25 } { print }' /tmp/$name.log \
  > /tmp/off-envelope.log
must_fail off-envelope "replay: tick" tampered /tmp/$name.gadget /tmp/off-envelope.log

[ $failures -eq 0 ]
