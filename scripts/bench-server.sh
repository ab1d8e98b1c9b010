#!/usr/bin/env bash
# Pose-server performance targets (docs/PERFORMANCE.md "Pose server"), each against a baseline
# measured in the same run on the same machine:
#   1. throughput and server CPU per request: `mocapctl bench` against mocapd and, with the same
#      lean client (`--redis`), redis GET of a value of the POSES payload's size (redis-server
#      started here on loopback, no persistence), at 1, 4, 16 and 64 connections, pipelined 1
#      and 16 deep, in PAIRS alternating rounds (the host's speed drifts); each server's CPU per
#      request from its /proc/PID/stat (`--server-pid`)
#   1t. TLS: the same bench over TLS against plain TCP, for mocapd (a tls:// listener beside
#      its plain one) and redis (its --tls-port beside its plain port): throughput, p99 latency
#      and server CPU per request at TLS_POINTS, PAIRS alternating rounds (a test CA and server
#      certificate are made here with the openssl command)
#   2. latency: one QUERY round trip vs a bare blocking TCP ping-pong of the same sizes
#   3. streaming: 1000 subscribers at 120 Hz + 1 at 1 kHz, jitter and drops, against a bare
#      one-thread server in mocap-bench-stream sending the same frames to the same sockets
#   4. soak: 200 clients of random valid/invalid requests, mocapd's RSS over time
#   5. event loop: mocapd (Asio) vs minimal epoll and Asio loops serving canned replies
#   0. host: how often the host stops a vCPU for 1 ms or more (mocap-bench-host-stalls), the
#      context for the 1 kHz figures
#
#   scripts/bench-server.sh [--short] [--throughput-only | --tls-only] [--no-build] [BUILD_DIR]
#                                                              (default build dir: build)
# --throughput-only: part 1 alone (about 2 minutes), then its table.
# --tls-only: part 1t alone (about 2 minutes), then its table (no part 0).
#
# Not run in CI: the full run takes about 7 minutes and wants the machine to itself. The load
# generators share the cores with the servers they measure.
set -euo pipefail

short=0
throughput_only=0
tls_only=0
build_first=1
build=""
for arg in "$@"; do
  case "$arg" in
    --short) short=1 ;;
    --no-build) build_first=0 ;;
    --throughput-only) throughput_only=1 ;;
    --tls-only) tls_only=1 ;;
    -h|--help) sed -n '2,24p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "bench-server: unknown option $arg" >&2; exit 2 ;;
    *) build="$arg" ;;
  esac
done
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${build:-$here/build}"
bin="$build/bin"

if [ "$short" -eq 1 ]; then
  T=3; WARM=1; STREAM_T=5; SOAK_T=15; PAIRS=1; PAIR_T=1
else
  T=10; WARM=2; STREAM_T=20; SOAK_T=60; PAIRS=3; PAIR_T=2
fi
# Throughput points: connections x pipeline depth, each in PAIRS alternating pairs of runs.
POINTS="1x1 4x1 16x1 64x1 1x16 4x16 16x16 64x16"
# TLS against plain TCP (part 1t): fewer points, the same pairs.
TLS_POINTS="${MOCAP_BENCH_TLS_POINTS:-1x1 16x1 1x16 16x16}"
CONNS=4
PIPE=16
# mocapd streams with 3 stream threads (a fast lane for the 1 kHz stream, two for the 120 Hz
# bulk), the fast lane SCHED_FIFO at this priority (server.stream_realtime_priority) and the
# bulk threads 10 below it (server.stream_bulk_realtime_priority) when permitted; the bare
# sender is measured normally scheduled and at the lane's priority, and the better of the two is
# the baseline. MOCAP_BENCH_STREAM_PRIORITY=0: all normally scheduled. The fast lane has a
# standby on the other CPU 250 us behind it (server.stream_standby_us), and polls the clock for
# the last 100 us before each frame (server.stream_spin_us; MOCAP_BENCH_STREAM_SPIN_US).
RT_PRIO="${MOCAP_BENCH_STREAM_PRIORITY:-50}"
if [ "$RT_PRIO" -gt 0 ] &&
  ! python3 -c 'import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))' 2>/dev/null; then
  echo "bench-server: SCHED_FIFO not permitted here, streaming normally scheduled" >&2
  RT_PRIO=0
