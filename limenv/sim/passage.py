"""One passage from a flat description: what ``limenv simulate`` and the sweeps run."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from limenv.sim.config import Scenario
from limenv.sim.kernel import STATUS_OK
from limenv.sim.results import Results
from limenv.sim.simulator import STATUS_TEXT, Simulator

# Paper Tables 2 and 3: quantity -> (AW2 value, AW0 value, allowance or None).
PAPER_TABLE = {
    "deck_vertical_displacement_mm": (4.11, 2.69, 15.0),
    "deck_lateral_displacement_mm": (0.04, 0.039, 0.15),
    "deck_vertical_acceleration_cms2": (33.69, 26.98, 500.0),
    "deck_lateral_acceleration_cms2": (10.42, 10.42, None),
    "carbody_vertical_acceleration_cms2": (35.78, 34.78, 200.0),
    "carbody_lateral_acceleration_cms2": (27.56, 28.25, 150.0),
    "derailment_factor": (0.092, 0.130, 0.80),
    "offload_factor": (0.280, 0.409, 0.60),
}


def scenario_from(base: Scenario | None = None, **fields: Any) -> Scenario:
    """A scenario with the given top-level fields (``n_modes`` goes to the bridge)."""
    base = base if base is not None else Scenario()
    n_modes = fields.pop("n_modes", None)
    if n_modes is not None:
        fields["bridge"] = replace(fields.get("bridge", base.bridge), n_modes=n_modes)
    unknown = sorted(set(fields) - set(Scenario.__dataclass_fields__))
    if unknown:
        raise ValueError(f"unknown scenario field(s): {', '.join(unknown)}")
    return replace(base, **fields)


def run_passage(scenario: Scenario, seed: int | None) -> Results:
    """Simulate one passive passage (irregularity drawn from ``default_rng(seed)``)."""
    return Simulator(scenario).run(seed=seed)


def summary_row(results: Results, seed: int | None,
                preset: str | None = None) -> dict[str, Any]:
    """Scenario parameters, the paper's maxima and the comfort/safety indices, flat.

    A measured profile is recorded by its file name (``irregularity``) and content hash
    (``profile_sha256``); its ``seed`` is None, as seeds do not change it. ``stopped`` is
    None for a complete passage, else why it stopped (its maxima are then over the part
    that ran; NaN for quantities taken on the bridge when the train never reached it), and
    ``solver_status`` the solver's status code (0: ran to its end).
    ``preset``, when given, is the preset the scenario started from (``limenv.sim.presets``).
    """
    s = results.scenario
    profile = s.profile
    row: dict[str, Any] = {
        "speed_kmh": s.speed_kmh, "load": s.load, "n_cars": s.n_cars,
        "irregularity": s.irregularity_label, "short_wave": s.short_wave,
        "contact": s.contact, **({} if preset is None else {"preset": preset}),
        "seed": seed if profile is None else None,
        "n_modes": s.bridge.n_modes, "n_spans": s.bridge.n_spans, "dt": s.dt,
        "stopped": None if results.status == STATUS_OK else STATUS_TEXT[results.status],
        "solver_status": int(results.status),
    }
    if profile is not None:
        row["profile_sha256"] = profile.content_hash
    row.update(results.paper_maxima())
    row.update(results.extra_indices())
    row.update(results.filtered_indices())
    return row
