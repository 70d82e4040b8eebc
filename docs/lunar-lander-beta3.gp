# Regenerate the figures from lunar-lander-beta3.dat: cd to this directory, gnuplot lunar-lander-beta3.gp
set terminal pngcairo size 1650,500
set output 'lunar-lander-beta3.png'
set multiplot layout 1,3 title "Lunar Lander, likelihood beta = 3 (24 December): reward accuracy, mean and 95 % confidence band across 10 users x 1 seed"
set xlabel 'round'
set ylabel 'accuracy (Pearson r)'
set grid
set xrange [1:10]
set yrange [*:1]
set key bottom right
set xtics 1
set format x '%.0f'
set style fill transparent solid 0.2 noborder
set title 'Baselines'
plot 'lunar-lander-beta3.dat' index 2 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'lunar-lander-beta3.dat' index 2 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'lunar-lander-beta3.dat' index 6 using 1:3:4 with filledcurves lc rgb '#2ca02c' notitle, 'lunar-lander-beta3.dat' index 6 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'RR', \
     'lunar-lander-beta3.dat' index 3 using 1:3:4 with filledcurves lc rgb '#9467bd' notitle, 'lunar-lander-beta3.dat' index 3 using 1:2 with lines lw 2 lc rgb '#9467bd' title 'MBP'
set title 'Ablations'
plot 'lunar-lander-beta3.dat' index 2 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'lunar-lander-beta3.dat' index 2 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'lunar-lander-beta3.dat' index 0 using 1:3:4 with filledcurves lc rgb '#1f77b4' notitle, 'lunar-lander-beta3.dat' index 0 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'CR', \
     'lunar-lander-beta3.dat' index 5 using 1:3:4 with filledcurves lc rgb '#ff7f0e' notitle, 'lunar-lander-beta3.dat' index 5 using 1:2 with lines lw 2 lc rgb '#ff7f0e' title 'MBP-ED'
set title 'Domain randomisation'
plot 'lunar-lander-beta3.dat' index 2 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'lunar-lander-beta3.dat' index 2 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'lunar-lander-beta3.dat' index 7 using 1:3:4 with filledcurves lc rgb '#bcbd22' notitle, 'lunar-lander-beta3.dat' index 7 using 1:2 with lines lw 2 lc rgb '#bcbd22' title 'RR-DR', \
     'lunar-lander-beta3.dat' index 4 using 1:3:4 with filledcurves lc rgb '#8c564b' notitle, 'lunar-lander-beta3.dat' index 4 using 1:2 with lines lw 2 lc rgb '#8c564b' title 'MBP-DR', \
     'lunar-lander-beta3.dat' index 1 using 1:3:4 with filledcurves lc rgb '#17becf' notitle, 'lunar-lander-beta3.dat' index 1 using 1:2 with lines lw 2 lc rgb '#17becf' title 'CR-DR'
unset multiplot
set terminal svg size 1650,500 dynamic
set output 'lunar-lander-beta3.svg'
set multiplot layout 1,3 title "Lunar Lander, likelihood beta = 3 (24 December): reward accuracy, mean and 95 % confidence band across 10 users x 1 seed"
set xlabel 'round'
set ylabel 'accuracy (Pearson r)'
set grid
set xrange [1:10]
set yrange [*:1]
set key bottom right
set xtics 1
set format x '%.0f'
set style fill transparent solid 0.2 noborder
set title 'Baselines'
plot 'lunar-lander-beta3.dat' index 2 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'lunar-lander-beta3.dat' index 2 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'lunar-lander-beta3.dat' index 6 using 1:3:4 with filledcurves lc rgb '#2ca02c' notitle, 'lunar-lander-beta3.dat' index 6 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'RR', \
     'lunar-lander-beta3.dat' index 3 using 1:3:4 with filledcurves lc rgb '#9467bd' notitle, 'lunar-lander-beta3.dat' index 3 using 1:2 with lines lw 2 lc rgb '#9467bd' title 'MBP'
set title 'Ablations'
plot 'lunar-lander-beta3.dat' index 2 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'lunar-lander-beta3.dat' index 2 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'lunar-lander-beta3.dat' index 0 using 1:3:4 with filledcurves lc rgb '#1f77b4' notitle, 'lunar-lander-beta3.dat' index 0 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'CR', \
     'lunar-lander-beta3.dat' index 5 using 1:3:4 with filledcurves lc rgb '#ff7f0e' notitle, 'lunar-lander-beta3.dat' index 5 using 1:2 with lines lw 2 lc rgb '#ff7f0e' title 'MBP-ED'
set title 'Domain randomisation'
plot 'lunar-lander-beta3.dat' index 2 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'lunar-lander-beta3.dat' index 2 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'lunar-lander-beta3.dat' index 7 using 1:3:4 with filledcurves lc rgb '#bcbd22' notitle, 'lunar-lander-beta3.dat' index 7 using 1:2 with lines lw 2 lc rgb '#bcbd22' title 'RR-DR', \
     'lunar-lander-beta3.dat' index 4 using 1:3:4 with filledcurves lc rgb '#8c564b' notitle, 'lunar-lander-beta3.dat' index 4 using 1:2 with lines lw 2 lc rgb '#8c564b' title 'MBP-DR', \
     'lunar-lander-beta3.dat' index 1 using 1:3:4 with filledcurves lc rgb '#17becf' notitle, 'lunar-lander-beta3.dat' index 1 using 1:2 with lines lw 2 lc rgb '#17becf' title 'CR-DR'
unset multiplot
