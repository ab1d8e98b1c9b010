#!/usr/bin/env bash
# Installs the Debian 12 packages the build and tests need. Idempotent: installs only what
# is missing, and runs apt-get update only when something is. Needs root (or sudo).
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git python3
  clang libclang-rt-14-dev clang-format
  libglm-dev libeigen3-dev libcli11-dev libspdlog-dev libfmt-dev libtomlplusplus-dev
  libasio-dev libssl-dev openssl libhidapi-dev libusb-1.0-0-dev
  libgtest-dev libgmock-dev libbenchmark-dev nlohmann-json3-dev
  gnuplot-nox redis-server redis-tools liburdfdom-tools
  libglfw3-dev libepoxy-dev libimgui-dev libpng-dev xvfb xauth libgl1-mesa-dri mesa-utils
  qemu-system-x86 busybox-static can-utils iproute2 kmod cpio
  help2man dpkg-dev lintian file
  systemd libsystemd-dev
  liblo-dev liblo-tools python3-liblo
  cyclonedds-dev cyclonedds-tools libfastrtps-dev
  python3-venv python3-setuptools python3-wheel python3-mypy
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${missing[*]}" >&2
sudo_cmd=()
[ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
