"""``limenv simulate``: one passive passage and its maxima."""

from __future__ import annotations

import sys

from limenv.cli._output import print_json
from limenv.cli._track import add_track_arguments
from limenv.sim.config import DEFAULT_SPECTRUM
from limenv.sim.passage import PAPER_TABLE, run_passage, scenario_from, summary_row
from limenv.sim.simulator import SimulationError
from limenv.vehicle import LOAD_CASES

EXIT_STOPPED = 3  # the passage stopped on a physical failure; the outputs cover it to the stop
EXIT_STATUS_TEXT = (
    "exit status: 0 the passage ran to its end; 2 a bad option or scenario (refused before "
    "any simulation, nothing written); 3 the passage stopped on a physical failure (motor "
    "struck the reaction plate, wheel-rail contact or LIM iteration did not converge, "
    "non-finite state): one line on stderr says which and when, and the maxima, the JSON "
    "(its 'status' and 'stopped'), --history and --rerun cover the passage up to the stop.")


def register(subparsers) -> None:
    p = subparsers.add_parser("simulate", help="one passage of the train, its maxima",
                              description="Simulate one passive passage of the train over "
                                          "the bridge and print its maxima and indices.",
                              epilog=EXIT_STATUS_TEXT)
    p.add_argument("--speed", type=float, default=70.0, help="train speed in km/h (default 70)")
    p.add_argument("--load", default="AW2", choices=LOAD_CASES, help="load case (default AW2)")
    add_track_arguments(p, spectrum_default=None, band=None,
                        profile="measured irregularity profile (CSV, see "
                                "limenv.track.profile) instead of a spectrum; seeds do not "
                                "change it")
    p.add_argument("--seed", type=int, default=1, help="irregularity seed (default 1)")
    p.add_argument("--cars", type=int, default=4, help="cars in the train (default 4)")
    p.add_argument("--modes", type=int, default=40,
                   help="bridge modes: the first N of the structure (default 40, at least 4, "
                        "the first vertical one); modes without amplitude on the track line "
                        "are dropped (31 of 40 remain; `limenv bridge` lists them)")
    p.add_argument("--dt", type=float, default=1e-3, help="time step in s (default 0.001)")
    p.add_argument("--run-in", type=float, default=None, help="run-in length in m")
    p.add_argument("--run-out", type=float, default=None, help="run-out length in m")
    p.add_argument("--rerun", metavar="PATH", default=None,
                   help="also write a rerun recording of the passage to PATH")
    p.add_argument("--history", metavar="PATH", default=None,
                   help="write every output series of the passage to PATH: Parquet when PATH "
                        "ends in .parquet, CSV when it ends in .csv (columns and units: "
                        "README, file metadata); checked writable before the passage runs")
    p.add_argument("--history-rate", metavar="HZ", type=float, default=None,
                   help="history rows per second (default: every physics step); must divide "
                        "1/dt")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def scenario_of(args):
    if args.profile is not None and args.irregularity is not None:
        raise ValueError("give --irregularity (a spectrum) or --profile (a file), not both")
    irregularity = args.profile or args.irregularity or DEFAULT_SPECTRUM
    fields = dict(speed_kmh=args.speed, load=args.load, irregularity=irregularity,
                  n_cars=args.cars, n_modes=args.modes, dt=args.dt,
                  band=None if args.band is None else tuple(args.band),
                  short_wave=args.short_wave, contact=args.contact)
    if args.run_in is not None:
        fields["run_in"] = args.run_in
    if args.run_out is not None:
        fields["run_out"] = args.run_out
    return scenario_from(**fields)


def run(args) -> int:
    scenario = scenario_of(args)  # validates before any work
    if args.history:
        from limenv.sim.history import check_history_path, history_stride

        check_history_path(args.history, "--history")
        history_stride(scenario.dt, args.history_rate)
    elif args.history_rate is not None:
        raise ValueError("--history-rate needs --history PATH")
    stopped = None
    try:
        results = run_passage(scenario, args.seed)
    except SimulationError as exc:  # keep what ran: maxima, history and recording to the stop
        results, stopped = exc.results, str(exc)
    row = summary_row(results, args.seed)
    row["status"] = int(results.status)
    if args.history:
        results.write_history(args.history, rate_hz=args.history_rate, seed=args.seed)
        row["history"] = args.history
    if args.rerun:
        from limenv.logging import record_results

        record_results(results, args.rerun)
        row["rerun"] = args.rerun
    if args.json:
        print_json(row)
    else:
        _print_table(scenario, results, row, args.seed)
    if stopped is not None:
        print(f"limenv simulate: {stopped} (the outputs cover the passage up to the stop)",
              file=sys.stderr)
        return EXIT_STOPPED
    return 0


def _print_table(scenario, results, row, seed) -> None:
    column = 0 if scenario.load == "AW2" else 1
    print(f"passage at {scenario.speed_kmh:g} km/h, {scenario.load}, {scenario.n_cars} cars, "
          f"irregularity {_irregularity_text(scenario, seed)}, band "
          f"{_band_text(scenario)}, short waves {scenario.short_wave}, "
          f"contact {scenario.contact}, "
          f"{scenario.bridge.n_modes} modes ({len(results.passage.kept_mode_numbers)} on the "
          f"track line), dt {scenario.dt:g} s")
    print(f"{'quantity':40s} {'raw':>10s} {'filtered':>10s} {'paper max':>10s} "
          f"{'allowance':>10s}")
    for key, (aw2, aw0, allow) in PAPER_TABLE.items():
        paper = (aw2, aw0)[column]
        allow_s = f"{allow:10.3g}" if allow is not None else f"{'-':>10s}"
        filtered = row.get(f"{key}_filtered")
        filtered_s = f"{filtered:10.4g}" if filtered is not None else f"{'-':>10s}"
        print(f"{key:40s} {row[key]:10.4g} {filtered_s} {paper:10.4g} {allow_s}")
    print("allowances apply to the filtered values (EN 14363, EN 1990 A2); the paper's "
          "values are raw peaks")
    for key in ("sperling_vertical", "sperling_lateral", "iso2631_vertical_ms2",
                "iso2631_lateral_ms2", "lateral_wheelset_force_kN", "prudhomme_limit_kN",
                "derailment_factor_proportional", "gap_min_mm", "gap_max_mm"):
        print(f"{key:40s} {row[key]:10.4g}")


def _band_text(scenario) -> str:
    if scenario.band is None and scenario.profile is not None:
        return "unfiltered"
    lo, hi = scenario.spectrum_band
    return f"{lo:g}-{hi:g} m"


def _irregularity_text(scenario, seed) -> str:
    p = scenario.profile
    if p is None:
        return f"{scenario.irregularity} (seed {seed})"
    return f"profile {p.name} (sha256 {p.content_hash[:12]}...)"
