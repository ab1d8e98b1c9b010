#!/usr/bin/env bash
# Regenerates the plots in docs/images/ referenced from docs/looping.md ("Plots"):
# 09_06-run fitted at 0.01 units and looped (auto window), and the 10_01 kick.
# Usage: scripts/plot/docs-images.sh [BUILD_DIR] [SHARED_DATA_DIR]
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$root/build}"
data="${2:-${MOCAP_SHARED_DATA_DIR:-$root/../shared/data}}"
mocap="$build/bin/mocap"
[[ -x "$mocap" ]] || { echo "no mocap binary at $mocap (build the 'mocap' target)" >&2; exit 2; }
[[ -d "$data/mocap" ]] || { echo "shared data not found at $data" >&2; exit 2; }
command -v gnuplot >/dev/null || { echo "gnuplot is needed (Debian: gnuplot-nox)" >&2; exit 2; }

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# plot CLIP_NAME "PNG..." ASF AMC ARGS... ; copies the named PNGs as docs/images/<clip>_<png>
plot() {
  local name="$1" pngs="$2" asf="$3" amc="$4"
  shift 4
  "$mocap" plot "$asf" "$amc" --out "$work/$name" "$@" >/dev/null
  for png in $pngs; do
    cp "$work/$name/$png" "$root/docs/images/${name}_$png"
  done
}

plot 09_06-run "fit_channels.png fit_error.png loop_path.png loop_feet.png loop_seam.png" \
  "$data/mocap/cmu_09/09-run.asf" "$data/mocap/cmu_09/09_06-run.amc" \
  --tolerance 0.01 --loop auto --cycles 6 --channels root.ty,lfemur.rx,ltibia.rx,rhumerus.rz
plot 10_01 "fit_channels.png loop_path.png loop_seam.png" \
  "$data/mocap/cmu_10/10.asf" "$data/mocap/cmu_10/10_01.amc" \
  --tolerance 0.01 --loop auto --cycles 6 --channels root.ty,rfemur.rx,rtibia.rx,lhumerus.rz
ls -l "$root"/docs/images/09_06-run_*.png "$root"/docs/images/10_01_*.png
