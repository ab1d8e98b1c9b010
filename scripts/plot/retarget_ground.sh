#!/bin/sh
# Floor plots of `mocap retarget` (uses --ground-tracks):
#   scripts/plot/retarget_ground.sh SRC.asf MOTION.amc LEG_SCALE OUT_PREFIX [MOCAP]
# (with --floor). OUT_PREFIX-heights.png, side view: height of each foot's toe tip and ball over time for the
#   source, the naive retarget and the result, with the floor line; planted frames dotted.
# OUT_PREFIX-plants.png, top view: where the toe tip and ball of each foot are on planted
#   frames (Z along the run, X across), naive vs result.
set -eu
if [ $# -lt 4 ]; then
  sed -n '2,7p' "$0"
  exit 2
fi
asf=$1 amc=$2 scale=$3 out=$4 mocap=${5:-build/bin/mocap}
csv=$(mktemp)
trap 'rm -f "$csv"' EXIT
"$mocap" retarget "$asf" "$amc" --leg-scale "$scale" --ground-tracks "$csv" --floor --quiet >/dev/null
floor=$(awk -F, 'NR == 2 { printf "%.3f", $2 }' "$csv")
name=$(basename "$amc" .amc)
gnuplot <<GNUPLOT
set datafile separator ','
set terminal pngcairo noenhanced size 1200,900 font 'sans,10'
set output '${out}-heights.png'
set multiplot layout 2,1 title "$name on legs x$scale: foot heights; grey = source, dashed = naive, solid = result, black line = floor ($floor); dots = planted"
set key outside right top
set xlabel 'frame'
do for [side in "left right"] {
  set ylabel side.' height (ASF units)'
  plot $floor with lines lw 2 lc rgb 'black' title 'floor', \
       '$csv' using "frame":side."_toe_source_y" with lines lc rgb '#aaaaaa' title 'toe source', \
       '' using "frame":side."_toe_naive_y" with lines dt 2 lc rgb '#d62728' title 'toe naive', \
       '' using "frame":side."_toe_after_y" with lines lw 2 lc rgb '#d62728' title 'toe result', \
       '' using "frame":(column(side."_planted") > 0 ? column(side."_toe_after_y") : 1/0) with points pt 7 ps 0.4 lc rgb '#d62728' notitle, \
       '' using "frame":side."_ball_naive_y" with lines dt 2 lc rgb '#1f77b4' title 'ball naive', \
       '' using "frame":side."_ball_after_y" with lines lw 2 lc rgb '#1f77b4' title 'ball result'
}
unset multiplot
set terminal pngcairo noenhanced size 1000,700 font 'sans,10'
set output '${out}-plants.png'
set title "$name on legs x$scale: planted toe tips and balls from above (naive: open, result: filled)"
set xlabel 'Z: direction of travel (ASF units)'
set ylabel 'X (ASF units)'
plot '$csv' using (column("left_planted") > 0 ? column("left_toe_naive_z") : 1/0):"left_toe_naive_x" with points pt 6 ps 0.8 lc rgb '#1f77b4' title 'left toe naive', \
     '' using (column("left_planted") > 0 ? column("left_toe_after_z") : 1/0):"left_toe_after_x" with points pt 7 ps 0.6 lc rgb '#1f77b4' title 'left toe result', \
     '' using (column("left_planted") > 0 ? column("left_ball_after_z") : 1/0):"left_ball_after_x" with points pt 5 ps 0.5 lc rgb '#17becf' title 'left ball result', \
     '' using (column("right_planted") > 0 ? column("right_toe_naive_z") : 1/0):"right_toe_naive_x" with points pt 6 ps 0.8 lc rgb '#d62728' title 'right toe naive', \
     '' using (column("right_planted") > 0 ? column("right_toe_after_z") : 1/0):"right_toe_after_x" with points pt 7 ps 0.6 lc rgb '#d62728' title 'right toe result', \
     '' using (column("right_planted") > 0 ? column("right_ball_after_z") : 1/0):"right_ball_after_x" with points pt 5 ps 0.5 lc rgb '#ff7f0e' title 'right ball result'
GNUPLOT
echo "wrote ${out}-heights.png ${out}-plants.png"
