#!/usr/bin/env bash
# The main job: mocapd serves its embedded demo clip (a synthetic run) on loopback, and
# mocapctl subscribes to it and prints live poses. Stops after DEMO_SECONDS (default 30) or
# on Ctrl-C. Extra arguments go to `mocapctl stream` (see `build/bin/mocapctl stream --help`).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake --preset default >/dev/null
cmake --build --preset default -j "$(nproc)" --target mocapd mocapctl

port_file="$(mktemp -u /tmp/mocapd-demo.XXXXXX)"
build/bin/mocapd --listen 127.0.0.1:0 --port-file "$port_file" &
server_pid=$!
trap 'kill "$server_pid" 2>/dev/null || true; wait "$server_pid" 2>/dev/null || true; rm -f "$port_file"' EXIT

for _ in $(seq 100); do
  [ -s "$port_file" ] && break
  kill -0 "$server_pid" 2>/dev/null || { echo "demo: mocapd failed to start" >&2; exit 1; }
  sleep 0.1
done
endpoint="$(head -n 1 "$port_file")"
echo "demo: mocapd on $endpoint; streaming clip 'demo' (loop mode when served, else raw)"
build/bin/mocapctl --server "$endpoint" list
mode=loop
build/bin/mocapctl --server "$endpoint" query demo --mode loop --times 0 >/dev/null 2>&1 || mode=raw
# Each frame: the root and both feet in world space (ASF length units, Y up).
build/bin/mocapctl --server "$endpoint" stream demo --mode "$mode" --rate 10 \
  --seconds "${DEMO_SECONDS:-30}" --bones root,lfoot,rfoot --kind world_tips --values \
  $([ "$mode" = raw ] && echo --repeat) "$@"