fi
BULK_PRIO=$((RT_PRIO > 10 ? RT_PRIO - 10 : RT_PRIO > 1 ? RT_PRIO - 1 : RT_PRIO))

for tool in redis-server redis-cli openssl; do
  command -v "$tool" >/dev/null || { echo "bench-server: $tool missing (scripts/install-deps.sh)" >&2; exit 2; }
done
if [ "$build_first" -eq 1 ]; then
  cmake --build "$build" -j2 --target mocapd mocapctl mocap-bench-baseline mocap-bench-rr \
    mocap-bench-stream mocap-bench-soak mocap-bench-host-stalls >/dev/null
fi

work="$(mktemp -d /tmp/bench-server-XXXXXX)"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
figure() { grep "^$1=" "$2" | tail -1 | cut -d= -f2; }
ratio() { python3 -c "import sys; a,b=float(sys.argv[1]),float(sys.argv[2]); print(f'{a/b:.2f}' if b else 'n/a')" "$1" "$2"; }
wait_file() { for _ in $(seq 600); do [ -s "$1" ] && return 0; sleep 0.1; done; echo "bench-server: $1 never appeared" >&2; exit 1; }

# A test CA and a server certificate for 127.0.0.1, for the TLS listeners of part 1t.
tls="$work/tls"
mkdir "$tls"
(
  cd "$tls"
  ec=(-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes)
  openssl req -x509 "${ec[@]}" -keyout ca.key -out ca.pem -days 2 -subj "/CN=bench-server CA"
  openssl req "${ec[@]}" -keyout server.key -out server.csr -subj /CN=localhost
  echo "subjectAltName=DNS:localhost,IP:127.0.0.1" >server.ext
  openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem \
    -days 2 -extfile server.ext
) >"$work/openssl.log" 2>&1 || { cat "$work/openssl.log" >&2; exit 1; }

cat >"$work/mocapd.toml" <<EOF
[server]
listen = ["127.0.0.1:0", "tls://127.0.0.1:0"]
max_connections = 1200
worker_threads = 2
stream_threads = 3
stream_realtime_priority = $RT_PRIO
stream_bulk_realtime_priority = $BULK_PRIO
stream_standby_us = 250
stream_spin_us = ${MOCAP_BENCH_STREAM_SPIN_US:-100}
[server.tls]
certificate = "$tls/server.pem"
private_key = "$tls/server.key"
[log]
level = "warn"
EOF

start_mocapd() {  # sets MOCAPD_PID and EP
  rm -f "$work/ep"
  "$bin/mocapd" --config "$work/mocapd.toml" --port-file "$work/ep" &
  MOCAPD_PID=$!
  pids+=("$MOCAPD_PID")
  wait_file "$work/ep"
  EP="$(head -1 "$work/ep")"
  EP_TLS="$(grep '^tls://' "$work/ep")"
}
stop() { kill "$1" 2>/dev/null || true; wait "$1" 2>/dev/null || true; }

start_baseline() {  # $1 = loop; sets BASE_PID and BASE_EP
  rm -f "$work/base"
  "$bin/mocap-bench-baseline" --loop "$1" --response-payload "$PAYLOAD" --port-file "$work/base" 2>/dev/null &
  BASE_PID=$!
  pids+=("$BASE_PID")
  wait_file "$work/base"
  BASE_EP="$(head -1 "$work/base")"
}

echo "machine load at start: $(uptime)"
if [ "$tls_only" -eq 0 ]; then
  echo "== 0. host: stretches in which a CPU ran none of a busy SCHED_FIFO thread"
  "$bin/mocap-bench-host-stalls" --seconds "$STREAM_T" --priority "$((RT_PRIO > 0 ? 99 : 0))" \
    | tee "$work/stalls" | grep -v '='
