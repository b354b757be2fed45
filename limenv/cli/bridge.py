"""``limenv bridge``: section properties, calibration and modes of the bridge model.

Prints the girder section properties, the mass per length, the calibration knobs
and the first modes (12 by default) with their type label. ``--json`` prints the
same as one JSON object with the keys

- ``section``: ``area_m2``, ``I_y_m4`` (vertical bending), ``I_z_m4`` (lateral
  bending), ``J_m4`` (Bredt torsion constant), ``centroid_z_m`` and
  ``shear_centre_z_m`` (heights above the girder bottom);
- ``mass_per_length_kg_m``: ``girder``, ``secondary``, ``total``;
- ``calibration``: ``girder_elastic_modulus_Pa`` and ``pier_width_m`` (the two
  knobs), ``target_vertical_hz``, ``target_lateral_hz``, ``calibrated``;
- ``modes``: list of ``{index, frequency_hz, label, on_track_line}``, label one of
  longitudinal / lateral / vertical / torsion / pier (largest kinetic-energy share),
  ``on_track_line`` whether the mode moves the track line (the solver drops the others);
- ``damping_ratio`` (per listed mode), ``n_modes`` (the first modes of the structure in
  the model, 40), ``n_track_line_modes`` (those of them the solver keeps, 31),
  ``n_free_dofs``, ``n_spans``, ``span_length_m``, ``length_m``,
  ``track_eccentricity_m``, ``rail_height_m``.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from limenv.bridge import BridgeConfig
from limenv.bridge.source import bridge_model, resolve_bridge
from limenv.cli._output import print_json
from limenv.validation import integer


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "bridge", help="bridge section properties, calibration, modes",
        description=__doc__.splitlines()[0] + " The mode numbers are the ones "
        "n_modes counts and the observation labels use; modes without amplitude on the "
        "track line (longitudinal, pier) are marked: the solver drops them.")
    parser.add_argument("--bridge", metavar="PATH", default=None,
                        help="bridge file (YAML), modes file (.npz, .csv; docs/BRIDGES.md "
                             "\"Your own bridge\") or shipped name (default: the paper's "
                             "bridge, 'paper')")
    parser.add_argument("--modes", type=int, default=12, help="number of modes to list (12)")
    parser.add_argument("--elements-per-span", type=int, default=None,
                        help="girder elements per span (default: the bridge's, "
                             f"{BridgeConfig.elements_per_span} in the paper's)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    integer("--modes", args.modes, 1)
    cfg = BridgeConfig() if args.bridge is None else resolve_bridge("--bridge", args.bridge)
    if args.elements_per_span is not None:
        if not isinstance(cfg, BridgeConfig):
            raise ValueError("--elements-per-span applies to bridge files, not to imported "
                             "modes (their stations fix the elements)")
        cfg = replace(cfg, elements_per_span=integer("--elements-per-span",
                                                     args.elements_per_span, 1))
    model = bridge_model(cfg)
    summary = model.summary(args.modes)
    if args.json:
        print_json(summary)
        return 0
    if "section" not in summary:  # imported modes
        print(f"Bridge: {summary['n_spans']} x {summary['span_length_m']:.1f} m spans from "
              f"imported modes ({summary['calibration'].get('imported', '')}), "
              f"{summary['n_modes']} modes, {summary['n_track_line_modes']} of them on the "
              f"track line (kept by the solver)")
        _print_modes(summary)
        return 0
    s, m, c = summary["section"], summary["mass_per_length_kg_m"], summary["calibration"]
    print(f"Bridge: {summary['n_spans']} x {summary['span_length_m']:.1f} m simply supported "
          f"spans, {summary['n_free_dofs']} DOF, {summary['n_modes']} modes in the model, "
          f"{summary['n_track_line_modes']} of them on the track line (kept by the solver)")
    print("Girder section (thin-walled single-cell box):")
    print(f"  A   = {s['area_m2']:.4f} m^2")
    print(f"  I_y = {s['I_y_m4']:.4f} m^4   (vertical bending)")
    print(f"  I_z = {s['I_z_m4']:.4f} m^4   (lateral bending)")
    print(f"  J   = {s['J_m4']:.4f} m^4   (Bredt)")
    print(f"  centroid {s['centroid_z_m']:.3f} m, shear centre {s['shear_centre_z_m']:.3f} m "
          "above the girder bottom")
    print(f"Mass per length: girder {m['girder'] / 1e3:.2f} t/m + secondary "
          f"{m['secondary'] / 1e3:.2f} t/m = {m['total'] / 1e3:.2f} t/m")
    state = "calibrated" if c["calibrated"] else "as configured"
    print(f"Calibration knobs ({state}):")
    print(f"  girder E   = {c['girder_elastic_modulus_Pa'] / 1e9:.3f} GPa  "
          f"(first vertical -> {c['target_vertical_hz']} Hz)")
    print(f"  pier width = {c['pier_width_m']:.4f} m    "
          f"(first lateral  -> {c['target_lateral_hz']} Hz)")
    _print_modes(summary)
    return 0


def _print_modes(summary: dict) -> None:
    print("Modes:")
    print("    #  f [Hz]   type          track line")
    for mode in summary["modes"]:
        track = "yes" if mode["on_track_line"] else "no (dropped)"
        print(f"  {mode['index']:3d}  {mode['frequency_hz']:7.3f}  {mode['label']:12s}  {track}")
