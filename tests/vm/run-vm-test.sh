#!/usr/bin/env bash
# Boots Debian 12's kernel under QEMU with a busybox initramfs holding the mocapd test
# programs, runs a scenario script inside and passes only if the console shows
# "MOCAP-VM-RESULT: PASS". QEMU exits 0 whatever happened inside, so the marker is the verdict.
#
#   run-vm-test.sh --scenario FILE --bin-dir DIR --rig-dir DIR [--extra-rig-dir DIR]
#                  --cache-dir DIR --work-dir DIR --modules "can can-raw vcan" [--timeout S]
#                  [--env KEY=VALUE]... [--program NAME]...
# Exit: 0 PASS, 1 FAIL, 77 skipped (no QEMU/kernel to be had).
set -euo pipefail

scenario="" bin_dir="" rig_dir="" extra_rig_dir="" cache_dir="" work_dir="" modules="" timeout_s=170
extra_env=()
programs=(mocap-rig-sim mocap-rig-drive mocap-vm-candump-check)
while [ $# -gt 0 ]; do
  case "$1" in
    --scenario) scenario=$2; shift 2 ;;
    --bin-dir) bin_dir=$2; shift 2 ;;
    --rig-dir) rig_dir=$2; shift 2 ;;
    --extra-rig-dir) extra_rig_dir=$2; shift 2 ;;
    --cache-dir) cache_dir=$2; shift 2 ;;
    --work-dir) work_dir=$2; shift 2 ;;
    --modules) modules=$2; shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --env) extra_env+=("$2"); shift 2 ;;
    --program) programs+=("$2"); shift 2 ;;  # another program from --bin-dir
    *) echo "run-vm-test: unknown argument $1" >&2; exit 2 ;;
  esac
done
# MOCAP_VM_BENCH=1 in the host environment adds the 1 kHz measurement (scenario-defined).
[ "${MOCAP_VM_BENCH:-0}" = 1 ] && extra_env+=("mocap_bench=1")
for required in scenario bin_dir rig_dir cache_dir work_dir; do
  [ -n "${!required}" ] || { echo "run-vm-test: --${required//_/-} is required" >&2; exit 2; }
done
log() { echo "run-vm-test: $*" >&2; }
skip() { log "SKIP: $*"; exit 77; }

# --- host packages (idempotent; root installs, anyone else must have them) -----------------
need_packages=()
for pkg in qemu-system-x86 busybox-static can-utils iproute2 kmod cpio; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" ||
    need_packages+=("$pkg")
