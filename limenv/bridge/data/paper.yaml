# The paper's bridge (Sec. 3.1, Fig. 7; docs/MODEL.md "Bridge"): three simply supported
# 29.9 m spans of a trapezoidal single-cell prestressed-concrete box girder on two 10 m
# piers, 76.0 kN/m secondary load, 40 modes with 2 % damping. Loading this file gives
# limenv.bridge.BridgeConfig() exactly. Format: docs/BRIDGES.md "Your own bridge"; units
# m, N, kg, Pa, Hz. Write exponents with a sign and a point (3.45e+10) or as plain numbers.
format: limenv-bridge 1
name: paper

spans:                            # from the first abutment, in order
  - {length: 29.9, section: box}  # m, support to support
  - {length: 29.9, section: box}
  - {length: 29.9, section: box}

girder:
  continuity: simply_supported    # each span a girder of its own on two bearings
  elements_per_span: 10           # beam elements per span
  elastic_modulus: 3.45e+10       # Pa, C50; start value of the vertical calibration
  poisson_ratio: 0.2

sections:                         # the girder sections the spans name (wall midlines)
  box:
    height: 1.7                   # m, total girder depth
    top_width: 9.3                # m, deck width with the cantilevers
    bottom_width: 3.99            # m, outer width of the bottom slab
    web_top_spacing: 5.4          # m, web midlines at the top slab
    top_thickness: 0.26           # m
    cantilever_thickness: 0.24    # m, mean
    bottom_thickness: 0.26        # m
    web_thickness: 0.42           # m, each web
    top_haunch_width: 1.0         # m, horizontal leg of each top haunch
    top_haunch_depth: 0.3         # m
    bottom_haunch_width: 0.3      # m
    bottom_haunch_depth: 0.3      # m
    density: 2600.0               # kg/m^3

piers:                            # one per intermediate support, from the first
  - {height: 10.0, section: rc, elements: 4}   # m, base to bearing level
  - {height: 10.0, section: rc, elements: 4}

pier_sections:                    # solid rectangles, fixed at the base
  rc:
    depth: 2.0                    # m, along the track
    width: 2.5                    # m, across; start value of the lateral calibration
    elastic_modulus: 3.25e+10     # Pa, C40
    poisson_ratio: 0.2
    density: 2500.0               # kg/m^3

bearings: fixed_sliding           # fixed at each span's start, sliding at its end

secondary:                        # superimposed dead load, carried as mass
  load: 76000.0                   # N/m
  height: 0.25                    # m, its centroid above the deck top
  gravity: 9.81                   # m/s^2

track:
  eccentricity: 2.05              # m, track centre line at y = +e from the girder axis
  rail_height: 1.125              # m, rail head above the girder shear centre

modes: 40                         # kept for modal superposition

damping:
  model: modal                    # 'modal' (one ratio in every mode) or 'rayleigh'
  ratio: 0.02
  rayleigh_upper_hz: null         # Hz, upper Rayleigh anchor; null: the highest kept mode

calibration:                      # tune girder E and pier width to two frequencies
  enabled: true
  vertical_hz: 3.16               # first vertical girder frequency
  lateral_hz: 3.05                # first lateral girder frequency