fi
start_mocapd
"$bin/mocap-bench-rr" --server "$EP" --print-sizes >"$work/sizes"
REQ=$(figure request_bytes "$work/sizes")
PAYLOAD=$(figure response_payload "$work/sizes")
echo "QUERY frame $REQ bytes; POSES payload $PAYLOAD bytes (31 bones, world_transforms, 1 pose)"

rr() {  # $1 server, $2 target, $3 connections, $4 pipeline, $5 out
  "$bin/mocap-bench-rr" --server "$1" --target "$2" --connections "$3" --pipeline "$4" \
    --seconds "$T" --warmup "$WARM" >"$5"
  head -1 "$5"
}

per_second() { sed -n "s/.*$1 [0-9]* (\([0-9.]*\)\/s).*/\1/p" "$2"; }
cpu_per_request() { sed -n 's/^server cpu: .* \([0-9.]*\) us per request$/\1/p' "$1"; }
p99_of() { sed -n 's/^latency us: .* p99 \([0-9.]*\) .*/\1/p' "$1"; }
throughput_table() {
  echo "| connections x pipeline | mocapd poses/s | redis GET/s | ratio, median (pairs) | mocapd CPU us/pose | redis CPU us/GET | CPU ratio |"
  echo "|---|---|---|---|---|---|---|"
  cat "$work/throughput"
}

if [ "$tls_only" -eq 0 ]; then
echo "== 1. throughput: mocapctl bench against mocapd and against redis GET (the same lean client, --redis), $PAIRS pairs per point"
RPORT=$(free_port)
redis-server --port "$RPORT" --bind 127.0.0.1 --save '' --appendonly no --daemonize no \
  --loglevel warning >"$work/redis.log" 2>&1 &
REDIS_PID=$!
pids+=("$REDIS_PID")
for _ in $(seq 100); do redis-cli -p "$RPORT" ping >/dev/null 2>&1 && break; sleep 0.05; done
# One stored value of the POSES payload's size, as redis would serve a precomputed pose.
head -c "$PAYLOAD" /dev/zero | tr '\0' 'v' | redis-cli -p "$RPORT" -x set mocap-bench >/dev/null
: >"$work/pairs"
for point in $POINTS; do
  conns="${point%x*}" pipe="${point#*x}"
  for pair in $(seq "$PAIRS"); do
    "$bin/mocapctl" --server "$EP" bench --connections "$conns" --pipeline "$pipe" \
      --seconds "$PAIR_T" --kind world_transforms --server-pid "$MOCAPD_PID" >"$work/ctl"
    "$bin/mocapctl" bench --redis "127.0.0.1:$RPORT" --get mocap-bench --connections "$conns" \
      --pipeline "$pipe" --seconds "$PAIR_T" --server-pid "$REDIS_PID" >"$work/redis"
    poses=$(per_second poses "$work/ctl") gets=$(per_second requests "$work/redis")
    cpu_m=$(cpu_per_request "$work/ctl") cpu_r=$(cpu_per_request "$work/redis")
    echo "$conns x $pipe pair $pair: mocapd $poses poses/s ($cpu_m us CPU each), redis $gets GET/s ($cpu_r us), ratio $(ratio "$poses" "$gets")"
    echo "$conns $pipe $poses $gets $cpu_m $cpu_r" >>"$work/pairs"
  done
done
stop "$REDIS_PID"
python3 - "$work/pairs" >"$work/throughput" <<'PY'
import statistics, sys
points = {}
for line in open(sys.argv[1]):
    c, p, *values = line.split()
    points.setdefault((int(c), int(p)), []).append(tuple(map(float, values)))
for (c, p), pairs in sorted(points.items(), key=lambda item: (item[0][1], item[0][0])):
    median = lambda i: statistics.median(v[i] for v in pairs)
    ratios = [m / r for m, r, *_ in pairs]
    cpu = [cm / cr for *_, cm, cr in pairs]
    print(f"| {c} conn x {p} | {median(0):,.0f} | {median(1):,.0f} | {statistics.median(ratios):.2f} "
          f"({min(ratios):.2f}-{max(ratios):.2f}) | {median(2):.2f} | {median(3):.2f} | "
          f"{statistics.median(cpu):.2f} |")
