# Regenerate the figures from tabletop-boltzmann.dat: cd to this directory, gnuplot tabletop-boltzmann.gp
set terminal pngcairo size 1650,500
set output 'tabletop-boltzmann.png'
set multiplot layout 1,2 title "Tabletop, Boltzmann users (beta = 2): reward accuracy, mean and 95 % confidence band across 10 users x 1 seed (not run: Ablations)"
set xlabel 'round'
set ylabel 'accuracy (Pearson r)'
set grid
set xrange [1:20]
set yrange [*:1]
set key bottom right
set xtics 2
set format x '%.0f'
set style fill transparent solid 0.2 noborder
set title 'Baselines'
plot 'tabletop-boltzmann.dat' index 0 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'tabletop-boltzmann.dat' index 0 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'tabletop-boltzmann.dat' index 1 using 1:3:4 with filledcurves lc rgb '#9467bd' notitle, 'tabletop-boltzmann.dat' index 1 using 1:2 with lines lw 2 lc rgb '#9467bd' title 'MBP'
set title 'Domain randomisation'
plot 'tabletop-boltzmann.dat' index 0 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'tabletop-boltzmann.dat' index 0 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'tabletop-boltzmann.dat' index 2 using 1:3:4 with filledcurves lc rgb '#bcbd22' notitle, 'tabletop-boltzmann.dat' index 2 using 1:2 with lines lw 2 lc rgb '#bcbd22' title 'RR-DR'
unset multiplot
set terminal svg size 1650,500 dynamic
set output 'tabletop-boltzmann.svg'
set multiplot layout 1,2 title "Tabletop, Boltzmann users (beta = 2): reward accuracy, mean and 95 % confidence band across 10 users x 1 seed (not run: Ablations)"
set xlabel 'round'
set ylabel 'accuracy (Pearson r)'
set grid
set xrange [1:20]
set yrange [*:1]
set key bottom right
set xtics 2
set format x '%.0f'
set style fill transparent solid 0.2 noborder
set title 'Baselines'
plot 'tabletop-boltzmann.dat' index 0 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'tabletop-boltzmann.dat' index 0 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'tabletop-boltzmann.dat' index 1 using 1:3:4 with filledcurves lc rgb '#9467bd' notitle, 'tabletop-boltzmann.dat' index 1 using 1:2 with lines lw 2 lc rgb '#9467bd' title 'MBP'
set title 'Domain randomisation'
plot 'tabletop-boltzmann.dat' index 0 using 1:3:4 with filledcurves lc rgb '#d62728' notitle, 'tabletop-boltzmann.dat' index 0 using 1:2 with lines lw 2 lc rgb '#d62728' title 'CRED', \
     'tabletop-boltzmann.dat' index 2 using 1:3:4 with filledcurves lc rgb '#bcbd22' notitle, 'tabletop-boltzmann.dat' index 2 using 1:2 with lines lw 2 lc rgb '#bcbd22' title 'RR-DR'
unset multiplot
