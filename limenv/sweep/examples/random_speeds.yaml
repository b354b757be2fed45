# Monte Carlo over speed and track class: 20 random points, 3 irregularity samples each.
name: random_speeds
design: random
samples: 20
random_seed: 0
seeds: [1, 2, 3]
parameters:
  speed_kmh: {uniform: [40, 100]}
  load: [AW0, AW2]
  irregularity: {choice: [fra5, fra6]}
fixed:
  n_modes: 40
