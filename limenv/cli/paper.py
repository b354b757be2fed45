"""``limenv paper``: the paper's passive case through the environment with zero action."""

from __future__ import annotations

import numpy as np

from limenv.cli._output import print_json
from limenv.cli._track import add_track_arguments
from limenv.paper import (
    LOADS,
    PAPER_BAND,
    PAPER_CONTACT,
    PAPER_PRESET,
    PAPER_SEEDS,
    PAPER_SHORT_WAVE,
    PaperCase,
    check_out_dir,
    default_out_dir,
    format_table,
    history_name,
    run_grid_keeping,
    table,
    write_figures,
    write_outputs,
)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "paper", help="reproduce the paper's Tables 2 and 3 and Figs. 12, 13, 16, 17",
        description="Run the paper's passive case (4-car LIM train, 3-span bridge) at every "
                    "speed and load case through gym.make('LimBridge-v0') with zero action, "
                    "print the maxima next to the paper's values and the allowances, and "
                    "write CSV, JSON and PNG files.")
    p.add_argument("--speeds", type=float, nargs=3, default=(50.0, 90.0, 5.0),
                   metavar=("FIRST", "LAST", "STEP"), help="speed grid in km/h (default 50 90 5)")
    p.add_argument("--loads", nargs="+", default=list(LOADS), choices=LOADS,
                   help="load cases (default AW2 AW0)")
    add_track_arguments(p, band=PAPER_BAND, short_wave=PAPER_SHORT_WAVE,
                        contact=PAPER_CONTACT)
    p.add_argument("--seeds", type=int, nargs="+", default=list(PAPER_SEEDS), metavar="SEED",
                   help="irregularity seeds; each maximum is the mean and range over them "
                        "(default 1 2 ... 10)")
    p.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--out", default=None, help="output folder (default logs/paper)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--rerun", metavar="PATH", default=None,
                   help="also write a rerun recording of the 70 km/h AW2 passage")
    p.add_argument("--history", metavar="DIR", default=None,
                   help="also write every passage's time histories to DIR, one Parquet file "
                        "per passage (passage_<load>_<speed>kmh.parquet)")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    p.set_defaults(func=run)


def speed_grid(first: float, last: float, step: float) -> tuple[float, ...]:
    if step <= 0.0:
        raise ValueError(f"speeds STEP must be > 0, got {step!r}")
    if last < first:
        raise ValueError(f"speeds LAST must be >= FIRST, got {first!r} .. {last!r}")
    n = int(np.floor((last - first) / step + 1e-9)) + 1
    return tuple(round(first + i * step, 9) for i in range(n))


def run(args) -> int:
    case = PaperCase(speeds_kmh=speed_grid(*args.speeds), loads=tuple(args.loads),
                     irregularity=args.irregularity, seeds=tuple(args.seeds),
                     workers=args.workers, band=tuple(args.band), short_wave=args.short_wave,
                     contact=args.contact)
    out_dir = check_out_dir(args.out) if args.out else default_out_dir()
    if args.history:
        from limenv.sim.history import check_history_path

        history_dir = check_out_dir(args.history)
        history_dir.mkdir(parents=True, exist_ok=True)
        check_history_path(history_dir / "passage.parquet")
    design = 70.0 if 70.0 in case.speeds_kmh else case.speeds_kmh[len(case.speeds_kmh) // 2]
    keep = (design, case.loads[0], case.seeds[0]) if not args.no_figures or args.rerun else None
    rows, history = run_grid_keeping(case, keep, progress=not args.json,
                                     history_dir=args.history)
    tab = table(rows)
    paths = write_outputs(rows, tab, out_dir)
    if args.history:
        paths += [history_dir / history_name(r["speed_kmh"], r["load"], r["seed"])
                  for r in rows]
    if not args.no_figures:
        try:
            paths += write_figures(rows, history, out_dir)
        except ImportError:
            print("figures skipped: matplotlib is not installed (pip install 'limenv[figures]')")
    if args.rerun:
        from limenv.logging import record_results

        record_results(history, args.rerun)
        paths.append(args.rerun)
    if args.json:
        print_json({"preset": PAPER_PRESET, "contact": case.contact, "table": tab,
                    "files": [str(p) for p in paths]})
        return 0
    print(f"\nLIM train on the 3-span bridge, irregularity {case.irregularity} (seeds "
          f"{_seeds_text(case.seeds)}), band {case.band[0]:g}-{case.band[1]:g} m, short waves "
          f"{case.short_wave}, contact {case.contact} (preset {PAPER_PRESET}), speeds "
          f"{case.speeds_kmh[0]:g}-"
          f"{case.speeds_kmh[-1]:g} km/h, "
          "maxima over the speeds:")
    print(format_table(tab))
    print("written: " + ", ".join(str(p) for p in paths))
    return 0


def _seeds_text(seeds: tuple[int, ...]) -> str:
    if len(seeds) > 2 and list(seeds) == list(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(map(str, seeds))
