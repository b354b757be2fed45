"""The admissibility rule of agents.tune --task against passages run one by one."""

from agents.controllers import Passive, Skyhook
from agents.rollout import make_env, passage
from agents.tune import search
from limenv.env.tasks import ROBUSTNESS

SHORT = {"task": "nominal", "run_in": 5.0, "run_out": 1.0, "n_modes": 4}
SEED, SPEED = 30000, 90.0
GRID = (0.0, 30e3, 330e3)


def test_admissible_settings_beat_passive_on_every_robust_passage_and_win():
    table, best = search(SHORT, "skyhook", seeds=(SEED,), speeds=(SPEED,), loads=("AW0",),
                         workers=1, gain_margin=1.0, admissibility=True,
                         stages=(("c_vertical", GRID),), start={"c_lateral": 0.0})
    robust = make_env({**SHORT, **ROBUSTNESS, "control": "suspension"}, SPEED, "AW2")
    passive = passage(robust, Passive.for_env(robust), SEED)["return"]
    for row in table:
        r = passage(robust, Skyhook.for_env(robust, c_vertical=row["c_vertical"],
                                            c_lateral=0.0), SEED)
        bad = int(r["terminated"] or r["return"] < passive)
        assert row["robust_below_passive"] == bad, row
        assert row["admissible"] == 1 - bad
    nominal = make_env({**SHORT, "control": "suspension"}, SPEED, "AW0")
    returns = {g: passage(nominal, Skyhook.for_env(nominal, c_vertical=g, c_lateral=0.0),
                          SEED)["return"] for g in GRID}
    assert [row["return"] for row in table] == [returns[g] for g in GRID]
    ok = [row for row in table if row["admissible"]]
    assert best["c_vertical"] == max(ok, key=lambda r: r["return"])["c_vertical"]
    assert table[0]["admissible"] == 1  # the gains off are passive: never below it
