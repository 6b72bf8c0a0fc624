image: sub/../m.pgm
resolution: 0.05
origin: [-10.0, 2.5, 0.3]
negate: true
occupied_thresh: 0.65
free_thresh: 0.196
mode: raw
