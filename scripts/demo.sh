#!/usr/bin/env bash
# The main job: builds mocap and plays the embedded demo clip, printing a live pose summary.
# Extra arguments go to `mocap play` (see `build/bin/mocap play --help`).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake --preset default >/dev/null
cmake --build --preset default -j "$(nproc)" --target mocap
exec build/bin/mocap play "$@"
