"""The solver's output series: name, unit, meaning and index axes of every signal.

``OUTPUT_SERIES`` describes each signal a passage produces per physics step (the keys of
``Results[...]``, laid out in the output row by ``OutputSchema``). A signal with axes is
an array per step; ``OutputSchema.columns()`` flattens every signal into named scalar columns,
``<signal>.<label>.<label> [unit]``, e.g. ``wheel_load.car1.ws2.left [N]``, in the order of
the solver's output row. Axes, outer to inner:

- ``car``: car1 ... carN, front to rear of the train;
- ``motor``: the LIM motors of a car, one per bogie (front, rear);
- ``span``: span1 ... spanN in running direction;
- ``direction``: lateral, vertical;
- ``point``: car-body measuring points, vertical_centre, vertical_front, vertical_rear,
  lateral_centre, lateral_front, lateral_rear (front/rear: above the bogie centre);
- ``wheelset``: ws1 ... ws4 of a car, front to rear;
- ``contact_wheelset``: the wheelsets on elastic contacts (as ``wheelset`` with
  ``contact='hertz'``, none with ``'rigid'``, so rigid rows do not carry the column);
- ``side``: left, right (facing the running direction);
- ``actuator``: the secondary actuators of a car, e.g. front_left_vertical.

Signs follow the simulator axes: x in running direction, y to the left, z up.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class OutputSeries:
    """One output signal of the solver."""

    name: str  # key of Results[...] and prefix of its columns
    unit: str  # SI unit; '-' for a ratio
    meaning: str  # one line
    axes: tuple[str, ...] = ()  # index axes of the per-step array, outer to inner

    @property
    def doc(self) -> str:
        """Meaning, unit and axes in one line."""
        axes = f" ({', '.join(self.axes)})" if self.axes else ""
        return f"{self.meaning} [{self.unit}]{axes}"


OUTPUT_SERIES: tuple[OutputSeries, ...] = (
    OutputSeries("t", "s", "time since the start of the passage"),
    OutputSeries("x_front", "m", "front axle position, x = 0 at the first abutment"),
    OutputSeries("gap", "m", "magnetic gap at the motor centre", ("car", "motor")),
    OutputSeries("gap_min", "m", "smallest magnetic gap over the motor footprint",
                 ("car", "motor")),
    OutputSeries("lim_force", "N", "LIM vertical attraction between motor and reaction plate",
                 ("car", "motor")),
    OutputSeries("deck_disp", "m", "girder midspan displacement", ("span", "direction")),
    OutputSeries("deck_acc", "m/s^2", "girder midspan acceleration", ("span", "direction")),
    OutputSeries("deck_static", "m", "quasi-static midspan displacement under the static car "
                 "loads at their current positions (same modes)", ("span", "direction")),
    OutputSeries("carbody_acc", "m/s^2", "car-body acceleration at the measuring point "
                 "(car-body centre-of-gravity height)", ("car", "point")),
    OutputSeries("wheel_load", "N", "vertical wheel-rail force P",
                 ("car", "wheelset", "side")),
    OutputSeries("lateral_force", "N", "lateral wheelset force H on the track, + to the left",
                 ("car", "wheelset")),
    OutputSeries("qp_flange", "-", "derailment factor Q/P, all of H on the flange-side wheel",
                 ("car", "wheelset")),
    OutputSeries("qp_prop", "-", "derailment factor Q/P, H shared in proportion to the wheel "
                 "loads", ("car", "wheelset")),
    OutputSeries("dpp", "-", "offload factor dP/P = (P_static - P) / P_static",
                 ("car", "wheelset", "side")),
    OutputSeries("stroke", "m", "secondary suspension stroke at the actuator",
                 ("car", "actuator")),
    OutputSeries("actuator_force", "N", "active actuator force, + pushes the car body up or "
                 "to the left", ("car", "actuator")),
    OutputSeries("lim_iters", "-", "LIM fixed-point iterations in the step"),
    OutputSeries("contact_loss", "-", "1 where the wheel has lost contact with its rail "
                 "(contacts with wheel forces of their own: 'hertz', 'creep'; its P is then 0 "
                 "and dP/P 1; 'linear': its spring is in tension)",
                 ("car", "contact_wheelset", "side")),
    OutputSeries("wheel_lateral_force", "N", "lateral force Q of the wheel on its rail, + to "
                 "the left ('creep': each wheel's own contact force; otherwise all of H on "
                 "the flange-side wheel)", ("car", "wheelset", "side")),
    OutputSeries("qp_wheel", "-", "derailment factor Q/P per wheel, abs(Q) / P of the "
                 "wheelset's worse wheel (EN 14363 Y/Q; the reward's Q/P)", ("car", "wheelset")),
    OutputSeries("wheelset_z", "m", "vertical displacement of the wheelset from its static "
                 "position (contacts with free wheelsets: 'hertz', 'creep', 'linear')",
                 ("car", "contact_wheelset")),
    OutputSeries("wheelset_roll", "rad", "roll angle of the wheelset (free wheelsets)",
                 ("car", "contact_wheelset")),
    OutputSeries("rail_z", "m", "vertical displacement of the rail mass under each wheel from "
                 "its static position (free wheelsets)", ("car", "contact_wheelset", "side")),
    OutputSeries("wheelset_y", "m", "lateral displacement of the wheelset relative to the "
                 "track at its contacts, + to the left ('creep': guided wheelsets)",
                 ("car", "guided_wheelset")),
    OutputSeries("wheelset_yaw", "rad", "yaw angle of the wheelset relative to the track "
                 "(angle of attack; 'creep': guided wheelsets)", ("car", "guided_wheelset")),
)

SERIES = {s.name: s for s in OUTPUT_SERIES}

_FIXED_LABELS = {
    "direction": ("lateral", "vertical"),
    "point": ("vertical_centre", "vertical_front", "vertical_rear", "lateral_centre",
              "lateral_front", "lateral_rear"),
    "side": ("left", "right"),
    "motor": ("front", "rear"),
}
N_DIRECTIONS = len(_FIXED_LABELS["direction"])
_NUMBERED = {"car": "car", "span": "span", "wheelset": "ws", "contact_wheelset": "ws",
             "guided_wheelset": "ws",
             "motor": "motor",
             "point": "point", "actuator": "actuator", "direction": "dir", "side": "side"}


def label_index(axis: str, label: str) -> int:
    """Position of ``label`` along a fixed-label axis (direction, point, side, motor),
    e.g. ``label_index("direction", "vertical") == 1``."""
    labels = _FIXED_LABELS[axis]
    if label not in labels:
        raise ValueError(f"{axis} label must be one of {', '.join(labels)}, got {label!r}")
    return labels.index(label)


def _slug(text: str) -> str:
    return "_".join(text.replace("bogie", "").split())


def axis_labels(axis: str, size: int, actuator_names: tuple[str, ...] = ()) -> tuple[str, ...]:
    """Labels of the ``size`` entries of ``axis`` (numbered when the car is not the
    standard one)."""
    if axis == "actuator":
        names = tuple(_slug(n) for n in actuator_names)
        if len(names) == size:
            return names
    fixed = _FIXED_LABELS.get(axis)
    if fixed is not None and len(fixed) == size:
        return fixed
    return tuple(f"{_NUMBERED[axis]}{i + 1}" for i in range(size))


@dataclass(frozen=True)
class Column:
    """One scalar column of a flattened history."""

    name: str  # '<signal>.<labels> [unit]'
    series: OutputSeries
    index: tuple[int, ...]  # index into the signal's per-step array
    offset: int  # column of the solver's output row


@dataclass(frozen=True)
class Signal:
    """Where one output series sits in the solver's output row."""

    series: OutputSeries
    offset: int  # first column
    shape: tuple[int, ...]  # per-step shape, along ``series.axes``

    @property
    def name(self) -> str:
        return self.series.name

    @property
    def size(self) -> int:
        return int(np.prod(self.shape)) if self.shape else 1

    @property
    def stop(self) -> int:
        """One past the last column."""
        return self.offset + self.size