PY
cat "$work/throughput"
fi

tls_table() {
  echo "| connections x pipeline | mocapd poses/s plain / TLS | TLS/plain | redis GET/s plain / TLS | TLS/plain | mocapd p99 us plain / TLS | redis p99 us plain / TLS | mocapd CPU us/req plain / TLS | redis CPU us/req plain / TLS |"
  echo "|---|---|---|---|---|---|---|---|---|"
  cat "$work/tls_table"
}
if [ "$throughput_only" -eq 0 ]; then
echo "== 1t. TLS: mocapctl bench over TLS vs plain TCP, mocapd ($EP_TLS beside $EP) and redis (TLS port beside its plain one), $PAIRS pairs per point"
RPORT=$(free_port) RPORT_TLS=$(free_port)
redis-server --port "$RPORT" --tls-port "$RPORT_TLS" --bind 127.0.0.1 \
  --tls-cert-file "$tls/server.pem" --tls-key-file "$tls/server.key" \
  --tls-ca-cert-file "$tls/ca.pem" --tls-auth-clients no --save '' --appendonly no \
  --daemonize no --loglevel warning >"$work/redis-tls.log" 2>&1 &
REDIS_PID=$!
pids+=("$REDIS_PID")
for _ in $(seq 100); do redis-cli -p "$RPORT" ping >/dev/null 2>&1 && break; sleep 0.05; done
if ! kill -0 "$REDIS_PID" 2>/dev/null; then
  echo "bench-server: redis-server did not start with TLS (built without it?):" >&2
  cat "$work/redis-tls.log" >&2
  exit 1
fi
head -c "$PAYLOAD" /dev/zero | tr '\0' 'v' | redis-cli -p "$RPORT" -x set mocap-bench >/dev/null
: >"$work/tls_pairs"
for point in $TLS_POINTS; do
  conns="${point%x*}" pipe="${point#*x}"
  for pair in $(seq "$PAIRS"); do
    common=(--connections "$conns" --pipeline "$pipe" --seconds "$PAIR_T")
    "$bin/mocapctl" --server "$EP" bench "${common[@]}" --kind world_transforms \
      --server-pid "$MOCAPD_PID" >"$work/m_plain"
    "$bin/mocapctl" --server "$EP_TLS" --ca "$tls/ca.pem" bench "${common[@]}" \
      --kind world_transforms --server-pid "$MOCAPD_PID" >"$work/m_tls"
    "$bin/mocapctl" bench --redis "127.0.0.1:$RPORT" "${common[@]}" \
      --server-pid "$REDIS_PID" >"$work/r_plain"
    "$bin/mocapctl" --ca "$tls/ca.pem" bench --redis "tls://127.0.0.1:$RPORT_TLS" \
      "${common[@]}" --server-pid "$REDIS_PID" >"$work/r_tls"
    for run in m_tls r_tls; do
      grep -q '^connection: tls://.*, TLSv1' "$work/$run" ||
        { echo "bench-server: the $run run was not over TLS" >&2; exit 1; }
    done
    row="$(per_second poses "$work/m_plain") $(per_second poses "$work/m_tls")"
    row="$row $(per_second requests "$work/r_plain") $(per_second requests "$work/r_tls")"
    for run in m_plain m_tls r_plain r_tls; do row="$row $(p99_of "$work/$run")"; done
    for run in m_plain m_tls r_plain r_tls; do row="$row $(cpu_per_request "$work/$run")"; done
    read -r mp mt rp rt _ <<<"$row"
    echo "$conns x $pipe pair $pair: mocapd $mp / $mt poses/s plain / TLS ($(ratio "$mt" "$mp")), redis $rp / $rt GET/s ($(ratio "$rt" "$rp"))"
    echo "$conns $pipe $row" >>"$work/tls_pairs"
  done
