# Regenerate the figures from lunar-lander-defaults.dat: cd to this directory, gnuplot lunar-lander-defaults.gp
set terminal pngcairo size 1650,500
set output 'lunar-lander-defaults.png'
set multiplot layout 1,3 title 'Lunar Lander at the defaults (30 environments per round): CRED and CR: reward accuracy, mean and 95 % confidence band across users'
set xlabel 'round'
set ylabel 'accuracy (Pearson r)'
set grid
set xrange [1:10]
set yrange [*:1]
set key bottom right
set style fill transparent solid 0.2 noborder
set title 'Baselines'
plot 'lunar-lander-defaults.dat' index 1 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'lunar-lander-defaults.dat' index 1 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED'
set title 'Ablations'
plot 'lunar-lander-defaults.dat' index 1 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'lunar-lander-defaults.dat' index 1 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'lunar-lander-defaults.dat' index 0 using 1:3:4 with filledcurves lc rgb '#1f77b4' notitle, 'lunar-lander-defaults.dat' index 0 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'CR'
set title 'Domain randomisation'
plot 'lunar-lander-defaults.dat' index 1 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'lunar-lander-defaults.dat' index 1 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED'
unset multiplot
set terminal svg size 1650,500 dynamic
set output 'lunar-lander-defaults.svg'
set multiplot layout 1,3 title 'Lunar Lander at the defaults (30 environments per round): CRED and CR: reward accuracy, mean and 95 % confidence band across users'
set xlabel 'round'
set ylabel 'accuracy (Pearson r)'
set grid
set xrange [1:10]
set yrange [*:1]
set key bottom right
set style fill transparent solid 0.2 noborder
set title 'Baselines'
plot 'lunar-lander-defaults.dat' index 1 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'lunar-lander-defaults.dat' index 1 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED'
set title 'Ablations'
plot 'lunar-lander-defaults.dat' index 1 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'lunar-lander-defaults.dat' index 1 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'lunar-lander-defaults.dat' index 0 using 1:3:4 with filledcurves lc rgb '#1f77b4' notitle, 'lunar-lander-defaults.dat' index 0 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'CR'
set title 'Domain randomisation'
plot 'lunar-lander-defaults.dat' index 1 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'lunar-lander-defaults.dat' index 1 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED'
unset multiplot
