#!/usr/bin/env bash
# Builds the libFuzzer targets (ASF, AMC, BVH, protocol frames, and mocapd sessions against an
# in-process server) with the `fuzz` preset (clang, ASan+UBSan) and runs each for SECONDS on a
# seed corpus made from the shared clips (when present) plus small checked-in and embedded seeds.
# Usage: scripts/fuzz.sh [SECONDS]  (default 60). Exits non-zero if a fuzzer fails; crashing
# inputs are kept in build-fuzz/fuzz-artifacts/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "usage: $0 [SECONDS]" >&2
  exit 2
fi

targets=(asf amc bvh protocol session)
cmake --preset fuzz >/dev/null
cmake --build build-fuzz -j "${FUZZ_BUILD_JOBS:-2}" --target "${targets[@]/#/mocap_fuzz_}"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
artifacts="$PWD/build-fuzz/fuzz-artifacts"
mkdir -p "$work/asf" "$work/amc" "$work/bvh" "$work/protocol" "$work/session" "$artifacts"

# Protocol seeds: every frame of the shared test vectors, one file each.
python3 - "$work/protocol" protocol/vectors/*.json <<'PY'
import json, sys, pathlib
out = pathlib.Path(sys.argv[1])
for path in sys.argv[2:]:
    for i, vector in enumerate(json.load(open(path)).get("vectors", [])):
        if "hex" in vector:
            (out / f"{pathlib.Path(path).stem}_{i}.bin").write_bytes(bytes.fromhex(vector["hex"]))
PY

# Session seeds: request sequences after the HELLO, in the input format documented at the top
# of tests/fuzz/fuzz_session.cpp, that reach every request handler on the served demo clip, each
# over the Unix socket and over TLS.
python3 - "$work/session" <<'PY'
import pathlib, struct, sys
out = pathlib.Path(sys.argv[1])
USUAL = b"\x00"  # the field's usual value: clip "demo", a (wrong) token, ...
def short(text): return b"\x01" + bytes([len(text)]) + text
def huge(prefix, pattern, length):
    return b"\x02" + bytes([len(prefix)]) + prefix + bytes([len(pattern) - 1]) + pattern + struct.pack("<H", length)
def utf8(prefix, code_point, length):  # code_point: index into kCodePoints, 0 is "é"
    return b"\x05" + bytes([len(prefix)]) + prefix + bytes([code_point]) + struct.pack("<H", length)
def d(index): return bytes([index])  # kDoubles[index]: 0 0.0, 1 0.5, 2 1.0, 8 60, 10 2000
def bones(*indices): return bytes([len(indices), *indices])
def times(values, count): return bytes([len(values)]) + b"".join(values) + struct.pack("<H", count)
def op(code, request_id, *fields): return bytes([code, request_id]) + b"".join(fields)
def b(*values): return bytes(values)
seeds = {
    "basic": b"\x00" + op(1, 1) + op(2, 2, USUAL) + op(6, 3, struct.pack("<Q", 42)) + op(7, 4),
    "query": b"\x00" + op(3, 5, USUAL, b(1, 3, 0), bones(), times([d(0), d(1)], 2))
             + op(3, 6, USUAL, b(0, 0, 1), bones(0, 1, 2), times([d(2)], 64))
             + op(3, 7, USUAL, b(2, 2, 0), bones(), times([d(0), d(1), d(3)], 300)),
    "subscribe": b"\x00" + op(4, 8, USUAL, b(2, 1, 0), d(8), d(0), d(2), bones())
                 + op(4, 9, USUAL, b(0, 3, 6), d(10), d(1), d(5), bones(0))
                 + op(5, 10, b(1)) + op(5, 11, b(99)),
    "strings": b"\x00" + op(2, 12, huge(b"x", b"ab", 64001))
               + op(3, 13, huge(b"", b"\xff\xfe", 40000), b(1, 0, 0), bones(), times([d(0)], 1))
               + op(0, 14, b(1, 1), huge(b"client ", b"\xc3", 300))
               + op(8, 15, short(b"wrong token")) + op(9, 16, USUAL, b(2), d(0))
               + op(10, 17, USUAL, USUAL, b(1), d(2), b(1))
               + op(2, 24, utf8(b"x", 0, 301))
               + op(4, 25, utf8(b"", 6, 400), b(2, 0, 0), d(8), d(0), d(2), bones()),
    # Every string field at the wire's 65535-byte limit in valid UTF-8 (2, 3 and 4-byte
    # sequences): the ERROR texts that quote them must still encode.
    "strings_utf8": b"\x00" + op(2, 26, utf8(b"x", 0, 65535))
                    + op(3, 27, utf8(b"", 4, 65535), b(1, 3, 0), bones(), times([d(0)], 1))
                    + op(4, 28, utf8(b"y", 6, 65535), b(2, 0, 0), d(8), d(0), d(2), bones())
                    + op(10, 29, utf8(b"", 0, 65535), utf8(b"z", 4, 65535), b(1), d(2), b(1))
                    + op(8, 30, utf8(b"", 6, 65535)) + op(9, 31, utf8(b"", 0, 65535), b(0), d(0))
                    + op(11, 32, b(65, 0), utf8(b"", 4, 65535)) + op(0, 33, b(1, 1), utf8(b"", 0, 65535)),
    # The same fields cut inside a sequence: malformed_payload.
    "strings_invalid": b"\x00" + op(2, 34, huge(b"x", b"\xc3\xa9", 65534))
                       + op(3, 35, huge(b"", b"\xe2\x82\xac", 65534), b(1, 3, 0), bones(), times([d(0)], 1))
                       + op(4, 36, huge(b"", b"\xf0\x9f\x98\x80", 65535), b(2, 0, 0), d(8), d(0), d(2), bones())
                       + op(10, 37, USUAL, huge(b"", b"\xed\xa0\x80", 65535), b(1), d(2), b(1)),
    "frames": b"\x00" + op(11, 18, b(65, 0x20), USUAL) + op(12, 19, b(0, 0))
              + op(13, 20, struct.pack("<HBH", 0x7777, 0, 3), b"abc", b(0))
              + op(13, 21, struct.pack("<HBH", 0x0010, 1, 0), b(0))
              + b"\x0e\x10" + b"GET / HTTP/1.1\r\n",
    "no_hello": b"\x01" + op(1, 22) + op(0, 23, b(1, 2), USUAL),
}
for name, data in seeds.items():
    (out / f"{name}.bin").write_bytes(data)
    # The same sequence over the tls:// listener (options bit 1).
    (out / f"{name}_tls.bin").write_bytes(bytes([data[0] | 0x02]) + data[1:])
PY

# Checked-in and embedded seeds, so fuzzing works without the shared data. The skeleton is the
# one the AMC fuzzer parses against (the AMC seeds below are written for it); its variant gives
# lfemur a length dof as well.
cp tests/fuzz/seeds/skeleton.asf "$work/asf/skeleton.asf"
sed -e 's/^\(    dof rx ry rz\)$/\1 l/' -e 's/^\(           (-60.0 70.0)\)$/\1\n           (-inf inf)/' \
  tests/fuzz/seeds/skeleton.asf >"$work/asf/skeleton_length_dof.asf"
printf '#seed\r\n:FULLY-SPECIFIED\r\n:DEGREES\r\n1\r\nroot 1 2 3 4 5 6\r\nlfemur 1 2 3\r\nlfoot 4 5\r\nltoes 1.9e-015\r\n2\r\nltoes 0\r\nlfoot 0 0\r\nlfemur 0 0 0\r\nroot 0 0 0 0 0 0' \
  >"$work/amc/embedded_crlf.amc"
printf ':FULLY-SPECIFIED\n:FORCE-ALL-JOINTS-BE-3DOF\n:RADIANS\n17\nroot 1 2 3 4 5 6\nlfemur 1 2 3\nlfoot 4 5 0\nltoes 1 0 0\n18\nroot -0 0 0 0 0 0\nlfemur 0 0 0\nlfoot 0 0 0\nltoes 0 0 0\n' \
  >"$work/amc/embedded_3dof.amc"

# BVH: 6 channels on every joint in Z X Y order with CRLF and tabs, a branching root with link
# bones and a root End Site, and one frame of a joint without channels.
printf 'HIERARCHY\r\nROOT Hips\r\n{\r\n\tOFFSET 1 2 3\r\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\r\n\tJOINT Left Leg\r\n\t{\r\n\t\tOFFSET 1 -10 0\r\n\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\r\n\t\tEnd Site\r\n\t\t{\r\n\t\t\tOFFSET 0 -5 0\r\n\t\t}\r\n\t}\r\n\tJOINT Right Leg\r\n\t{\r\n\t\tOFFSET -1 -10 0\r\n\t\tCHANNELS 3 Yrotation Xrotation Zrotation\r\n\t\tEnd Site\r\n\t\t{\r\n\t\t\tOFFSET 0 -5 0\r\n\t\t}\r\n\t}\r\n}\r\nMOTION\r\nFrames: 2\r\nFrame Time: 0.0333333\r\n1 2 3 0 0 0 1 -10 0 10 20 30 5 6 7\r\n1 2 3 90 0 0 1 -10 0 -10 20 30 5 6 1.9e-015\r\n' \
  >"$work/bvh/embedded_6dof_crlf.bvh"
printf 'HIERARCHY\nROOT root\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Zrotation Yrotation Xrotation\n  JOINT a\n  {\n    OFFSET 0 0 0\n    CHANNELS 0\n    JOINT b\n    {\n      OFFSET 0 1 0\n      CHANNELS 1 Xrotation\n    }\n  }\n  End Site\n  {\n    OFFSET 0 0 1\n  }\n}\nMOTION\nFrames: 1\nFrame Time: 0.25\n1 2 3 4\n' \
  >"$work/bvh/embedded_branches.bvh"
bvh_data="${MOCAP_SHARED_DATA_DIR:-$PWD/../shared/data}/bvh"
for bvh in "$bvh_data"/*.bvh; do
  [ -f "$bvh" ] || continue
  # The hierarchy and the first 3 frames.
  awk '/^Frames:/ { print "Frames: 3"; next } /^MOTION/ { motion = 1 }
       motion && /^[-0-9]/ { if (++frames > 3) exit } { print }' "$bvh" \
    >"$work/bvh/shared_$(basename "$bvh")"
done

data="${MOCAP_SHARED_DATA_DIR:-$PWD/../shared/data}/mocap"
if [ -d "$data" ]; then
  n=0
  for asf in "$data"/*/*.asf; do
    n=$((n + 1))
    cp "$asf" "$work/asf/shared_${n}.asf"
  done
  # The AMC fuzzer's skeleton has root, lhipjoint, lfemur, lfoot, ltoes: keep the header and
  # the first frames of each clip, reduced to those bones.
  for amc in "$data"/*/*.amc; do
    n=$((n + 1))
    awk '/^[ \t]*[0-9]+[ \t\r]*$/ { if (++frames > 4) exit }
         frames == 0 || $1 ~ /^(root|lhipjoint|lfemur|lfoot|ltoes)$/ || /^[ \t]*[0-9]+[ \t\r]*$/' \
      "$amc" >"$work/amc/shared_${n}.amc"
  done
  echo "fuzz: seeds from $data"
else
  echo "fuzz: shared data not found at $data; using embedded seeds only"
fi

status=0
for format in "${targets[@]}"; do
  echo "fuzz: running mocap_fuzz_${format} for ${seconds}s"
  if ! build-fuzz/bin/mocap_fuzz_${format} -max_total_time="$seconds" -max_len=16384 \
      -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$artifacts/${format}-" "$work/${format}"; then
    echo "fuzz: mocap_fuzz_${format} FAILED (inputs in $artifacts)" >&2
    status=1
  fi
done
exit "$status"