done
stop "$REDIS_PID"
python3 - "$work/tls_pairs" >"$work/tls_table" <<'PY'
import statistics, sys
points = {}
for line in open(sys.argv[1]):
    c, p, *values = line.split()
    points.setdefault((int(c), int(p)), []).append(tuple(map(float, values)))
for (c, p), runs in sorted(points.items(), key=lambda item: (item[0][1], item[0][0])):
    median = lambda i: statistics.median(v[i] for v in runs)
    # Per pair, TLS over plain on the same server; the median of those ratios.
    tls_ratio = lambda plain, tls: statistics.median(v[tls] / v[plain] for v in runs)
    print(f"| {c} conn x {p} | {median(0):,.0f} / {median(1):,.0f} | {tls_ratio(0, 1):.2f} | "
          f"{median(2):,.0f} / {median(3):,.0f} | {tls_ratio(2, 3):.2f} | "
          f"{median(4):.0f} / {median(5):.0f} | {median(6):.0f} / {median(7):.0f} | "
          f"{median(8):.2f} / {median(9):.2f} | {median(10):.2f} / {median(11):.2f} |")
PY
cat "$work/tls_table"
fi
if [ "$tls_only" -eq 1 ]; then
  echo
  echo "machine load at end: $(uptime)"
  tls_table
  exit 0
fi
if [ "$throughput_only" -eq 1 ]; then
  echo
  echo "machine load at end: $(uptime)"
  throughput_table
  exit 0
fi

echo "== 2. latency: 1 connection, 1 QUERY at a time vs blocking ping-pong of the same sizes"
rr "$EP" mocapd 1 1 "$work/lat_mocapd"
start_baseline blocking
rr "$BASE_EP" baseline 1 1 "$work/lat_ping"
stop "$BASE_PID"

echo "== 5. event loop: same traffic ($CONNS x $PIPE) against mocapd and canned-reply loops"
rr "$EP" mocapd "$CONNS" "$PIPE" "$work/loop_mocapd"
for loop in epoll asio; do
  start_baseline "$loop"
  rr "$BASE_EP" baseline "$CONNS" "$PIPE" "$work/loop_$loop"
  rr "$BASE_EP" baseline 1 1 "$work/lat_$loop"
  stop "$BASE_PID"
done

echo "== 3. streaming: 1000 x 120 Hz + 1 x 1 kHz, raw mode (repeat), world_transforms"
stream_load() {  # extra args; the same load and reader for mocapd and the baseline
  "$bin/mocap-bench-stream" --server "$EP" --subscribers 1000 --rate 120 --fast-subscribers 1 \
    --fast-rate 1000 --mode raw --seconds "$STREAM_T" --warmup "$WARM" "$@"
}
echo "-- baseline: one thread sending mocapd's POSE frame (restamped) to the same sockets"
stream_load --baseline | tee "$work/stream_base_normal" | grep -v '='
if [ "$RT_PRIO" -gt 0 ]; then
  echo "-- baseline at SCHED_FIFO $RT_PRIO"
  stream_load --baseline --sender-priority "$RT_PRIO" | tee "$work/stream_base_rt" | grep -v '='
  better=$(python3 -c "import sys; print('rt' if float(sys.argv[1] or 0) > float(sys.argv[2] or 0) else 'normal')" \
    "$(figure slow_schedule_fraction "$work/stream_base_rt")" "$(figure slow_schedule_fraction "$work/stream_base_normal")")
else
  better=normal
fi
cp "$work/stream_base_$better" "$work/stream_base"
echo "baseline used: $better scheduling (the one delivering more at 120 Hz)"
echo "-- mocapd (3 stream threads, SCHED_FIFO fast lane $RT_PRIO, bulk $BULK_PRIO; 0 = normal scheduling; lane spin ${MOCAP_BENCH_STREAM_SPIN_US:-100} us; 1 kHz stream with catch_up)"
stream_load --fast-catch-up | tee "$work/stream" | grep -v '='
"$bin/mocapctl" --server "$EP" stats | sed -n 's/^\(frames_standby\|frames_caught_up\)[ =:]*\([0-9]*\).*/\1=\2/p' >"$work/standby"
stop "$MOCAPD_PID"