# the kernel's Layout names two offsets after its own variables
_KERNEL_NAME = {"carbody_acc": "obs_acc", "actuator_force": "act_force"}


@dataclass(frozen=True)
class OutputSchema:
    """The solver's output row: every ``OUTPUT_SERIES`` signal with its columns, built
    once per batch from the sizes of its axes.

    ``schema["gap"]`` is the ``Signal`` (offset, shape); ``column(name, *index)`` the
    column of one element; ``view(rows, name)`` the shaped signal of rows (n, width);
    ``columns()`` the flattened history columns; ``layout`` the offsets as the compiled
    kernel takes them (``limenv.sim.kernel.Layout``). It holds only sizes and names, so
    it pickles small (the rerun writer process names its columns from it).
    """

    axis_sizes: tuple[tuple[str, int], ...]  # (axis, size) of every axis
    actuator_names: tuple[str, ...] = ()  # of one car, for the actuator labels

    @classmethod
    def build(cls, *, n_cars: int, n_motors: int, n_spans: int, n_points: int,
              n_wheelsets: int, n_actuators: int,
              actuator_names: tuple[str, ...] = (), n_contact_wheelsets: int = 0,
              n_guided_wheelsets: int = 0) -> OutputSchema:
        """The schema of a train of ``n_cars`` cars with ``n_motors`` motors,
        ``n_points`` car-body measuring points, ``n_wheelsets`` wheelsets (of which
        ``n_contact_wheelsets`` free on contacts of their own and ``n_guided_wheelsets``
        guided laterally by them) and ``n_actuators`` actuators per car over ``n_spans``
        spans."""
        sizes = {"car": n_cars, "motor": n_motors, "span": n_spans, "direction": N_DIRECTIONS,
                 "point": n_points, "wheelset": n_wheelsets, "side": len(_FIXED_LABELS["side"]),
                 "actuator": n_actuators, "contact_wheelset": n_contact_wheelsets,
                 "guided_wheelset": n_guided_wheelsets}
        return cls(tuple((k, int(n)) for k, n in sizes.items()), tuple(actuator_names))

    @classmethod
    def of_model(cls, shared, passages, n_cars: int, actuator_names: tuple[str, ...] = (),
                 contact_wheelsets: int = 0, guided_wheelsets: int = 0) -> OutputSchema:
        """The schema of a kernel model (``limenv.sim.assembly.build_kernel_model``: its
        ``SharedModel`` and ``PassageModel``) with ``contact_wheelsets`` wheelsets per car on
        contacts of their own and ``guided_wheelsets`` of them guided laterally
        (``ContactModel.wheel_contacts``, ``ContactModel.guided_wheelsets``)."""
        return cls.build(n_cars=n_cars, n_motors=shared.motor_dofs.shape[0],
                         n_spans=shared.midspan.shape[0], n_points=shared.obs_rows.shape[0],
                         n_wheelsets=shared.ws_iface.shape[0],
                         n_actuators=passages.B_act.shape[2], actuator_names=actuator_names,
                         n_contact_wheelsets=contact_wheelsets,
                         n_guided_wheelsets=guided_wheelsets)

    @cached_property
    def signals(self) -> dict[str, Signal]:
        """Signal name -> ``Signal``, in output-row order."""
        sizes = dict(self.axis_sizes)
        out = {}
        pos = 0
        for series in OUTPUT_SERIES:
            sig = Signal(series, pos, tuple(sizes[a] for a in series.axes))
            out[series.name] = sig
            pos = sig.stop
        return out

    @property
    def width(self) -> int:
        """Columns of an output row."""
        return self.signals[OUTPUT_SERIES[-1].name].stop

    def __getitem__(self, name: str) -> Signal:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no output signal {name!r}; the signals: "
                           f"{', '.join(self.signals)}") from None

    def size(self, axis: str) -> int:
        """Entries along ``axis`` (see the module docstring)."""
        return dict(self.axis_sizes)[axis]

    def column(self, name: str, *index: int) -> int:
        """Column of element ``index`` (along the signal's axes) of signal ``name``."""
        sig = self[name]
        if len(index) != len(sig.shape):
            raise ValueError(f"signal {name!r} has axes {sig.series.axes}, got index {index}")
        return sig.offset + (int(np.ravel_multi_index(index, sig.shape)) if index else 0)

    def view(self, rows: np.ndarray, name: str) -> np.ndarray:
        """Signal ``name`` of ``rows`` (n, width) as an (n, *shape) view."""
        sig = self[name]
        return rows[:, sig.offset:sig.stop].reshape((rows.shape[0],) + sig.shape)

    @cached_property
    def layout(self):
        """The column offsets as the compiled kernel takes them."""
        from limenv.sim.kernel import Layout

        offsets = {_KERNEL_NAME.get(n, n): s.offset for n, s in self.signals.items()}
        return Layout(width=self.width, **offsets)

    def columns(self) -> list[Column]:
        """Every signal as scalar columns, in output-row order."""
        out = []
        for name, sig in self.signals.items():
            series = sig.series
            labels = [axis_labels(a, n, self.actuator_names)
                      for a, n in zip(series.axes, sig.shape, strict=True)]
            for flat, index in enumerate(np.ndindex(*sig.shape)):
                parts = [name, *(labels[k][i] for k, i in enumerate(index))]
                out.append(Column(f"{'.'.join(parts)} [{series.unit}]", series, tuple(index),
                                  sig.offset + flat))
        return out
