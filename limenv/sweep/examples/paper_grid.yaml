# The paper's train (4 cars, 40 modes, the default irregularity spectrum) over a range of
# speeds, tare and crush loads, five irregularity samples each: 50 passages.
name: paper_grid
description: maxima of the paper's Tables 2 and 3 against speed, both load cases
design: grid
seeds: {start: 1, count: 5}
controller: passive
parameters:
  speed_kmh: [50, 60, 70, 80, 90]
  load: [AW0, AW2]
fixed:
  n_cars: 4
  n_modes: 40