echo "== 4. soak: 200 clients, random valid and invalid requests, ${SOAK_T} s (fresh mocapd)"
start_mocapd
soak_rc=0
"$bin/mocap-bench-soak" --server "$EP" --pid "$MOCAPD_PID" --clients 200 --seconds "$SOAK_T" \
  | tee "$work/soak" | grep -v '=' || soak_rc=$?
stop "$MOCAPD_PID"

f() { figure "$1" "$work/$2"; }
echo
echo "machine load at end: $(uptime)"
throughput_table
echo
tls_table
echo
echo "| target | mocapd | baseline (same run) | ratio | goal |"
echo "|---|---|---|---|---|"
echo "| latency p50 us | $(f p50_us lat_mocapd) | ping-pong $(f p50_us lat_ping) | $(ratio "$(f p50_us lat_mocapd)" "$(f p50_us lat_ping)") | |"
echo "| latency p99 us | $(f p99_us lat_mocapd) | ping-pong $(f p99_us lat_ping) | $(ratio "$(f p99_us lat_mocapd)" "$(f p99_us lat_ping)") | <= 2.0 |"
for g in slow fast; do
  if [ "$g" = slow ]; then label="120 Hz x 1000"; goal="<= 1000, 0"; else label="1 kHz x 1"; goal="<= 100, 0"; fi
  echo "| $label: p99 jitter us arrival / server stamp | $(f ${g}_arrival_p99_us stream) / $(f ${g}_server_p99_us stream) | $(f ${g}_arrival_p99_us stream_base) / $(f ${g}_server_p99_us stream_base) | $(ratio "$(f ${g}_server_p99_us stream)" "$(f ${g}_server_p99_us stream_base)") (stamp) | $goal |"
  echo "| $label: delivered fraction, dropped | $(f ${g}_schedule_fraction stream), $(f ${g}_dropped stream) | $(f ${g}_schedule_fraction stream_base), $(f ${g}_dropped stream_base) | $(ratio "$(f ${g}_schedule_fraction stream)" "$(f ${g}_schedule_fraction stream_base)") (delivered) | 1.0, 0 |"
done
echo "| host: vCPU stalls >= 1 ms per CPU per s (overlapping another CPU's) | $(f stalls_1ms_per_s_per_cpu stalls) ($(f stalls_1ms_overlapping_fraction stalls)) | | | |"
echo "| 1 kHz x 1: frames the standby sent (lane late by 250 us or more) | $(f frames_standby standby) | | | |"
echo "| 1 kHz x 1 (catch_up): missed slots sent late (server), frames > 1 ms late, max lag us | $(f frames_caught_up standby), $(f fast_late stream), $(f fast_lag_max_us stream) | $(f fast_late stream_base), $(f fast_lag_max_us stream_base) | | |"
echo "| soak: RSS KiB settled -> end (growth), answers after | $(f rss_settled_kib soak) -> $(f rss_end_kib soak) ($(f rss_growth_kib soak)), $( [ "$(f answers_after soak)" = 1 ] && echo yes || echo NO) | | | flat, yes |"
echo "| loop: requests/s mocapd / epoll / asio | $(f requests_per_s loop_mocapd) | $(f requests_per_s loop_epoll) / $(f requests_per_s loop_asio) | $(ratio "$(f requests_per_s loop_mocapd)" "$(f requests_per_s loop_epoll)") (asio/epoll $(ratio "$(f requests_per_s loop_asio)" "$(f requests_per_s loop_epoll)")) | |"
echo "| loop: 1x1 p99 us mocapd / epoll / asio | $(f p99_us lat_mocapd) | $(f p99_us lat_epoll) / $(f p99_us lat_asio) | asio/epoll $(ratio "$(f p99_us lat_asio)" "$(f p99_us lat_epoll)") | |"
exit "$soak_rc"