done
if [ ${#need_packages[@]} -gt 0 ]; then
  [ "$(id -u)" -eq 0 ] || skip "missing ${need_packages[*]} and not root to install them"
  log "installing ${need_packages[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${need_packages[@]}" >&2
fi

# --- kernel: Debian's linux-image package, downloaded once, unpacked, never installed -------
mkdir -p "$cache_dir"
# Several VM tests may start at once (ctest -j): one downloads and unpacks, the others wait.
exec 9>"$cache_dir/.lock"
flock 9
deb=$(ls -1 "$cache_dir"/linux-image-6.1.0-*-amd64_*.deb 2>/dev/null | sort -V | tail -n1 || true)
if [ -z "$deb" ]; then
  pick_kernel() {
    apt-cache search --names-only '^linux-image-6\.1\.0-[0-9]+-amd64$' | awk '{print $1}' |
      sort -V | tail -n1
  }
  package=$(pick_kernel)
  if [ -z "$package" ] && [ "$(id -u)" -eq 0 ]; then apt-get update -qq; package=$(pick_kernel); fi
  [ -n "$package" ] || skip "no linux-image-6.1.0-*-amd64 package known to apt"
  log "downloading $package into $cache_dir"
  # _apt cannot write into a root-owned build tree; download into a temp dir it can write.
  download_dir=$(mktemp -d)
  chmod 0777 "$download_dir"
  (cd "$download_dir" && apt-get download "$package" >&2) || skip "apt-get download $package failed"
  mv "$download_dir"/*.deb "$cache_dir"/
  rmdir "$download_dir"
  deb=$(ls -1 "$cache_dir"/linux-image-6.1.0-*-amd64_*.deb | sort -V | tail -n1)
fi
kernel_tree="$cache_dir/$(basename "$deb" .deb)"
if [ ! -f "$kernel_tree/.unpacked" ] || ! ls "$kernel_tree"/boot/vmlinuz-* > /dev/null 2>&1; then
  rm -rf "$kernel_tree"
  dpkg -x "$deb" "$kernel_tree"
  # The package ships no modules.dep (its postinst makes it): build one for the tree.
  depmod -b "$kernel_tree" "$(ls -1 "$kernel_tree/lib/modules" | head -n1)"
  touch "$kernel_tree/.unpacked"
fi
flock -u 9
kver=$(ls -1 "$kernel_tree/lib/modules" | head -n1)
vmlinuz="$kernel_tree/boot/vmlinuz-$kver"
[ -f "$vmlinuz" ] || { log "FAIL: no $vmlinuz in $deb"; exit 1; }

# --- initramfs -----------------------------------------------------------------------------
root="$work_dir/root"
rm -rf "$root"
mkdir -p "$root"/{bin,sbin,etc,proc,sys,dev,tmp,run,mocap/rigs,mocap/bin,lib/modules/"$kver"}
cp /bin/busybox "$root/bin/busybox"

# Modules and their dependencies, in load order (modules.dep lists deps after the module).
moddir="$kernel_tree/lib/modules/$kver"
load_order=()
add_module() {
  local name=$1 line path dep
  line=$(grep -E "/${name//-/[-_]}\.ko(\.xz)?:" "$moddir/modules.dep" | head -n1) ||
    { log "FAIL: module $name not in $kver"; exit 1; }
  path=${line%%:*}
  for dep in ${line#*:}; do add_module "$(basename "${dep%.xz}" .ko)"; done
  for done_path in "${load_order[@]:-}"; do [ "$done_path" = "$path" ] && return 0; done
  load_order+=("$path")
}
for module in $modules; do add_module "$module"; done
: > "$root/etc/modules.order"
for path in "${load_order[@]}"; do
  mkdir -p "$root/lib/modules/$kver/$(dirname "$path")"
  case "$path" in
    *.xz) xz -dc "$moddir/$path" > "$root/lib/modules/$kver/${path%.xz}"; path=${path%.xz} ;;
    *) cp "$moddir/$path" "$root/lib/modules/$kver/$path" ;;
  esac
  echo "/lib/modules/$kver/$path" >> "$root/etc/modules.order"
done
cp "$moddir"/modules.{order,builtin} "$root/lib/modules/$kver/" 2>/dev/null || true
depmod -b "$root" "$kver"

# Programs with the shared libraries ldd names (same paths inside).
copy_with_libs() {
  local program=$1 target=$2 lib
  cp "$program" "$root/$target"
  # Debug info is most of a RelWithDebInfo binary and useless in the guest.
  strip --strip-debug "$root/$target" 2>/dev/null || true
  for lib in $(ldd "$program" | awk '/=> \//{print $3} /^\s*\/lib/{print $1}'); do
    mkdir -p "$root$(dirname "$lib")"
    [ -e "$root$lib" ] || cp -L "$lib" "$root$lib"
  done
}
for program in "${programs[@]}"; do
  [ -x "$bin_dir/$program" ] || { log "FAIL: $bin_dir/$program not built"; exit 1; }
  copy_with_libs "$bin_dir/$program" "mocap/bin/$program"
done
copy_with_libs "$(command -v candump)" mocap/bin/candump
# busybox's ip cannot create vcan links; Debian's iproute2 can.
copy_with_libs /usr/sbin/ip mocap/bin/ip
# ld.so must sit where the binaries' interpreter path says.
if [ -e /lib64/ld-linux-x86-64.so.2 ]; then
  mkdir -p "$root/lib64"
  cp -L /lib64/ld-linux-x86-64.so.2 "$root/lib64/"
fi
cp "$rig_dir"/*.toml "$root/mocap/rigs/"
[ -n "$extra_rig_dir" ] && cp "$extra_rig_dir"/*.toml "$root/mocap/rigs/"
cp "$scenario" "$root/mocap/scenario.sh"
# Helpers the scenarios source (scenarios/common.sh).
common="$(dirname "$scenario")/common.sh"
[ -f "$common" ] && cp "$common" "$root/mocap/common.sh"

cat > "$root/init" <<'INIT'
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/mocap/bin:/bin:/sbin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev
mount -t tmpfs tmpfs /tmp
while read -r module; do
  insmod "$module" || echo "init: insmod $module failed"
done < /etc/modules.order
echo "MOCAP-VM: kernel $(uname -r), scenario starting"
if sh /mocap/scenario.sh; then
  echo "MOCAP-VM-RESULT: PASS"
else
  echo "MOCAP-VM-RESULT: FAIL"
fi
sync
poweroff -f
INIT
chmod +x "$root/init" "$root/mocap/scenario.sh"
initrd="$work_dir/initrd.gz"
(cd "$root" && find . | cpio -o -H newc --quiet | gzip -1) > "$initrd"
log "initramfs $(du -h "$initrd" | cut -f1), kernel $kver"

# --- boot ------------------------------------------------------------------------------------
console="$work_dir/console.log"
# KVM only where the CPU offers hardware virtualisation: a /dev/kvm without vmx/svm (e.g. a
# paravirtual kvm-pvm host) cannot boot a stock guest kernel, which then hangs at the ROM.
# MOCAP_VM_ACCEL=kvm|tcg overrides the choice.
accel=tcg
if [ -w /dev/kvm ] && grep -qwE 'vmx|svm' /proc/cpuinfo && [ ! -d /sys/module/kvm_pvm ]; then
  accel=kvm
fi
accel="${MOCAP_VM_ACCEL:-$accel}"
log "accelerator: $accel"
start=$(date +%s)
# Kernel command-line key=value pairs the kernel does not know reach /init as environment.
set +e
timeout --kill-after=5 "$timeout_s" qemu-system-x86_64 -machine q35,accel=$accel -m 512 -smp 1 \
  -nographic -no-reboot -kernel "$vmlinuz" -initrd "$initrd" \
  -append "console=ttyS0 panic=-1 quiet loglevel=4 ${extra_env[*]:-}" > "$console" 2>&1 < /dev/null
qemu_status=$?
set -e
elapsed=$(( $(date +%s) - start ))
sed -e 's/\r$//' "$console" | grep -E "^(MOCAP|candump-check|usb-check|maestro-gadget|mocap-|rig-sim|scenario)" >&2 || true
if [ $qemu_status -eq 124 ] || [ $qemu_status -eq 137 ]; then
  log "FAIL: the VM did not finish within ${timeout_s}s (console: $console)"
  exit 1
fi
if grep -q "MOCAP-VM-RESULT: PASS" "$console"; then
  log "PASS in ${elapsed}s"
  exit 0
fi
log "FAIL after ${elapsed}s (full console: $console)"
tail -n 40 "$console" >&2
exit 1
