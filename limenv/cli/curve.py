"""``limenv curve``: Q/P, dP/P, car-body lateral acceleration and deck lateral displacement
against speed on the curved viaduct, for several radii and cant deficiencies
(limenv.curving)."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

from limenv.cli._output import print_json
from limenv.curving import DEFICIENCIES_MM, MAX_CANT_MM, RADII, SPEEDS_KMH


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "curve", help="Q/P, dP/P and lateral accelerations against speed on the curved "
                      "viaduct (PAPER_CASE_CURVED) at several radii and cant deficiencies",
        description="Run PAPER_CASE_CURVED (the paper's three spans on one curve, creep "
                    "contact) at every radius, cant deficiency and speed, the cant set to "
                    "leave that deficiency (cases needing a cant outside 0..--max-cant are "
                    "listed, not run), and print the maxima per passage.")
    p.add_argument("--radius", type=float, nargs="+", default=list(RADII),
                   help="curve radii [m] (default 150 300 600)")
    p.add_argument("--deficiency", type=float, nargs="+", default=list(DEFICIENCIES_MM),
                   help="cant deficiencies [mm] (default 0 65 110)")
    p.add_argument("--speeds", type=float, nargs="+", default=list(SPEEDS_KMH),
                   help="speeds [km/h] (default 30 40 ... 100)")
    p.add_argument("--max-cant", type=float, default=MAX_CANT_MM,
                   help="largest cant to run [mm] (default 120, the metros' design limit)")
    p.add_argument("--cars", type=int, default=1, help="cars of the train (default 1)")
    p.add_argument("--load", choices=("AW0", "AW2"), default="AW2",
                   help="load case (default AW2)")
    p.add_argument("--seed", type=int, default=1, help="irregularity seed (default 1)")
    p.add_argument("--csv", type=Path, help="write the rows to this CSV file")
    p.add_argument("--figure", type=Path, help="write the figure to this PNG file")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def _check_out(path: Path | None, option: str, suffix: str) -> None:
    if path is None:
        return
    if path.suffix.lower() != suffix:
        raise ValueError(f"{option} must name a {suffix} file, got {str(path)!r}")
    if not path.parent.is_dir():
        raise ValueError(f"{option}: the folder {str(path.parent)!r} does not exist")


def run(args) -> int:
    from limenv.curving import curve_cases, run_cases, write_figure

    _check_out(args.csv, "--csv", ".csv")
    _check_out(args.figure, "--figure", ".png")
    cases = curve_cases(args.radius, args.deficiency, args.speeds, args.max_cant)

    def progress(k, n, row):
        if not args.json:
            print(f"\r{k}/{n} passages", end="", file=sys.stderr, flush=True)

    rows = run_cases(cases, seed=args.seed, progress=progress, n_cars=args.cars,
                     load=args.load)
    if not args.json:
        print(file=sys.stderr)
    if args.csv is not None:
        names = list(dict.fromkeys(k for r in rows for k in r))
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=names)
            w.writeheader()
            w.writerows(rows)
    if args.figure is not None:
        write_figure(rows, args.figure)
    if args.json:
        print_json({"preset": "paper_case_curved", "load": args.load, "cars": args.cars,
                    "seed": args.seed, "rows": rows})
        return 0
    head = ("R [m]", "I [mm]", "V [km/h]", "cant [mm]", "Y/Q", "Y/Q 2m", "dP/P",
            "a_lat [m/s2]", "deck y [mm]")
    print("  ".join(f"{h:>12}" for h in head))
    for r in rows:
        cells = [f"{r['radius_m']:12.0f}", f"{r['deficiency_mm']:12.0f}",
                 f"{r['speed_kmh']:12.0f}", f"{r['cant_mm']:12.1f}"]
        if r["run"]:
            cells += [f"{r['qp_wheel']:12.3f}", f"{r['qp_2m']:12.3f}", f"{r['dpp']:12.3f}",
                      f"{r['carbody_lateral_acc']:12.3f}",
                      f"{1e3 * r['deck_lateral_disp']:12.3f}"]
        else:
            cells += [f"{'(cant out of range)':>12}"]
        print("  ".join(cells))
    return 0
