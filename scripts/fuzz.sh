#!/usr/bin/env bash
# Builds the libFuzzer targets (ASF, AMC, protocol frames) (the `fuzz` preset: clang, ASan+UBSan) and runs each
# for SECONDS on a seed corpus made from the shared clips (when present) plus small embedded
# seeds. Usage: scripts/fuzz.sh [SECONDS]  (default 60). Exits non-zero if a fuzzer fails;
# crashing inputs are kept in build-fuzz/fuzz-artifacts/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "usage: $0 [SECONDS]" >&2
  exit 2
fi

targets=(asf amc protocol)
cmake --preset fuzz >/dev/null
cmake --build build-fuzz -j "${FUZZ_BUILD_JOBS:-2}" --target "${targets[@]/#/mocap_fuzz_}"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
artifacts="$PWD/build-fuzz/fuzz-artifacts"
mkdir -p "$work/asf" "$work/amc" "$work/protocol" "$artifacts"

# Protocol seeds: every frame of the shared test vectors, one file each.
python3 - "$work/protocol" protocol/vectors/*.json <<'PY'
import json, sys, pathlib
out = pathlib.Path(sys.argv[1])
for path in sys.argv[2:]:
    for i, vector in enumerate(json.load(open(path)).get("vectors", [])):
        if "hex" in vector:
            (out / f"{pathlib.Path(path).stem}_{i}.bin").write_bytes(bytes.fromhex(vector["hex"]))
PY

# Embedded seeds, so fuzzing works without the shared data.
cat >"$work/asf/embedded.asf" <<'ASF'
# seed
:version 1.10
:name seed
:units
  mass 1.0
  length 0.45
  angle deg
:documentation
   seed skeleton
:namespace SEED
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name lhipjoint
     direction 0.692024 -0.648617 0.316857
     length 2.68184
     axis 0 0 0  XYZ
  end
  begin
     id 2
     name lfemur
     direction 0.34202 -0.939693 1.9e-015
     length 7.1
     axis 0 0 20 XYZ
    dof rx ry rz l
    limits (-160.0 20.0)
           (-70.0 70.0) (-60.0 70.0)
           (-inf inf)
  end
:hierarchy
  begin
    root lhipjoint
    lhipjoint lfemur
  end
ASF
printf '#seed\r\n:FULLY-SPECIFIED\r\n:DEGREES\r\n1\r\nroot 1 2 3 4 5 6\r\nlfemur 1 2 3\r\nlfoot 4 5\r\nltoes 1.9e-015\r\n2\r\nltoes 0\r\nlfoot 0 0\r\nlfemur 0 0 0\r\nroot 0 0 0 0 0 0' \
  >"$work/amc/embedded_crlf.amc"
printf ':FULLY-SPECIFIED\n:FORCE-ALL-JOINTS-BE-3DOF\n:RADIANS\n17\nroot 1 2 3 4 5 6\nlfemur 1 2 3\nlfoot 4 5 0\nltoes 1 0 0\n18\nroot -0 0 0 0 0 0\nlfemur 0 0 0\nlfoot 0 0 0\nltoes 0 0 0\n' \
  >"$work/amc/embedded_3dof.amc"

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
