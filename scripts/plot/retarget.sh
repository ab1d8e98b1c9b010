#!/bin/sh
# Before/after foot-skate plots of `mocap retarget`:
#   scripts/plot/retarget.sh SRC.asf MOTION.amc LEG_SCALE OUT.png [MOCAP]
# Top two: horizontal (X, Z) position of each foot's ball, naive retarget vs corrected; planted frames
# dotted. During a plant the corrected curve is flat, the naive one slopes (the skate).
# Bottom: root height, naive vs corrected (where the hips were lowered).
set -eu
if [ $# -lt 4 ]; then
  sed -n '2,6p' "$0"
  exit 2
fi
asf=$1 amc=$2 scale=$3 out=$4 mocap=${5:-build/bin/mocap}
csv=$(mktemp)
trap 'rm -f "$csv"' EXIT
"$mocap" retarget "$asf" "$amc" --leg-scale "$scale" --tracks "$csv" >/dev/null
gnuplot <<GNUPLOT
set datafile separator ','
set terminal pngcairo size 1200,1000 font 'sans,10'
set output '$out'
set termoption noenhanced
set multiplot layout 3,1 title "$(basename "$amc") on legs x$scale: naive (dashed) vs corrected (solid); dots = planted"
set key outside right top
set xlabel 'frame'
set ylabel 'ball X (ASF units)'
plot '$csv' every ::1 using 1:3 with lines dt 2 lc rgb '#1f77b4' title 'left naive', \
     '' every ::1 using 1:6 with lines lw 2 lc rgb '#1f77b4' title 'left corrected', \
     '' every ::1 using 1:(\$2 > 0 ? \$6 : 1/0) with points pt 7 ps 0.4 lc rgb '#1f77b4' notitle, \
     '' every ::1 using 1:10 with lines dt 2 lc rgb '#d62728' title 'right naive', \
     '' every ::1 using 1:13 with lines lw 2 lc rgb '#d62728' title 'right corrected', \
     '' every ::1 using 1:(\$9 > 0 ? \$13 : 1/0) with points pt 7 ps 0.4 lc rgb '#d62728' notitle
set ylabel 'ball Z (ASF units)'
plot '$csv' every ::1 using 1:5 with lines dt 2 lc rgb '#1f77b4' title 'left naive', \
     '' every ::1 using 1:8 with lines lw 2 lc rgb '#1f77b4' title 'left corrected', \
     '' every ::1 using 1:(\$2 > 0 ? \$8 : 1/0) with points pt 7 ps 0.4 lc rgb '#1f77b4' notitle, \
     '' every ::1 using 1:12 with lines dt 2 lc rgb '#d62728' title 'right naive', \
     '' every ::1 using 1:15 with lines lw 2 lc rgb '#d62728' title 'right corrected', \
     '' every ::1 using 1:(\$9 > 0 ? \$15 : 1/0) with points pt 7 ps 0.4 lc rgb '#d62728' notitle
set ylabel 'root ty (ASF units)'
plot '$csv' every ::1 using 1:16 with lines dt 2 lc rgb 'black' title 'naive', \
     '' every ::1 using 1:17 with lines lw 2 lc rgb 'black' title 'corrected'
unset multiplot
GNUPLOT
echo "wrote $out"
