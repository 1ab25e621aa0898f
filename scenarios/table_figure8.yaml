# A figure-eight (a 1:2 Lissajous, 10 x 6 cm) on the table centred at (0.35, 0), 12 s a lap,
# two laps, with the tuned preset's gains (base).
name: table_figure8
base: tuned

task:
  path: !FigureEight
    center: [0.35, 0.0]
    amplitude: [0.05, 0.03]
  lap_period: 12.0
  laps: 2.0
