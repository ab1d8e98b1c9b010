#!/usr/bin/env bash
# Regenerates the plots in docs/images/ referenced from docs/looping.md ("Plots"):
# 09_06-run fitted at 0.01 units and looped (auto window), and the kicks 10_01, 10_02, 10_03.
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
plot 10_01 "fit_channels.png loop_path.png loop_seam.png action.png" \
  "$data/mocap/cmu_10/10.asf" "$data/mocap/cmu_10/10_01.amc" \
  --tolerance 0.01 --loop auto-any --cycles 6 --channels root.ty,rfemur.rx,rtibia.rx,lhumerus.rz
# The action of the other two kicks (docs/looping.md "Action-aware windows"): 10_02 with its
# auto-any window, 10_03 without a loop (no recorded window closes at all).
plot 10_02 "action.png" "$data/mocap/cmu_10/10.asf" "$data/mocap/cmu_10/10_02.amc" --loop auto-any
plot 10_03 "action.png" "$data/mocap/cmu_10/10.asf" "$data/mocap/cmu_10/10_03.amc" --loop none
# The kicks looped with --loop auto, three cycles through their synthesised transitions
# ("Synthesised transitions"): loop_feet.png becomes <clip>_loop_transition.png.
for kick in 10_01 10_02 10_03; do
  "$mocap" plot "$data/mocap/cmu_10/10.asf" "$data/mocap/cmu_10/$kick.amc" \
    --out "$work/${kick}_transition" --loop auto --cycles 3 >/dev/null 2>&1
  cp "$work/${kick}_transition/loop_feet.png" "$root/docs/images/${kick}_loop_transition.png"
done
ls -l "$root"/docs/images/09_06-run_*.png "$root"/docs/images/10_0[123]_*.png
