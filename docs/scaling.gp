# Draws scaling.png and scaling.svg from scaling.dat (written by tools/bench-scaling.sh,
# which runs this): cd to this directory, gnuplot scaling.gp
# Blocks of scaling.dat: 0, 1, 2 = navigation with 5, 20, 100 ms plans (per trajectory).
$targets << EOD
16 0.9
32 0.8
EOD
# The best the plans alone allow at cred run's defaults (BoBatchForWorkers: q = 8, 8, 8, 8, 16,
# 16, and BoInitPointsForWorkers: 5, 5, 5, 5, 6, 6 initial environments for these W) with a
# step's plans shared evenly: 300 plans a round (30 environments of M = 10) in
# ceil(init M / W) + the sum over BO steps of ceil(q M / W) plan times, against 300 at W = 1.
# No designer work, no messages.
$bound << EOD
1 1
2 1
4 0.9868
8 0.9615
16 0.9868
32 0.9375
EOD
do for [format in 'png svg'] {
  if (format eq 'png') { set terminal pngcairo size 1300,520 font ',11' }
  else { set terminal svg size 1300,520 dynamic font ',11' }
  set output 'scaling.'.format
  set multiplot layout 1,2 title "Pipeline scaling: CRED navigation over udpm (plan traffic on ports of its own), plans of a fixed wall time (no CPU), 2 cores"
  set logscale x 2
  set xrange [0.8:40]
  set xtics (1, 2, 4, 8, 16, 32)
  set xlabel 'planner workers W'
  set grid
  set key bottom left
  set title 'Efficiency = speed-up over W = 1, divided by W'
  set ylabel 'efficiency'
  set yrange [0:1.1]
  plot 1 with lines dt 2 lc rgb '#7f7f7f' title 'ideal', \
       $bound using 1:2 with linespoints dt 3 lw 2 pt 1 lc rgb '#7f7f7f' title 'bound: the plans alone, shared evenly', \
       $targets using 1:2 with points pt 7 ps 1.6 lc rgb '#000000' title 'targets (20 ms plans)', \
       'scaling.dat' index 0 using 1:5 with linespoints lw 2 pt 5 lc rgb '#1f77b4' title '5 ms plans', \
       'scaling.dat' index 1 using 1:5 with linespoints lw 2 pt 7 lc rgb '#d62728' title '20 ms plans', \
       'scaling.dat' index 2 using 1:5 with linespoints lw 2 pt 9 lc rgb '#2ca02c' title '100 ms plans'
  set title 'Rounds per second (dashed: W times W = 1)'
  set ylabel 'rounds per second'
  set logscale y 2
  set yrange [*:*]
  set key top left
  plot 'scaling.dat' index 0 using 1:3 with linespoints lw 2 pt 5 lc rgb '#1f77b4' title '5 ms plans', \
       'scaling.dat' index 1 using 1:3 with linespoints lw 2 pt 7 lc rgb '#d62728' title '20 ms plans', \
       'scaling.dat' index 2 using 1:3 with linespoints lw 2 pt 9 lc rgb '#2ca02c' title '100 ms plans', \
       'scaling.dat' index 0 using 1:($3 / $4 * $1) with lines dt 2 lc rgb '#1f77b4' notitle, \
       'scaling.dat' index 1 using 1:($3 / $4 * $1) with lines dt 2 lc rgb '#d62728' notitle, \
       'scaling.dat' index 2 using 1:($3 / $4 * $1) with lines dt 2 lc rgb '#2ca02c' notitle
  unset logscale y
  unset multiplot
}
