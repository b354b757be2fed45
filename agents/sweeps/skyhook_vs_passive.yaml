# Passive against the tuned skyhook on the paper train: 5 speeds x 2 loads x 3 seeds x 2
# controllers = 60 passages. Run: limenv sweep agents/sweeps/skyhook_vs_passive.yaml
name: skyhook_vs_passive
description: car-body comfort and safety maxima with and without the active suspension
design: grid
seeds: {start: 20000, count: 3}
parameters:
  speed_kmh: [50, 60, 70, 80, 90]
  load: [AW0, AW2]
  controller: [passive, "agents.sweep:skyhook"]
fixed:
  n_cars: 4
  n_modes: 40
