"""Running-safety indices from wheelset forces: Q/P, dP/P and the Prud'homme limit.

Sign convention (docs/MODEL.md "Wheel-rail forces and indices"): ``H`` is the
lateral force a wheelset exerts on the track [N], positive towards +y (to the
LEFT of the running direction); ``P_left``, ``P_right`` are the vertical wheel
loads on the rails [N], positive in compression (a wheel pressing down).
All functions broadcast their inputs (typically time histories of shape
(n_steps, n_wheelsets)) and return an array of the broadcast shape.
"""

from __future__ import annotations

import numpy as np

from limenv import validation as v
from limenv.metrics._arrays import broadcast, finite_array, positive_array

SPLITS = ("flange", "proportional")

PRUDHOMME_COEFFICIENT = 0.85  # H <= 0.85 (10 kN + P0/3) (docs/REFERENCE-DATA.md section 4)
PRUDHOMME_CONSTANT = 10.0e3  # [N]
PRUDHOMME_AXLE_FRACTION = 1.0 / 3.0  # [-]


def _ratio(numerator: np.ndarray, load: np.ndarray) -> np.ndarray:
    # A wheel (or wheelset) without compressive load has no margin left: report inf.
    safe = np.where(load > 0.0, load, 1.0)
    return np.where(load > 0.0, numerator / safe, np.inf)


def derailment_factor(H, P_left, P_right, split: str = "flange") -> np.ndarray:
    """Derailment factor Q/P of each wheelset [-].

    ``H`` [N]: lateral wheelset-on-track force, +y = left; ``P_left``, ``P_right`` [N]:
    vertical wheel loads. ``split`` says how ``H`` is shared between the wheels
    (docs/REFERENCE-DATA.md section 6):

    * 'flange' (default, conservative): all of ``H`` on the wheel towards which
      the wheelset pushes, whose flange bears on its rail: the left wheel for
      H > 0, the right wheel for H < 0; Q/P = |H| / P_flange.
    * 'proportional': Q_i = H P_i / (P_L + P_R), the same Q_i/P_i on both
      wheels, Q/P = |H| / (P_L + P_R). For equal loads it is half the flange value.

    Where the bearing load is <= 0 (wheel lift) the result is ``inf``.
    """
    split = v.one_of("split", split, SPLITS)
    H, P_left, P_right = broadcast(H=finite_array("H", H),
                                   P_left=finite_array("P_left", P_left),
                                   P_right=finite_array("P_right", P_right))
    if split == "flange":
        load = np.where(H >= 0.0, P_left, P_right)
    else:
        load = P_left + P_right
    return _ratio(np.abs(H), load)


def wheel_derailment_factor(Q, P) -> np.ndarray:
    """Derailment factor of each wheel from its own lateral force [-]: |Q| / P.

    ``Q`` [N]: the wheel's lateral force on its rail; ``P`` [N]: its vertical load (same
    shape). EN 14363 evaluates Y/Q (here Q/P) per wheel; where P <= 0 (wheel lift) the
    result is ``inf``.
    """
    Q, P = broadcast(Q=finite_array("Q", Q), P=finite_array("P", P))
    return _ratio(np.abs(Q), P)


def offload_factor(P, P_static) -> np.ndarray:
    """Wheel offload factor dP/P = (P_static - P) / P_static per wheel [-].

    ``P`` [N]: dynamic wheel load(s); ``P_static`` [N] (> 0): the static load of the
    same wheel, including the LIM attraction share (docs/MODEL.md). Positive values
    mean unloading; report the maximum over wheels and time.
    """
    P = finite_array("P", P)
    P_static = positive_array("P_static", P_static)
    P, P_static = broadcast(P=P, P_static=P_static)
    return (P_static - P) / P_static


def wheelset_offload_factor(P_left, P_right) -> np.ndarray:
    """Per-wheelset offload factor |P_L - P_R| / (P_L + P_R) [-] (docs/REFERENCE-DATA.md section 4).

    Equals dP / P_mean with dP = |P_L - P_R| / 2 and P_mean = (P_L + P_R) / 2; ``inf``
    where P_L + P_R <= 0.
    """
    P_left, P_right = broadcast(P_left=finite_array("P_left", P_left),
                                P_right=finite_array("P_right", P_right))
    return _ratio(np.abs(P_left - P_right), P_left + P_right)


def prudhomme_limit(P0_axle) -> np.ndarray | float:
    """Prud'homme limit of the lateral wheelset force, 0.85 (10 kN + P0/3) [N].

    ``P0_axle`` [N] (> 0): static axle load (the weight on one wheelset, both wheels).
    """
    P0 = positive_array("P0_axle", P0_axle)
    limit = PRUDHOMME_COEFFICIENT * (PRUDHOMME_CONSTANT + PRUDHOMME_AXLE_FRACTION * P0)
    return float(limit) if limit.ndim == 0 else limit


def prudhomme_ratio(H, P0_axle) -> np.ndarray:
    """|H| / Prud'homme limit [-] (<= 1 passes); ``H`` [N], ``P0_axle`` [N], broadcast."""
    H = finite_array("H", H)
    limit = np.asarray(prudhomme_limit(P0_axle))
    H, limit = broadcast(H=H, P0_axle=limit)
    return np.abs(H) / limit
