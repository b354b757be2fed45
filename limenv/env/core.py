"""``LimBridge-v0``: active control of a LIM metro train crossing an elevated bridge."""

from __future__ import annotations

import inspect
import os

import numpy as np
from gymnasium import Env, spaces

from limenv import validation as v
from limenv.env._kernels import FIELDS, TRACE_STEPS
from limenv.env.config import EnvConfig, config_signature
from limenv.env.engine import STEP_BEFORE_RESET, PassageBatch, ResetNeeded
from limenv.env.observation import OBS_BOUND
from limenv.env.trace import StepTrace
from limenv.sim import Results
from limenv.sim.outputs import label_index


def check_actions(action, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` as a fresh float64 C array of shape ``shape``, viewed as rows
    (-1, shape[-1]) (``PassageBatch.step`` then clips it in place and rejects NaN/inf).

    Raises ValueError for a wrong shape, ``ArgumentTypeError`` (a TypeError and a
    ValueError) for entries that are not real numbers (strings, bools, None, complex)."""
    try:
        a = np.asarray(action)
    except (TypeError, ValueError):  # ragged nested sequences
        a = None
    if a is None or a.dtype.kind not in "fiu":
        raise v.ArgumentTypeError(f"action must be an array of floats of shape {shape}, "
                                  f"got {action!r}")
    a = np.array(a, dtype=np.float64, order="C")  # always a copy
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {a.shape}")
    return a.reshape(-1, shape[-1])


# The flat info keys (nested dicts as ``<key>/<sub>``) and the evaluation column (FIELDS)
# each reads; the speed comes from the passage.
INFO_FIELDS = {
    "reward_carbody_acc": "carbody_acc", "reward_gap": "gap", "reward_qp": "qp",
    "reward_effort": "effort", "reward_failure": "failure",
    "cost": "cost", "costs/qp": "cost_qp", "costs/dpp": "cost_dpp", "costs/gap": "cost_gap",
    "qp_max": "qp_max", "dpp_max": "dpp_max", "gap_min": "gap_min", "gap_max": "gap_max",
    "deck_vertical_displacement": "deck_vertical_displacement",
    "deck_vertical_acceleration": "deck_vertical_acceleration",
    "deck_lateral_displacement": "deck_lateral_displacement",
    "deck_lateral_acceleration": "deck_lateral_acceleration",
    "carbody_acc_max": "carbody_acc_max",
    "action_clipped": "action_clipped", "status": "status", "t": "t", "x_front": "x_front",
}
# info key -> evaluation column (-1: the speed)
INFO_COLUMNS = {**{k: FIELDS.index(f) for k, f in INFO_FIELDS.items()}, "speed_kmh": -1}
_INFO_INDEX = tuple(INFO_COLUMNS.values())[:-1]


def info_from_row(r: list, speed_kmh: float) -> dict:
    """The info dict of one passage (fresh plain Python values) from its row of the
    evaluation output (``tolist()``; columns ``FIELDS``, read as ``INFO_FIELDS`` names
    them) and its speed. Written out as one dict display: building it costs a few us a
    step."""
    (acc, gap, qp, effort, failure, cost, c_qp, c_dpp, c_gap, qp_max, dpp_max, gap_min,
     gap_max, dvd, dva, dld, dla, acc_max, clipped, status, t, x) = _INFO_INDEX
    return {
        "reward_carbody_acc": r[acc], "reward_gap": r[gap], "reward_qp": r[qp],
        "reward_effort": r[effort], "reward_failure": r[failure],
        "cost": r[cost], "costs": {"qp": r[c_qp], "dpp": r[c_dpp], "gap": r[c_gap]},
        "qp_max": r[qp_max], "dpp_max": r[dpp_max], "gap_min": r[gap_min],
        "gap_max": r[gap_max],
        "deck_vertical_displacement": r[dvd], "deck_vertical_acceleration": r[dva],
        "deck_lateral_displacement": r[dld], "deck_lateral_acceleration": r[dla],
        "carbody_acc_max": r[acc_max],
        "action_clipped": int(r[clipped]), "status": int(r[status]), "t": r[t],
        "x_front": r[x], "speed_kmh": speed_kmh,
    }


# render_mode="rerun": where the episode recordings go (limenv.logging.EpisodeRecorder)
RERUN_DIR_VARIABLE = "LIMENV_RERUN_DIR"
RERUN_DEFAULT_DIR = os.path.join("logs", "rerun")


class LimBridgeEnv(Env):
    """A LIM metro train crossing a multi-span elevated bridge, with active control.

    ## Description
    An ``n_cars`` train of linear-induction-motor cars (39 DOF each on the default
    ``contact="creep"``: car body, bogies, guided wheelsets and rails; 31 on 'hertz', 15 on
    'rigid', paper Sec. 2.1.2) runs at constant speed over a three-span simply supported
    box-girder bridge (40 modes) with random track irregularity; the vehicle-bridge interaction and the nonlinear LIM attraction are
    solved every ``sim_dt`` by ``limenv.sim``. The agent acts every ``ctrl_dt`` through
    active secondary suspension actuators, the motor currents, or both, to keep the ride
    comfortable and the wheel-rail and motor-plate contact safe. With zero action the
    environment is the passive solver, bit for bit. The passage starts from the preset
    ``training_task`` (the 'creep' wheel-rail contact, actuators lagged 0.01 s) unless
    the ``preset`` keyword names another; ``env.unwrapped.preset`` and
    ``env.unwrapped.contact`` say which runs.

    ## Action space
    ``Box(-1, 1, (n,), float32)``; finite values outside [-1, 1] are clipped (counted in
    ``info["action_clipped"]``), a wrong shape or a NaN/inf raises ``ValueError``.

    - ``control="suspension"`` (default), ``n = 6 n_cars``: per car, per bogie (front,
      rear): left vertical, right vertical, lateral secondary actuator; force command
      ``action * max_vertical_force`` (10 kN) or ``action * max_lateral_force`` (5 kN),
      followed by the actuator with a first-order lag ``actuator_tau``. A positive force
      pushes the car body up / to the left and the bogie the other way.
    - ``control="motor"``, ``n = 2 n_cars``: per car, per motor (front, rear): current
      factor ``I/I0 = 1 + current_delta * action`` (0.2); the attraction scales with its
      square.
    - ``control="both"``: the suspension actions of all cars, then the motor actions.

    ## Observation space
    ``Box(-10, 10, (m,), float32)``. Each entry is ``(value - offset) / scale`` of the
    state at the end of the control step; entries are clipped to [-10, 10] (non-finite
    values after a numerical failure become 0 or the bound). ``observation="sensors"``
    (default), per car ``c`` (blocks of 24 for suspension or 20 for motor control, 26
    for both):

    | # in block | observation | scale (offset) |
    |---|---|---|
    | 0-1 | car-body vertical acceleration above the front, rear bogie | 1 m/s^2 |
    | 2-3 | car-body lateral acceleration above the front, rear bogie (CG height) | 1 m/s^2 |
    | 4-5 | car-body roll rate, pitch rate | 0.01 rad/s |
    | 6-9 | front bogie vertical, lateral; rear bogie vertical, lateral acceleration | 5 m/s^2 |
    | 10-15 | secondary stroke at each actuator (front zL, zR, y; rear zL, zR, y) | 10 mm |
    | 16-17 | magnetic gap at the front, rear motor centre | 4 mm (10 mm design gap) |
    | 18-23 | actuator force, in the order of the actions (suspension, both) | force limit |
    | 18-19 (24-25 both) | motor current factor I/I0 (motor, both) | delta (1) |

    then two global entries: train speed (scale 100 km/h) and front-axle position ``x``
    along the track divided by the bridge length (x = 0 at the first abutment, negative
    on the run-in). ``observation="full"`` gives the mechanical state instead: per car the
    15 displacements (y, roll, yaw, z, pitch of car body, front bogie, rear bogie; 10 mm /
    0.01 rad) and the 15 velocities (0.1 m/s, 0.1 rad/s), the actuator entries as above,
    then the bridge modal coordinates and velocities (scaled so that 1 is 1 mm, 10 mm/s
    at the mode's peak on the track line), then speed and position.
    ``env.unwrapped.observation_labels`` names every entry; bridge modes are named
    ``bridge mode <k> q`` / ``qd`` with ``k`` the mode's number in ``limenv bridge``.

    ## Bridge modes
    ``n_modes`` keeps the first N modes of the structure (40, paper Sec. 3.3). Modes
    without amplitude on the track line (the longitudinal and pier modes, which no wheel
    or motor load excites) are dropped: of the first 40, modes 1-2, 20, 28-29, 36-37 and
    39-40, leaving 31 (``observation="full"`` then has 2 x 31 bridge entries;
    ``n_modes=8`` keeps the 6 modes 3-8). ``env.unwrapped.batch.kept_mode_numbers`` lists
    the kept ones. ``n_modes`` must reach the first vertical mode (mode 4 on the paper
    bridge), else a ``ValueError`` names that count.

    ## Rewards
    ``reward = -sum(w_k * term_k)``, every term in ``info["reward_<k>"]``, weights in
    ``env.unwrapped.reward_weights``; scaled signals are capped at 10 before squaring:

    - ``carbody_acc`` (``w_carbody_acc`` 1.0): mean over the physics steps and the
      car-body points (centre, above each bogie; vertical and lateral) of (a / 1 m/s^2)^2
    - ``gap`` (``w_gap`` 0.5): mean over the steps and motors of ((Z - Z0) / 4 mm)^2
    - ``qp`` (``w_qp`` 0.5): mean over the steps of (worst Q/P / ``qp_limit``)^2
    - ``effort`` (``w_effort`` 0.1): mean squared (clipped) action
    - ``failure`` (``w_failure``, default ``w_carbody_acc + w_gap + w_qp + w_effort``,
      2.1: the cost of a step with every signal at its limit scale, each term 1): at
      termination, 1 plus the control steps the passage had left. A failure therefore
      costs what the rest of the passage would cost run at the limits: failing returns
      less than going on in any way that keeps the signals within them (the passive
      ride costs 0.002-0.007 a step), and the penalty is at most 2.1 per step of the
      passage (2572 for the paper train at 70 km/h, where uniform random actions return
      about -750 with suspension and -64 with motor control, the passive ride -2.7),
      not the largest possible step cost per step (100 times more, which wrecks value
      targets and reward normalisation).
      ``w_failure=limenv.env.reward.max_step_cost(env.unwrapped.reward_weights)``
      restores the bound against the worst possible steps.

    ## Safety costs and signals
    ``info["cost"]`` (>= 0) is the sum of ``info["costs"]``: ``qp`` (1 if Q/P went
    over ``qp_limit`` 0.8 in the step), ``dpp`` (offload factor dP/P over ``dpp_limit``
    0.6), ``gap`` (a gap outside the 6-14 mm range of the force law), the
    Safety-Gymnasium convention. A Q/P or dP/P that is not finite (NaN or +-inf, a
    numerical failure, which the solver status also reports) is a violation: its cost
    is 1, and ``qp_max`` / ``dpp_max`` are NaN (or inf) for that step; a NaN dP/P lifts
    a wheel (termination). Physical signals of the step (SI units): ``qp_max``,
    ``dpp_max``, ``gap_min`` (over the motor footprints), ``gap_max`` (at the centres),
    ``deck_vertical_displacement``, ``deck_vertical_acceleration``,
    ``deck_lateral_displacement``, ``deck_lateral_acceleration`` (largest magnitude at
    the midspans), ``carbody_acc_max``; and ``action_clipped``, ``status`` (solver status
    code, 0 = ok), ``t`` [s], ``x_front`` [m], ``speed_kmh``. With ``force_rate_limit`` or
    ``current_rate_limit`` set, ``action_rate_limited`` (bool): the rate limit changed the
    step's command (``limenv.env.actuation``); the vector env gives it per sub-env, like
    the other keys.

    ## Starting state
    The front axle ``run_in`` (60 m) before the bridge, cars in static equilibrium, the
    bridge at rest; a new irregularity sample (``irregularity``, ``band``) faded in over
    ``taper`` metres is drawn from ``self.np_random`` at every reset, after the speed
    (fixed or uniform in a range) and the load case (fixed or uniform among several).
    Reset options ``speed_kmh``, ``load``, ``irregularity``, ``band`` override them for
    one episode. ``reset(seed=s)`` reproduces an episode exactly. A measured profile as
    ``irregularity`` (a ``limenv.track.MeasuredProfile`` or the path of a profile CSV) is
    the same in every episode, whatever the seed, and unfiltered unless ``band`` is given.

    ## Vector environment
    ``gym.make_vec("LimBridge-v0", n, vectorization_mode="vector_entry_point")`` (or
    ``LimBridgeVectorEnv(n)``) steps ``n`` passages in one compiled call, serially or on
    several cores: ``parallel="auto"`` (default) takes the multi-core step only with at
    least 4 usable cores, 2 passages and 4 car-passages per thread
    (``limenv.env.parallelism``; on 2 cores the serial step was faster at every batch
    size), ``True``/``False`` force it. The serial one runs this environment's compiled
    kernels (nothing more to compile).

    ## Episode end
    Truncation when the last axle is ``run_out`` (20 m) past the bridge (the last
    control step may take fewer physics steps): the environment ends every passage
    itself, at every speed and through every entry point (``gym.make``,
    ``gym.make_vec`` in each vectorization mode, ``limenv.env.sb3``), so the
    registration has no step limit: ``env.spec.max_episode_steps`` and
    ``env.get_wrapper_attr("max_episode_steps")`` are None. A passage's length depends on
    its speed: ``env.unwrapped.episode_steps`` is the current one's (the paper train:
    1224 control steps at 70 km/h, 1714 at 50 km/h), ``longest_episode_steps`` the
    slowest one's. A cut-off of your own: ``gym.make(..., max_episode_steps=N)`` adds
    gymnasium's ``TimeLimit`` (then ``env.spec.max_episode_steps == N``); the keyword
    ``max_episode_steps=N`` of the environment itself (which ``gym.make_vec`` hands to the
    native vector env and ``LimBridgeSB3VecEnv`` takes) truncates inside it (then
    ``env.unwrapped.max_episode_steps == N``); None or -1: no cut-off. Passages longer
    than ``max_passage_steps`` physics steps (10^6: 1000 s at 1 ms) are refused.
    Termination when a motor strikes its reaction plate, a wheel lifts (dP/P >= 1) or the
    state stops being finite (solver status not 0), with the failure term above.

    ## Sensors, preview, actuator rate limit, vehicle randomisation
    All off by default, so that the default task is the verified passive solver bit for
    bit with zero action and stays comparable with published baselines; each is a
    keyword for sim-to-real and robustness studies:

    - ``acc_noise_density``, ``rate_noise_density``, ``displacement_noise_density``
      (sensor noise densities, white noise of RMS ``density sqrt(sensor_bandwidth)``,
      bandwidth default ``1 / (2 ctrl_dt)``, drawn from ``self.np_random``;
      ``limenv.env.sensing.DATASHEET_NOISE`` holds those of an ADXL355 accelerometer,
      an ADXRS290 gyroscope and an ILD1420-25 laser gap sensor);
      ``sensor_delay`` (the base observation ``k`` control steps old; the reset's reading
      before). ``limenv.env.sensing``.
    - ``force_rate_limit`` [N/s], ``current_rate_limit`` [1/s]: the change of each
      command per second, before the actuator lag. ``limenv.env.actuation``.
    - ``preview_distance``, ``preview_spacing`` [m]: the irregularity at the front
      wheelset and ahead of it; ``wheelbase_preview``: the irregularity under every
      following wheelset. Entries after the base ones, labelled ``track vertical 2 m
      ahead``, ``car 0 wheelset 1 track roll``, ...; ``limenv.env.preview``.
    - ``payload_range`` (car-body mass between tare and crush), ``stiffness_tolerance``,
      ``damping_tolerance`` (each suspension stiffness / damping times ``U(1 - t, 1 + t)``),
      drawn per episode after the irregularity; the episode's vehicle is
      ``scenario.vehicle``. ``limenv.env.randomize``.

    ## Tasks
    ``task=NAME`` (``limenv.env.tasks``) sets a named set of the keywords; keywords given
    beside it replace the task's own. ``"nominal"``: the control benchmark's training
    scenario (``n_cars=1, n_modes=8, speed_kmh=(50, 90), load=("AW0", "AW2")``, bit for
    bit). ``"service"``: the nominal passage with the data-sheet sensor noise, the
    observation one control step old, rate limits (zero to the limit in 20 ms: 500 kN/s,
    10 1/s, only on the actuators of the control mode), payload from tare to crush and
    suspension stiffness and damping within +-15 % drawn per episode (``load="AW2"``,
    from which the payload is drawn), speeds 40-100 km/h. ``"curve"``: the service task on
    the paper's spans laid on the 300 m curve of ``PAPER_CASE_CURVED`` (118.4 mm cant, 40 m
    transitions) at 40-75 km/h, up to 102 mm cant deficiency: the wheelsets on the flange,
    Q/P live. Each task also holds the
    benchmark's tuning and held-out passages (``limenv.env.tasks.Task``).

    ## Arguments
    Flat keyword arguments, listed with units, defaults and accepted ranges in
    ``LimBridgeEnv.__init__`` (``help(LimBridgeEnv)``): the environment's own (control,
    observation, sampled speeds and loads, reward weights and limits, caps) and the fields
    of the passage's ``limenv.sim.Scenario`` (checked by the scenario), which
    ``limenv.env.EnvConfig`` holds as ``env.unwrapped.config.scenario``; and ``render_mode``
    (None, 'rgb_array': a side view of the train on the bridge, or 'rerun': episodes
    recorded to ``$LIMENV_RERUN_DIR/episode-NNNNN.rrd``, default ``logs/rerun``, see
    Recordings; ``LIMENV_RERUN=0`` turns it off). An unknown keyword is a ``ValueError`` naming it;
    a value of the wrong type (a string for a number) a ``TypeError``.

    ## Recordings
    ``render_mode="rerun"`` records the episodes of gymnasium ``RecordVideo``'s default
    schedule (``limenv.logging.capped_cubic_schedule``: the episodes 0, 1, 8, 27, ..., 729,
    then every 1000th, counted from the first reset), one rerun file each, opened at the
    episode's first step (from its reset state): an environment reset and never stepped,
    as gymnasium's ``check_env`` makes one per render mode, writes nothing. For another
    choice wrap the environment made without it: ``limenv.logging.RerunRecorder(env, dir,
    episode_trigger=..., step_trigger=..., recording_length=...)`` takes RecordVideo's
    triggers (``episode_trigger=lambda e: True`` records every episode; a step trigger
    starts a recording mid-passage, ``recording_length`` caps its control steps).

    ## Solver access
    ``env.unwrapped.batch`` is the ``BatchSimulator`` (one passage), ``last_outputs``
    the solver output rows of the last step ((physics steps, width), columns named by
    ``env.unwrapped.batch.schema``, a ``limenv.sim.OutputSchema``), ``results(rows)`` builds ``limenv.sim.Results`` from
    the concatenated rows of an episode. ``start_trace(capacity, stride)`` makes the
    compiled step record every step (observation, action, reward, info values, every
    ``stride``-th solver row) into buffers, which is how episodes are recorded.

    ## Version history
    - v0: initial version.
    """

    metadata = {"render_modes": ["rgb_array", "rerun"], "render_fps": 100}

    def __init__(self, render_mode: str | None = None, **kwargs):
        """A LimBridge-v0 environment; keyword arguments (``limenv.env.EnvConfig.from_kwargs``:
        the environment's own and the fields of its ``limenv.sim.Scenario``), with their
        defaults and accepted ranges:

        Args:
            render_mode: None (default), 'rgb_array' (``render()`` returns a side view)
                or 'rerun' (episodes recorded under ``$LIMENV_RERUN_DIR``).
            preset: the named scenario the passage starts from, whose fields the
                keywords below replace (``limenv.sim.presets.PRESETS``):
                'training_task' (default; the paper's train and bridge on the 'creep'
                contact, actuators lagged 0.01 s), 'paper_case' (the paper's Tables 2
                and 3: 'hertz' contact, band 0.1-80 m, Sato's short waves) or
                'paper_literal' (``limenv.sim.Scenario()``: the rigid contact of paper
                Eq. 12, no actuator lag). The defaults below are 'training_task''s;
                ``env.unwrapped.preset`` and ``env.unwrapped.contact`` name what runs.
            control: 'suspension' (default; active secondary actuators), 'motor' (motor
                currents) or 'both'.
            observation: 'sensors' (default; accelerations, strokes, gaps, actuator
                states) or 'full' (mechanical state and bridge modal coordinates).
            ctrl_dt: control step [s], default 0.01; ``ctrl_dt / sim_dt`` must be an
                integer in [1, 10000] (the physics steps of one control step).
            sim_dt: physics step [s], default 0.001 (paper Sec. 3.3), in [1e-6, 0.01].
            speed_kmh: train speed [km/h] in (0, 400], default 70; or a (low, high) range
                sampled uniformly at each reset. Any real number type (numpy scalars
                too); strings and bools are refused.
            load: load case 'AW2' (crush, default) or 'AW0' (tare), or a sequence of them
                sampled uniformly at each reset.
            irregularity: track irregularity: a spectrum name of
                ``limenv.track.SPECTRUM_NAMES`` ('none': a perfect track; a new sample per
                seed), or a measured profile (``limenv.track.MeasuredProfile`` or the path
                of a profile CSV; the same for every seed); default
                ``limenv.sim.DEFAULT_SPECTRUM`` ('china_ballastless').
            band: (shortest, longest) irregularity wavelength [m]; None (default): (1, 80)
                for a spectrum, a measured profile unfiltered;
                0.02 <= shortest < longest <= 1e4, and shortest >= 2 v sim_dt. A
                shortest wavelength below 0.3 m refines the irregularity table (shortest/6).
            short_wave: short-wave irregularity added below 1 m: 'none' (default) or a
                name of ``limenv.track.shortwave.SHORT_WAVE_NAMES`` ('sato',
                'sato_rough'); needs band[0] below 1 m, e.g. ``band=(0.1, 80)``.
            contact_patch_length: length 2a of the contact-patch filter applied with
                short waves [m], 0-0.05, default 0.011.
            contact: wheel-rail contact: 'creep' (default; free wheelsets on Hertz
                springs over a rail mass on its pads, their lateral and yaw motion guided by
                Kalker creep, gravitational and flange forces, ``limenv.vehicle.creep_car``:
                wheel loads, lateral forces and Q/P per wheel from the contact, bounded by
                it, not by the band edge), 'hertz' (the same vertically, the wheelsets'
                lateral motion following the track, ``limenv.vehicle.contact``; about 1.4x
                faster per step in the training scenario) or 'rigid' (paper Eq. 12, each
                wheelset follows deck plus irregularity; about 2.1x faster).
            n_cars: cars in the train, 1-64, default 4.
            n_modes: the first N modes of the structure, an integer >= 4 (the first
                vertical mode); modes without amplitude on the track line are dropped
                (31 of the paper's 40 remain). None (default) keeps ``bridge.n_modes`` (40).
            run_in: front axle distance before the bridge at reset [m], default 60.
            run_out: last axle distance past the bridge at the end of the passage [m],
                default 20.
            taper: irregularity fade-in length [m], default 20 (run_in, run_out and
                taper in [0, 1e4]).
            actuator_tau: first-order lag of the secondary actuators [s], >= 0, default 0.01.
            lim_tol: LIM force fixed-point tolerance, relative to the design force, in
                (0, 1e-3], default 1e-7.
            plate_follows_track: the plate follows the track's long waves, default True.
            tilt_gravity: gravity on the tilted bodies, default True.
            curve_radius: one curve's radius [m], left-hand > 0, ``|R| >= 50``, default inf.
            cant: its cant [mm], 0-200, default 0.
            transition: its clothoids [m], at most ``run_in``, default 0.
            alignment: an alignment CSV (station, curvature, cant), default None.
            curved_girder: the girder follows a curved track's plan curve, default True.
            max_vertical_force: vertical actuator force at ``|action| = 1`` [N], > 0,
                default 10e3.
            max_lateral_force: lateral actuator force at ``|action| = 1`` [N], > 0,
                default 5e3.
            current_delta: motor current factor ``I/I0 = 1 + current_delta * action``,
                in (0, 1), default 0.2.
            w_carbody_acc: weight of the car-body acceleration term, default 1.0.
            w_gap: weight of the magnetic-gap term, default 0.5.
            w_qp: weight of the derailment-factor term, default 0.5.
            w_effort: weight of the actuator-effort term, default 0.1 (each weight in
                [0, 1e6]).
            w_failure: weight per remaining control step at a failure, in [0, 1e6];
                None (default): the cost of a step with every term at 1 (the sum of the
                other four weights).
            qp_limit: derailment factor Q/P allowed, > 0, default 0.8 (UIC 518); the
                ``qp`` cost threshold and the scale of the ``qp`` term.
            dpp_limit: offload factor dP/P allowed, > 0, default 0.6 (GB 5599); the
                ``dpp`` cost threshold.
            max_episode_steps: a cut-off in control steps (truncation), an integer >= 1;
                None (default) or -1: none, the passage ends the episode.
            max_passage_steps: longest passage accepted, in physics steps, default
                1,000,000 (1000 s at 1 ms: the paper train down to 0.86 km/h); a slower
                ``speed_kmh`` (or reset option) is refused unless this is raised.
            acc_noise_density: accelerometer noise density [m/s^2/sqrt(Hz)], >= 0,
                default 0 (none); the acceleration entries of observation='sensors'.
            rate_noise_density: gyroscope noise density [rad/s/sqrt(Hz)], >= 0, default 0;
                the car-body roll and pitch rates.
            displacement_noise_density: displacement sensor noise density [m/sqrt(Hz)],
                >= 0, default 0; the strokes and gaps.
            sensor_bandwidth: noise bandwidth [Hz], > 0; None (default): 1 / (2 ctrl_dt).
            sensor_delay: age of the observation in control steps, 0-1000, default 0.
            force_rate_limit: largest change of an actuator force command [N/s], > 0;
                None (default): none. Suspension control only.
            current_rate_limit: largest change of a current factor I/I0 [1/s], > 0; None
                (default): none. Motor control only.
            preview_distance: track preview ahead of the front wheelset [m], 0-1e4,
                default 0 (none).
            preview_spacing: spacing of the preview points [m], > 0, default 1 (at most
                1000 points).
            wheelbase_preview: observe the irregularity under every following wheelset,
                default False.
            payload_range: (low, high) payload fraction (0 tare AW0, 1 crush AW2) drawn per
                episode, within [0, 1]; None (default): the load case's mass. Needs load
                'AW2'.
            stiffness_tolerance: relative half-width of the per-episode draw of each
                suspension stiffness, 0-0.5, default 0.
            damping_tolerance: the same for each damping coefficient, default 0.
            bridge: ``limenv.bridge.BridgeConfig``, or the path of a bridge file (docs/BRIDGES.md
                "Your own bridge"; read here) (default: the paper's bridge).
            vehicle: ``limenv.vehicle.VehicleConfig`` (default: the paper's car; the LIM
                model is ``vehicle.lim``).
            hertz: ``limenv.vehicle.contact.HertzContact``, the normal contact and track
                layer of 'hertz' and 'creep' (default: docs/CONTACT.md's data).
            creep: ``limenv.vehicle.guidance.CreepContact``, the wheel profile, friction
                and flange of 'creep' (default: a 1:20 cone on CHN60, mu 0.3).

        Raises:
            ValueError: an unknown keyword (naming it and the accepted ones) or a value
                out of its range (naming the argument and the range).
            TypeError: a value of the wrong type (``limenv.validation.ArgumentTypeError``,
                also a ValueError).
        """
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self.config = EnvConfig.from_kwargs(kwargs, ("render_mode",))
        self._recorder = None
        if render_mode == "rerun":
            from limenv.logging import EpisodeRecorder, recording_enabled

            if recording_enabled():
                self._recorder = EpisodeRecorder(os.environ.get(RERUN_DIR_VARIABLE,
                                                                RERUN_DEFAULT_DIR),
                                                 open_at_first_step=True)
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.config.ctrl_dt)}
        self._engine = PassageBatch(self.config, 1, parallel=False)
        self._interface = self._engine.interface
        self.action_space = spaces.Box(-1.0, 1.0, (self._engine.n_action,), dtype=np.float32)
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND,
                                            (self._interface.size,), dtype=np.float32)

    @property
    def dt(self) -> float:
        """Control step [s]."""
        return self.config.ctrl_dt

    @property
    def preset(self) -> str:
        """The preset the passage starts from (``limenv.sim.presets.PRESETS``)."""
        return self.config.preset

    @property
    def contact(self) -> str:
        """The wheel-rail contact of the passage ('rigid', 'hertz', 'creep')."""
        return self.config.scenario.contact

    @property
    def batch(self):
        """The ``limenv.sim.BatchSimulator`` of the passage."""
        return self._engine.sim

    @property
    def scenario(self):
        """The ``limenv.sim.Scenario`` of the current episode."""
        return self._engine.scenarios[0]

    @property
    def observation_labels(self) -> tuple[str, ...]:
        """One name per observation entry, in order (``'car 0 body vertical acc front'``,
        ..., ``'speed'``; bridge modes as ``'bridge mode <k> q'`` in the full observation):
        how controllers find their inputs for any number of cars (then the preview
        entries, when on)."""
        return self._interface.labels

    @property
    def reward_weights(self) -> dict[str, float]:
        """The weight of each reward term (``TERMS``: ``carbody_acc``, ``gap``, ``qp``,
        ``effort``, ``failure``, the last resolved from ``w_failure``); ``reward ==
        -sum(weights[k] * info["reward_" + k])``. A fresh dict."""
        return dict(self._engine.weights)

    @property
    def max_episode_steps(self) -> int | None:
        """The ``max_episode_steps`` keyword (a cut-off in control steps), None without one:
        the passage itself ends the episode (``episode_steps``)."""
        return self.config.max_episode_steps

    @property
    def longest_episode_steps(self) -> int:
        """Control steps of the longest episode the configuration can give (the slowest
        passage, or the ``max_episode_steps`` cut-off)."""
        return self._engine.longest_episode()

    @property
    def episode_steps(self) -> int:
        """Control steps of the current episode's passage."""
        e = self._engine
        return -(-int(e.episode.n_phys[0]) // e.substeps)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        opts = self._engine.check_options(options, reset_mask=False)
        self._engine.reset(0, self.np_random, opts)
        obs = self._interface.reset(0, self._engine.observe()[0], self.np_random)
        info = self._engine.reset_info(0)
        if self._recorder is not None:
            self._recorder.on_reset(self, obs, info)
        return obs, info

    def step(self, action):
        ep = self._engine.episode  # its needs_reset, never_reset, steps, speed_kmh
        if ep.needs_reset[0]:
            if ep.never_reset[0]:
                raise ResetNeeded(STEP_BEFORE_RESET)
            raise ResetNeeded("the episode is over: call reset() before step()")
        a = self._interface.command(check_actions(action, self.action_space.shape))
        if self._recorder is not None:  # an episode's recording opens at its first step
            self._recorder.before_step(self)
        e = self._engine
        traced = int(e.trace.count[TRACE_STEPS])
        reward, out, status, terminated, truncated, obs, clipped = e.step(a)
        self._interface.stepped()
        if self._interface.observes:
            obs = self._observe_step(obs, traced)
        term, trunc = bool(terminated[0]), bool(truncated[0])
        ep.needs_reset[0] = term or trunc
        info = info_from_row(out[0].tolist(), float(ep.speed_kmh[0]))
        if self._interface.rate_limit.active:
            info["action_rate_limited"] = bool(ep.rate_limited[0])
        obs, rew = obs[0], float(reward[0])
        if self._recorder is not None:
            self._recorder.on_step(self, a, obs, rew, term, trunc, info)
        return obs, rew, term, trunc, info

    def _observe_step(self, obs: np.ndarray, traced: int) -> np.ndarray:
        """The interface's observations (sensors, preview) of the step, also into the trace
        if it recorded the step (it held ``traced`` steps before)."""
        obs = self._interface.step(obs, np.ones(1, dtype=bool), (self.np_random,))
        trace = self._engine.trace
        if trace.count[TRACE_STEPS] == traced + 1:
            trace.obs[traced] = obs[0]
        return obs

    @property
    def last_outputs(self) -> np.ndarray:
        """Solver output rows (physics steps, width) of the last step, a fresh copy at each
        access (none after a reset)."""
        e = self._engine
        if e.episode.steps[0] == 0:  # none since the reset
            return np.zeros((0, self.batch.schema.width))
        return e.last_outputs(0)

    def start_trace(self, capacity: int, stride: int = 1) -> StepTrace:
        """From the next step on, the compiled step also copies each control step of this
        episode (observation, applied action, reward, ``info`` values) and the solver rows of
        every ``stride``-th physics step into the returned ``limenv.env.trace.StepTrace``,
        which holds ``capacity`` steps (``take()`` empties it). For recorders: one trace at
        a time (``tracing``), ended by ``stop_trace``; RuntimeError while one runs."""
        ep = self._engine.episode
        if ep.never_reset[0]:
            raise RuntimeError("call reset() before start_trace()")
        if self.tracing:
            raise RuntimeError("a trace is running: stop_trace() it first")
        capacity = v.integer("capacity", capacity, 1)
        stride = v.integer("stride", stride, 1)
        buffers = self._engine.start_trace(capacity, stride, self._interface.size)
        return StepTrace(buffers, INFO_COLUMNS.keys(), INFO_COLUMNS.values(),
                         {"speed_kmh": float(ep.speed_kmh[0])})

    @property
    def tracing(self) -> bool:
        """A trace of ``start_trace`` is running."""
        return self._engine.tracing

    def stop_trace(self, trace: StepTrace | None = None) -> None:
        """End the running trace (only if it is ``trace``, when given)."""
        self._engine.stop_trace(None if trace is None else trace.buffers)

    def recording_physics(self) -> tuple:
        """(scenario, output schema, passage constants) of the current passage, for the
        recorder (``limenv.logging.PhysicsSource``)."""
        return self.scenario, self.batch.schema, self.batch.passage_constants(0)

    def results(self, rows: np.ndarray) -> Results:
        """``limenv.sim.Results`` of the current episode from its concatenated output rows
        (``np.concatenate`` of ``last_outputs`` after each step)."""
        return self.batch.results(np.asarray(rows), 0)

    def render(self):
        """``rgb_array``: a side view; ``rerun``: the episodes of the schedule (see the
        class docstring, Recordings) are recorded as they run (files under
        ``$LIMENV_RERUN_DIR``, default ``logs/rerun``), nothing is returned."""
        if self.render_mode != "rgb_array":
            return None
        return side_view(self._engine, 0)

    def close(self):
        if self._recorder is not None:
            self._recorder.close()
        super().close()


LimBridgeEnv.__init__.__signature__ = config_signature(inspect.Parameter(
    "render_mode", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=None,
    annotation=str | None))


def side_view(engine: PassageBatch, b: int, height: int = 120, width: int = 480) -> np.ndarray:
    """RGB side view of passage ``b``: deck (midspan deflections x 500), piers, cars."""
    sim = engine.sim
    img = np.full((height, width, 3), 255, dtype=np.uint8)
    s = engine.scenarios[b]
    x_lo = -s.run_in - sim.train_axle_span
    x_hi = sim.bridge.length + s.run_out + sim.train_axle_span
    col = np.linspace(x_lo, x_hi, width)
    row = engine.episode.last_row[b]
    schema = sim.schema
    vertical = label_index("direction", "vertical")
    span = sim.bridge.length / sim.bridge.n_spans
    deck = np.zeros(width)
    for k in range(sim.bridge.n_spans):
        inside = (col >= k * span) & (col <= (k + 1) * span)
        w = row[schema.column("deck_disp", k, vertical)]
        deck[inside] = w * np.sin(np.pi * (col[inside] - k * span) / span)
    deck_row = np.clip(np.round(0.7 * height - 500.0 * deck * height), 0, height - 1).astype(int)
    on = (col >= 0.0) & (col <= sim.bridge.length)
    cols = np.flatnonzero(on)
    img[deck_row[cols], cols] = (90, 90, 90)
    supports = np.searchsorted(col, np.arange(sim.bridge.n_spans + 1) * span).clip(0, width - 1)
    img[int(0.7 * height) + 1:, supports] = (150, 150, 150)
    half = 0.5 * s.vehicle.length
    for off in sim.car_offsets:
        xc = row[schema.column("x_front")] + off
        inside = np.flatnonzero((col >= xc - half) & (col <= xc + half))
        img[int(0.45 * height):int(0.65 * height), inside] = (200, 40, 40)
    return img
