"""``limenv simulate``: one passive passage and its maxima."""

from __future__ import annotations

import sys

from limenv.cli._output import print_json
from limenv.cli._scenario import add_scenario_arguments, scenario_arguments
from limenv.sim.passage import PAPER_TABLE, run_passage, scenario_from, summary_row
from limenv.sim.presets import PRESETS
from limenv.sim.simulator import SimulationError

EXIT_STOPPED = 3  # the passage stopped on a physical failure; the outputs cover it to the stop
EXIT_STATUS_TEXT = (
    "exit status: 0 the passage ran to its end; 2 a bad option or scenario (refused before "
    "any simulation, nothing written); 3 the passage stopped on a physical failure (motor "
    "struck the reaction plate, wheel-rail contact or LIM iteration did not converge, "
    "non-finite state): one line on stderr says which and when, and the maxima, the JSON "
    "(its 'solver_status' and 'stopped'), --history and --rerun cover the passage up to the stop.")


def register(subparsers) -> None:
    p = subparsers.add_parser("simulate", help="one passage of the train, its maxima",
                              description="Simulate one passive passage of the train over "
                                          "the bridge and print its maxima and indices.",
                              epilog=EXIT_STATUS_TEXT)
    add_scenario_arguments(p)  # --preset and one option per scenario field
    p.add_argument("--profile", metavar="PATH.csv", default=None,
                   help="measured irregularity profile (CSV, see limenv.track.profile) "
                        "instead of a spectrum; seeds do not change it")
    p.add_argument("--modes", type=int, default=None,
                   help="bridge modes: the first N of the structure (default: the preset's, "
                        "40; at least 4, the first vertical one); modes without amplitude on "
                        "the track line are dropped (31 of 40 remain; `limenv bridge` lists "
                        "them)")
    p.add_argument("--seed", type=int, default=1, help="irregularity seed (default 1)")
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
    """The scenario of the options: the preset's, with the fields the options give."""
    if args.profile is not None and args.irregularity is not None:
        raise ValueError("give --irregularity (a spectrum) or --profile (a file), not both")
    base = PRESETS[args.preset]
    fields = scenario_arguments(args, base)
    if args.profile is not None:
        fields["irregularity"] = args.profile
    if args.modes is not None:
        fields["n_modes"] = args.modes
    return scenario_from(base, **fields)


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
    row = summary_row(results, args.seed, preset=args.preset)
    if args.history:
        results.write_history(args.history, rate_hz=args.history_rate, seed=args.seed,
                              preset=args.preset)
        row["history"] = args.history
    if args.rerun:
        from limenv.logging import record_results

        record_results(results, args.rerun)
        row["rerun"] = args.rerun
    if args.json:
        print_json(row)
    else:
        _print_table(scenario, results, row, args)
    if stopped is not None:
        print(f"limenv simulate: {stopped} (the outputs cover the passage up to the stop)",
              file=sys.stderr)
        return EXIT_STOPPED
    return 0


def _print_table(scenario, results, row, args) -> None:
    column = 0 if scenario.load == "AW2" else 1
    print(f"passage at {scenario.speed_kmh:g} km/h, {scenario.load}, {scenario.n_cars} cars, "
          f"irregularity {_irregularity_text(scenario, args.seed)}, band "
          f"{_band_text(scenario)}, short waves {scenario.short_wave}, "
          f"contact {scenario.contact}, preset {args.preset}, "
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
