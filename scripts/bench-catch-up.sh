#!/usr/bin/env bash
# SUBSCRIBE catch_up under whole-machine stalls (docs/PERFORMANCE.md "Catch-up"): one 1 kHz
# stream from mocapd (the bench-server TOML) while tests/bench/server/machine_stall.py takes
# every CPU for HOLD_MS each PERIOD_MS, once without catch_up and once with it. Needs root.
#
#   scripts/bench-catch-up.sh [--hold MS] [--period MS] [--seconds S] [BUILD_DIR]
#                             (defaults: 1.5 ms every 100 ms, 6 s measured, build dir: build)
set -euo pipefail
hold=1.5 period=100 seconds=6 build=build
while [ $# -gt 0 ]; do
  case "$1" in
    --hold) hold="$2"; shift ;;
    --period) period="$2"; shift ;;
    --seconds) seconds="$2"; shift ;;
    -h|--help) sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) build="$1" ;;
  esac
  shift
done
cd "$(dirname "$0")/.."
bin="$build/bin"
for tool in mocapd mocapctl mocap-bench-stream; do
  [ -x "$bin/$tool" ] || { echo "bench-catch-up: $bin/$tool missing (build first)" >&2; exit 1; }
done
work="$(mktemp -d /tmp/bench-catch-up-XXXXXX)"
trap 'kill "${pid:-}" 2>/dev/null || true; rm -rf "$work"' EXIT
cat >"$work/mocapd.toml" <<TOML
[server]
listen = ["127.0.0.1:0"]
stream_threads = 3
stream_realtime_priority = 50
stream_bulk_realtime_priority = 40
stream_standby_us = 250
[log]
level = "warn"
TOML
warmup=2
for variant in skip catch_up; do
  rm -f "$work/ep"
  "$bin/mocapd" --config "$work/mocapd.toml" --port-file "$work/ep" &
  pid=$!
  for _ in $(seq 100); do [ -s "$work/ep" ] && break; sleep 0.1; done
  ep="$(head -1 "$work/ep")"
  extra=()
  [ "$variant" = catch_up ] && extra=(--fast-catch-up)
  echo "== $variant: 1 kHz while every CPU stops ${hold} ms every ${period} ms"
  python3 tests/bench/server/machine_stall.py "$hold" "$period" "$(awk "BEGIN { print $seconds + $warmup + 1 }")" &
  stall=$!
  "$bin/mocap-bench-stream" --server "$ep" --subscribers 0 --fast-subscribers 1 --fast-rate 1000 \
    --mode raw --seconds "$seconds" --warmup "$warmup" "${extra[@]}" | grep -v '=' | grep -v '^slow'
  wait "$stall"
  "$bin/mocapctl" --server "$ep" stats | grep -E '^frames_(dropped|standby|caught_up)' | tr '\n' ' '
  echo
  kill "$pid"; wait "$pid" 2>/dev/null || true
done
