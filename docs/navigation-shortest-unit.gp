# Regenerate the figures from navigation-shortest-unit.dat: cd to this directory, gnuplot navigation-shortest-unit.gp
set terminal pngcairo size 1650,500
set output 'navigation-shortest-unit.png'
set multiplot layout 1,3 title 'Navigation, features in units of the shortest route (2281 m): reward accuracy, mean and 95 % confidence band across users'
set xlabel 'round'
set ylabel 'accuracy (Pearson r)'
set grid
set xrange [1:20]
set yrange [*:1]
set key bottom right
set style fill transparent solid 0.2 noborder
set title 'Baselines'
plot 'navigation-shortest-unit.dat' index 2 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'navigation-shortest-unit.dat' index 2 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'navigation-shortest-unit.dat' index 6 using 1:3:4 with filledcurves lc rgb '#2ca02c' notitle, 'navigation-shortest-unit.dat' index 6 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'RR', \
     'navigation-shortest-unit.dat' index 3 using 1:3:4 with filledcurves lc rgb '#9467bd' notitle, 'navigation-shortest-unit.dat' index 3 using 1:2 with lines lw 2 lc rgb '#9467bd' title 'MBP'
set title 'Ablations'
plot 'navigation-shortest-unit.dat' index 2 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'navigation-shortest-unit.dat' index 2 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'navigation-shortest-unit.dat' index 0 using 1:3:4 with filledcurves lc rgb '#1f77b4' notitle, 'navigation-shortest-unit.dat' index 0 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'CR', \
     'navigation-shortest-unit.dat' index 5 using 1:3:4 with filledcurves lc rgb '#ff7f0e' notitle, 'navigation-shortest-unit.dat' index 5 using 1:2 with lines lw 2 lc rgb '#ff7f0e' title 'MBP-ED'
set title 'Domain randomisation'
plot 'navigation-shortest-unit.dat' index 2 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'navigation-shortest-unit.dat' index 2 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'navigation-shortest-unit.dat' index 7 using 1:3:4 with filledcurves lc rgb '#bcbd22' notitle, 'navigation-shortest-unit.dat' index 7 using 1:2 with lines lw 2 lc rgb '#bcbd22' title 'RR-DR', \
     'navigation-shortest-unit.dat' index 4 using 1:3:4 with filledcurves lc rgb '#8c564b' notitle, 'navigation-shortest-unit.dat' index 4 using 1:2 with lines lw 2 lc rgb '#8c564b' title 'MBP-DR', \
     'navigation-shortest-unit.dat' index 1 using 1:3:4 with filledcurves lc rgb '#17becf' notitle, 'navigation-shortest-unit.dat' index 1 using 1:2 with lines lw 2 lc rgb '#17becf' title 'CR-DR'
unset multiplot
set terminal svg size 1650,500 dynamic
set output 'navigation-shortest-unit.svg'
set multiplot layout 1,3 title 'Navigation, features in units of the shortest route (2281 m): reward accuracy, mean and 95 % confidence band across users'
set xlabel 'round'
set ylabel 'accuracy (Pearson r)'
set grid
set xrange [1:20]
set yrange [*:1]
set key bottom right
set style fill transparent solid 0.2 noborder
set title 'Baselines'
plot 'navigation-shortest-unit.dat' index 2 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'navigation-shortest-unit.dat' index 2 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'navigation-shortest-unit.dat' index 6 using 1:3:4 with filledcurves lc rgb '#2ca02c' notitle, 'navigation-shortest-unit.dat' index 6 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'RR', \
     'navigation-shortest-unit.dat' index 3 using 1:3:4 with filledcurves lc rgb '#9467bd' notitle, 'navigation-shortest-unit.dat' index 3 using 1:2 with lines lw 2 lc rgb '#9467bd' title 'MBP'
set title 'Ablations'
plot 'navigation-shortest-unit.dat' index 2 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'navigation-shortest-unit.dat' index 2 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'navigation-shortest-unit.dat' index 0 using 1:3:4 with filledcurves lc rgb '#1f77b4' notitle, 'navigation-shortest-unit.dat' index 0 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'CR', \
     'navigation-shortest-unit.dat' index 5 using 1:3:4 with filledcurves lc rgb '#ff7f0e' notitle, 'navigation-shortest-unit.dat' index 5 using 1:2 with lines lw 2 lc rgb '#ff7f0e' title 'MBP-ED'
set title 'Domain randomisation'
plot 'navigation-shortest-unit.dat' index 2 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'navigation-shortest-unit.dat' index 2 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'navigation-shortest-unit.dat' index 7 using 1:3:4 with filledcurves lc rgb '#bcbd22' notitle, 'navigation-shortest-unit.dat' index 7 using 1:2 with lines lw 2 lc rgb '#bcbd22' title 'RR-DR', \
     'navigation-shortest-unit.dat' index 4 using 1:3:4 with filledcurves lc rgb '#8c564b' notitle, 'navigation-shortest-unit.dat' index 4 using 1:2 with lines lw 2 lc rgb '#8c564b' title 'MBP-DR', \
     'navigation-shortest-unit.dat' index 1 using 1:3:4 with filledcurves lc rgb '#17becf' notitle, 'navigation-shortest-unit.dat' index 1 using 1:2 with lines lw 2 lc rgb '#17becf' title 'CR-DR'
unset multiplot
