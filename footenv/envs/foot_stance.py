"""``footenv/FootStance-v0``: roll the prosthetic foot over like the reference stance.

The environment is a thin face on :class:`footenv.model.FootModel` (the
physics) and :class:`footenv.protocols.stance_task.StanceTask` (the task: the
reference stance, the body load at time t, the foot frame, the reward terms and
the episode end), the same pair ``replay(mode="contact")`` drives. It adds only
the agent's interface: action scaling, the observation vector and the Gymnasium
spaces.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from dataclasses import dataclass
from pathlib import Path

import gymnasium
import numpy as np
from gymnasium import spaces

from ..design.designs import MARKER_NAMES_FOOT, Design, load_design
from ..chain.fidelity import DEFAULT_FIDELITY, PRESET, Fidelity, resolve as resolve_fidelity
from ..chain.configurations import CONFIGURED, DEFAULT_CONFIGURATION, configured
from ..chain.sole import resolve as resolve_sole_layer
from ..physics.hysteresis import check_hysteresis
from ..physics.model import FootModel, Sensors, SimulationDiverged
from ..protocols import stance_task
from ..protocols.stance_task import (DEFAULT_BODY_WEIGHT_N, DEFAULT_REWARD_WEIGHTS, StanceTask,
                                     cop_in_foot_frame, stance_data)
from ..common.plausibility import BODY_WEIGHT_KG_HINT_N, check_body_weight
from ..stance.stances import StanceData, validate_body_weight
from ..common import validation as v

# Defaults that make RL affordable; their accuracy cost is measured in the class doc.
DEFAULT_INERTIA_SCALE = 1.0
DEFAULT_PHYSICS_STEP_SAFETY = None   # the fidelity preset's
DEFAULT_MAX_PYLON_RATE_RAD_S = 2.0

# Domain-randomisation ranges used when ``domain_randomization=True``.
YOUNG_MODULUS_RANGE_PA = (55e9, 75e9)          # FEA study of the same foot (thesis 2.5)
DAMPING_RANGE_NMS_PER_RAD = (0.002, 0.02)      # see the class doc: the solver limits b
BODY_WEIGHT_RANGE_N = (60.0 * 9.81, 100.0 * 9.81)
MIN_CONTROL_STEP_S = 1e-4   # 10 kHz control; below, an episode is more than 10,000 steps per second of stance

DEFLECTION_SCALE_M = 0.02      # normalisation of the marker deflections
ANGLE_SCALE_RAD = 0.5          # normalisation of the pylon angle
NORMALISED_LIMIT = 10.0        # normalised observations are clipped to +-this


@dataclass(frozen=True)
class _Channel:
    name: str
    unit: str
    si_low: float
    si_high: float


# Order of the observation vector (normalised or SI); see the class doc for the meaning.
OBSERVATION_CHANNELS = (
    _Channel("pylon_angle", "rad", -math.pi, math.pi),
    _Channel("pylon_angular_rate", "rad/s", -100.0, 100.0),
    _Channel("grf_vertical", "N", -2e4, 2e4),
    _Channel("grf_ap", "N", -2e4, 2e4),
    _Channel("cop", "m", -1.0, 1.0),
    _Channel("in_contact", "-", 0.0, 1.0),
    _Channel("deflection_back", "m", -0.5, 0.5),
    _Channel("deflection_mid", "m", -0.5, 0.5),
    _Channel("deflection_front", "m", -0.5, 0.5),
    _Channel("stance_phase", "-", 0.0, 1.0),
    _Channel("reference_cop", "m", -1.0, 1.0),
    _Channel("reference_grf_vertical", "N", -2e4, 2e4),
    _Channel("load_scale", "-", 0.0, 10.0),
)
OBSERVATION_NAMES = tuple(c.name for c in OBSERVATION_CHANNELS)
OBSERVATION_UNITS = tuple(c.unit for c in OBSERVATION_CHANNELS)   # of the SI values

RESET_OPTIONS = ("design", "young_modulus_Pa", "damping_Nms_per_rad", "body_weight_N", "stance",
                 "domain_randomization", "young_modulus_range_Pa", "damping_range_Nms_per_rad",
                 "body_weight_range_N")
TERMINATION_REASONS = (*stance_task.TERMINATION_REASONS, "diverged")


class FootStanceEnv(gymnasium.Env):
    r"""One stance phase of a passive prosthetic foot; the agent drives the pylon angle.

    ## Description

    A 2D lumped-parameter model of a carbon-fibre prosthetic foot (the shipped
    ``variflex`` design: keel and heel laminas, 25 segments joined by damped
    rotary springs) stands on a flat ground. The body load of the reference
    stance (its vertical and antero-posterior GRF times the body weight) pushes
    on the top of the pylon, as in ``footenv.protocols.replay.replay(mode="contact")``;
    the ground reaction force (GRF) and the centre of pressure (COP) come out of
    the contact simulation. The agent rotates the pylon. The task is the
    reference roll-over: make the COP progress from heel to toe and the vertical
    GRF follow the reference stance. Load, references, reward and episode end
    are those of the episode's :class:`footenv.protocols.stance_task.StanceTask`
    (``env.unwrapped.task``); the physics is ``env.unwrapped.model``.

    One episode is one stance phase (1.23 s for the shipped reference) at a
    control rate of 100 Hz (``control_step_s = 0.01``, the thesis' sampling
    rate): the stance is split into ``n = round(T / control_step_s)`` equal
    steps, and the physics is substepped inside each.

    ## Action Space

    ``Box(-1, 1, (1,), float32)``, or ``(2,)`` with ``load_scale_action=True``.

    | Num | Action                     | Control min | Control max | Scaled to                                    | Unit  |
    |-----|----------------------------|-------------|-------------|----------------------------------------------|-------|
    | 0   | pylon angular velocity     | -1          | 1           | a0 · ``max_pylon_rate_rad_s`` (2 rad/s)      | rad/s |
    | 1   | vertical load scale (opt.) | -1          | 1           | linear onto ``load_scale_range`` (0.5..1.5)  | -     |

    Action 0 is integrated into the commanded pylon angle,
    θ_cmd ← θ_cmd + a0 · ω_max · Δt, which the model's angle servo reaches
    linearly over the step (the pylon turns at a0 · ω_max; the servo
    constraint lags it by well under 1 %). The
    reference stance needs at most 0.73 rad/s (|a0| ≤ 0.37). Action 1 multiplies
    the vertical body load (not the AP load); a1 = 0 is the reference load.

    Bad actions: a wrong shape (anything but ``action_space.shape``) or a NaN or
    infinite entry raises ``ValueError``; finite values outside [-1, 1] are
    clipped to [-1, 1] (the clipped action is what acts and what the control
    cost sees). Actions are used in float64, whatever their dtype.

    ## Observation Space

    ``Box(float32)`` of 13 values. With ``normalize_observation=True`` (default)
    each value is (SI value − offset) / scale and clipped to ±10 (phase, contact
    and load scale are already dimensionless); with ``False`` the SI values
    themselves, clipped to the SI bounds below. The unclipped SI vector is
    always in ``info["observation_si"]`` (float64, same order, names in
    ``OBSERVATION_NAMES``). BW is the episode's body weight [N]; heel and L are
    the heel-end x and the length of the undeformed sole in the foot frame.

    | Num | Observation                                   | SI unit | SI bounds   | Normalised as         |
    |-----|-----------------------------------------------|---------|-------------|-----------------------|
    | 0   | pylon angle from the design pose (+ = foot ahead) | rad | ±π          | / 0.5 rad             |
    | 1   | pylon angular rate                            | rad/s   | ±100        | / ``max_pylon_rate``  |
    | 2   | vertical GRF on the foot (mean over the step) | N       | ±2e4        | / BW                  |
    | 3   | antero-posterior GRF, + forward (mean)        | N       | ±2e4        | / BW                  |
    | 4   | COP x in the foot frame (mean over the step)  | m       | ±1          | (x − heel) / L        |
    | 5   | ground contact during the step (0 or 1)       | -       | 0..1        | as is                 |
    | 6   | deflection of FootBack                        | m       | ±0.5        | / 0.02 m              |
    | 7   | deflection of FootMid                         | m       | ±0.5        | / 0.02 m              |
    | 8   | deflection of FootFront                       | m       | ±0.5        | / 0.02 m              |
    | 9   | stance phase t / T after the step             | -       | 0..1        | as is                 |
    | 10  | reference COP x for the next step (foot frame)| m       | ±1          | (x − heel) / L        |
    | 11  | reference vertical GRF for the next step      | N       | ±2e4        | / BW                  |
    | 12  | vertical load scale applied in the step       | -       | 0..10       | as is                 |

    The foot frame is the undeformed design frame attached to the pylon
    (``footenv.protocols.stance_task.cop_in_foot_frame``). A deflection is the
    marker's distance to TibiaUpFront minus its unloaded value (the thesis'
    definition). The COP holds its last value while the foot is off the ground
    (the heel end before the first contact), and channel 5 says so. The
    "reference ... for the next step" values are those the next step's reward
    is scored against; after the last step they repeat the last step's. At
    reset nothing has been simulated yet: GRF 0, contact 0, deflections 0.

    ## Rewards

    The reward is the task's (``StanceTask.reward``, weights from the
    arguments below). With e_cop = (COP − COP_ref) / L (1 when the foot is off the ground),
    e_grf = (F_y − F_y,ref) / BW and
    e_smooth = ((F_y − F_y,prev) − (F_y,ref − F_y,ref,prev)) / BW (0 on the first step),
    the references taken at the middle of the step (the sensors are step means):

        reward = healthy_reward
                 − cop_tracking_weight    · e_cop²
                 − grf_tracking_weight    · e_grf²
                 − ctrl_cost_weight       · Σ a_i²          (clipped action)
                 − grf_smoothness_weight  · e_smooth²

    The healthy term is paid on every step that does not terminate, so ending
    the episode early forfeits it. The default weights keep a healthy step's
    reward positive (e_cop² ≤ about 0.75 on the sole), so that ending early
    never pays; raise the tracking weights together with ``healthy_reward``.
    For scale, one episode of the shipped reference at the defaults (fidelity
    ``standard``, the realistic foot, no randomisation) returns 121.0 with the
    scripted reference policy (``reference_action()``), 99.5 with the zero action
    (pylon held at heel strike: COP stays under the heel) and 96.7 ± 2.0
    (sample standard deviation) with uniform random actions over 10
    episodes (``reset(seed=k)``, ``action_space.seed(k)``, k = 0..9): random
    actions score close to holding the pylon still. The thesis' lossless bare
    foot (``configuration="ideal"``) returns 120.4, 95.9 and 87.1 ± 5.6
    (75.0–97.2): its chatter costs the GRF-smoothness term.

    ``info`` holds each term as the signed amount added to the reward: ``reward_healthy``, ``reward_cop_tracking``,
    ``reward_grf_tracking``, ``reward_ctrl``, ``reward_grf_smoothness`` (they sum
    to the reward), and the errors ``cop_error_foot_length``,
    ``grf_vertical_error_bw``, ``grf_smoothness_error_bw``. A diverged step
    returns reward 0 and every term 0.

    ## Starting State

    The undeformed foot at rest, turned to the reference's first pylon angle,
    its lowest sole point on the ground (``FootModel.place``). Without domain
    randomisation the start is the same for every seed; with it, E, damping and
    body weight are drawn from ``self.np_random`` at reset, so a seed fixes the
    episode.

    ## Episode End

    * Truncation: after the last step of the stance.
    * Termination (``terminated=True``, ``info["termination_reason"]`` and
      ``info["termination_message"]`` set):

      - ``"liftoff"``: no ground contact during a whole step while the vertical
        body load exceeds ``liftoff_load_threshold_bw`` · BW;
      - ``"pylon_angle_out_of_range"``: the pylon angle leaves
        ``pylon_angle_range_rad`` (default −0.8..0.8 rad; the reference spans
        −0.35..0.35 rad);
      - ``"diverged"``: the model raised ``SimulationDiverged`` (or a sensor
        came out non-finite). The observation is then the last valid one, never
        NaN.

      Stepping again after the episode ended raises ``RuntimeError``.

    ## Rendering

    ``render_mode="rgb_array"``: :meth:`render` returns a ``(height, width, 3)``
    uint8 frame (matplotlib Agg, no display needed) of the foot (laminas as
    capsules of their thickness), the pylon, the markers, the ground, the GRF
    as an arrow (0.25 m per body weight) from the COP, and the time.
    ``"human"``: the same frames in a matplotlib window, drawn on every reset
    and step, where a display exists (on Linux: ``DISPLAY`` or
    ``WAYLAND_DISPLAY`` set); without one it does nothing.
    ``metadata["render_fps"]`` is the control rate (100).

    ## Arguments

    ``gymnasium.make("footenv/FootStance-v0", **kwargs)``; unknown keyword
    arguments raise ``TypeError`` listing the accepted ones.

    | Parameter                   | Type        | Default            | Description |
    |-----------------------------|-------------|--------------------|-------------|
    | ``design``                  | str, Design | ``"variflex"``     | shipped design name, design file path or ``Design`` (needs a pylon and the four markers) |
    | ``fidelity``                | str, Fidelity | ``"standard"``   | fidelity preset (``footenv.chain.fidelity``): ``"thesis"``, ``"standard"``, ``"fast"`` or a ``Fidelity`` of your own |
    | ``configuration``           | str         | ``"realistic"``    | the foot's losses and contact (``footenv.chain.configurations``): ``"realistic"`` (hysteresis 0.1, sole ``"mounts"``) or ``"ideal"`` (the thesis' lossless bare foot: 0, none) |
    | ``sole_layer``              | str or None | the configuration's | compliant, damped layer under the sole (``footenv.chain.sole``): ``None``/``"none"`` (bare foot), ``"mounts"`` or ``"shoe"`` |
    | ``hysteresis``              | float       | the configuration's | laminate loss (``footenv.physics.hysteresis``): share of a slow body-weight cycle the joints' friction dissipates, 0-0.5 |
    | ``young_modulus_Pa``        | float, None | None               | E [Pa]; None = the design's (variflex: 55 GPa) |
    | ``damping_Nms_per_rad``     | float, None | None               | joint damping [N·m·s/rad]; None = the design's (0.01) |
    | ``body_weight_N``           | float, None | None               | body weight [N] scaling the stance's GRF; None = the stance's own (its file's ``# body_weight_N:`` header), else 784.8 (80 kg) |
    | ``stance``                  | StanceData, path, folder, list, None | None | reference stance; None = shipped (synthetic) reference; a folder of stance CSVs (or a list) = one drawn per reset from ``self.np_random`` |
    | ``include_ap_load``         | bool        | True               | apply the AP body load too (as ``replay(include_ap=...)``) |
    | ``control_step_s``          | float       | 0.01               | control step [s] (100 Hz), >= 1e-4 s |
    | ``physics_step_s``          | float, None | None               | physics substep [s] for every episode; None = ``physics_step_safety`` × the stability limit 2/ω_max of each episode's model (follows a randomised E) |
    | ``physics_step_safety``     | float, None | None               | fraction (< 1) of the stability limit used when ``physics_step_s`` is None; None = the preset's (0.5 in the shipped ones) |
    | ``inertia_scale``           | float       | 1.0                | segment mass and inertia multiplier (``FootModel``); speeds the physics, costs accuracy |
    | ``max_pylon_rate_rad_s``    | float       | 2.0                | pylon angular velocity at action 1 [rad/s] |
    | ``load_scale_action``       | bool        | False              | add action 1, the vertical load scale |
    | ``load_scale_range``        | (float, float) | (0.5, 1.5)      | load scale at action 1 = −1 and +1 |
    | ``pylon_angle_range_rad``   | (float, float) | (−0.8, 0.8)     | allowed pylon angle [rad] |
    | ``liftoff_load_threshold_bw`` | float     | 0.1                | body load [BW] above which losing contact terminates |
    | ``healthy_reward``          | float       | 1.0                | reward per non-terminating step |
    | ``cop_tracking_weight``     | float       | 1.0                | weight of e_cop² |
    | ``grf_tracking_weight``     | float       | 1.0                | weight of e_grf² |
    | ``ctrl_cost_weight``        | float       | 0.05               | weight of Σ a_i² |
    | ``grf_smoothness_weight``   | float       | 10.0               | weight of e_smooth² |
    | ``normalize_observation``   | bool        | True               | normalised (True) or SI (False) observations |
    | ``domain_randomization``    | bool        | False              | draw E, damping, body weight at each reset |
    | ``young_modulus_range_Pa``  | (float, float) | (55e9, 75e9)    | E range, uniform |
    | ``damping_range_Nms_per_rad`` | (float, float) | (0.002, 0.02) | damping range, log-uniform (see below) |
    | ``body_weight_range_N``     | (float, float) | (588.6, 981)    | body weight range (60–100 kg), uniform |
    | ``render_mode``             | str, None   | None               | ``"rgb_array"`` or ``"human"`` |
    | ``width``, ``height``       | int         | 480, 360           | frame size [px] |

    ``reset(options=...)`` accepts, for that episode only, ``design``,
    ``young_modulus_Pa``, ``damping_Nms_per_rad``, ``body_weight_N``,
    ``stance``, ``domain_randomization`` and the three ranges. Without
    randomisation each parameter comes from the options, else from the
    constructor; with randomisation from the options, else it is drawn from its
    range (E and body weight uniform, damping log-uniform) with
    ``self.np_random``.

    ## Speed and accuracy of the defaults

    The environment runs the ``standard`` fidelity preset by default (the
    thesis chain with selective rotary-inertia scaling, step 18 µs);
    ``fidelity="fast"`` (a reduced chain, step 42 µs) is about 3 times faster and
    ``fidelity="thesis"`` is the reference chain. ``footenv bench`` measures each
    preset's steps per second and its accuracy against the thesis chain at the
    reference solver settings (``footenv.benchmarks.accuracy``; BENCHMARKS.md): on the
    shipped stance the vertical GRF within 0.22 % (standard) and 0.28 % (fast)
    of body weight RMS, the marker deflections within 0.6 % and 1.1 % of their
    peaks. ``inertia_scale`` (uniform mass scaling) is still accepted; it keeps
    weights and statics but moves every mode alike.

    ## Known limits

    * Joint damping shortens the model's physics step (pymunk's per-joint
      damping lets the pivots drift unless b·dt·(1/I_a + 1/I_b) stays near 1,
      see ``footenv.chain.stability``): b = 0.1 N·m·s/rad needs a step 10 times
      shorter than b = 0.01. The randomisation range is therefore
      0.002–0.02 by default. A diverging episode terminates cleanly.
    * The body load is a force on a light pylon (no body mass): abrupt changes
      of the load scale (action 1) or of the pylon rate can bounce the foot off
      the ground, which ends the episode as ``"liftoff"``. At the defaults
      random actions did so in 2 of 36 episodes (both near the end of stance,
      under 0.14 BW); with random load-scale actions in about half.

    ## Version History

    * v0: initial version.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 100}

    def __init__(self, *, design: Design | str = "variflex", fidelity: str | Fidelity = DEFAULT_FIDELITY,
                 young_modulus_Pa: float | None = None,
                 damping_Nms_per_rad: float | None = None,
                 body_weight_N: float | None = None,
                 stance: StanceData | str | Path | list | None = None, include_ap_load: bool = True,
                 control_step_s: float = 0.01, physics_step_s: float | None = None,
                 physics_step_safety: float | None = DEFAULT_PHYSICS_STEP_SAFETY,
                 inertia_scale: float = DEFAULT_INERTIA_SCALE, sole_layer=CONFIGURED,
                 hysteresis=CONFIGURED, configuration: str = DEFAULT_CONFIGURATION,
                 max_pylon_rate_rad_s: float = DEFAULT_MAX_PYLON_RATE_RAD_S,
                 load_scale_action: bool = False, load_scale_range: tuple[float, float] = (0.5, 1.5),
                 pylon_angle_range_rad: tuple[float, float] = (-0.8, 0.8),
                 liftoff_load_threshold_bw: float = 0.1,
                 healthy_reward: float = DEFAULT_REWARD_WEIGHTS["healthy_reward"],
                 cop_tracking_weight: float = DEFAULT_REWARD_WEIGHTS["cop_tracking_weight"],
                 grf_tracking_weight: float = DEFAULT_REWARD_WEIGHTS["grf_tracking_weight"],
                 ctrl_cost_weight: float = DEFAULT_REWARD_WEIGHTS["ctrl_cost_weight"],
                 grf_smoothness_weight: float = DEFAULT_REWARD_WEIGHTS["grf_smoothness_weight"],
                 normalize_observation: bool = True,
                 domain_randomization: bool = False,
                 young_modulus_range_Pa: tuple[float, float] = YOUNG_MODULUS_RANGE_PA,
                 damping_range_Nms_per_rad: tuple[float, float] = DAMPING_RANGE_NMS_PER_RAD,
                 body_weight_range_N: tuple[float, float] = BODY_WEIGHT_RANGE_N,
                 render_mode: str | None = None, width: int = 480, height: int = 360,
                 **unknown):
        if unknown:
            raise TypeError(f"FootStanceEnv: unknown keyword argument(s) {', '.join(sorted(unknown))}; "
                            f"accepted: {', '.join(accepted_arguments())}")
        super().__init__()
        # -- episode parameters (defaults for every reset; options override per episode)
        self._design = design
        self._young_modulus_Pa = None if young_modulus_Pa is None else v.positive("young_modulus_Pa", young_modulus_Pa)
        self._damping = (None if damping_Nms_per_rad is None
                         else v.non_negative("damping_Nms_per_rad", damping_Nms_per_rad))
        self._body_weight_N = (None if body_weight_N is None
                               else check_body_weight(validate_body_weight(body_weight_N)))
        self._stances = _stances(stance)
        self._stance = self._stances[0]
        self._domain_randomization = _flag("domain_randomization", domain_randomization)
        self._ranges = {
            "young_modulus_range_Pa": _range("young_modulus_range_Pa", young_modulus_range_Pa, positive=True),
            "damping_range_Nms_per_rad": _range("damping_range_Nms_per_rad", damping_range_Nms_per_rad,
                                                positive=True),
            "body_weight_range_N": _body_weight_range("body_weight_range_N", body_weight_range_N),
        }
        # -- simulation settings (fixed for the env's life)
        self.control_step_s = stance_task.check_control_step(control_step_s)
        if self.control_step_s < MIN_CONTROL_STEP_S:
            raise ValueError(f"control_step_s = {control_step_s!r}: must be >= {MIN_CONTROL_STEP_S:g} s "
                             f"(a 1 s stance would be {1.0 / self.control_step_s:.3g} steps per episode)")
        self.physics_step_s = None if physics_step_s is None else v.positive("physics_step_s", physics_step_s)
        self.fidelity = resolve_fidelity(fidelity)    # the preset itself: a custom one is not its name
        self.physics_step_safety = (None if physics_step_safety is None
                                    else v.positive("physics_step_safety", physics_step_safety))
        if self.physics_step_safety is not None and self.physics_step_safety >= 1.0:
            raise ValueError(f"physics_step_safety = {physics_step_safety!r}: must be < 1 "
                             "(1 is the stability limit itself)")
        self.inertia_scale = v.positive("inertia_scale", inertia_scale)
        hysteresis, sole_layer = configured(configuration, hysteresis, sole_layer)
        self.sole_layer = resolve_sole_layer(sole_layer)
        self.hysteresis = check_hysteresis(hysteresis)
        # -- agent interface
        self.max_pylon_rate_rad_s = v.positive("max_pylon_rate_rad_s", max_pylon_rate_rad_s)
        self.load_scale_action = _flag("load_scale_action", load_scale_action)
        self.load_scale_range = _range("load_scale_range", load_scale_range, positive=False)
        if self.load_scale_range[0] < 0 or self.load_scale_range[1] > 10:
            raise ValueError(f"load_scale_range = {load_scale_range!r}: the load scale must be within 0..10")
        # -- the task: load, reference, reward weights and episode end (the stance and body
        #    weight are the first episode's; each reset gives the task its episode's)
        self.task = StanceTask(
            self._stance, _episode_body_weight(None, self._body_weight_N, self._stance),
            include_ap_load=_flag("include_ap_load", include_ap_load),
            control_step_s=self.control_step_s,
            healthy_reward=healthy_reward, cop_tracking_weight=cop_tracking_weight,
            grf_tracking_weight=grf_tracking_weight, ctrl_cost_weight=ctrl_cost_weight,
            grf_smoothness_weight=grf_smoothness_weight,
            pylon_angle_range_rad=_angle_range("pylon_angle_range_rad", pylon_angle_range_rad),
            liftoff_load_threshold_bw=v.non_negative("liftoff_load_threshold_bw", liftoff_load_threshold_bw))
        self.normalize_observation = _flag("normalize_observation", normalize_observation)
        # -- rendering
        if render_mode is not None:
            v.choice("render_mode", render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        self.width, self.height = _frame_size("width", width), _frame_size("height", height)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.control_step_s))}
        self._renderer = None

        n_act = 2 if self.load_scale_action else 1
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), dtype=np.float32)
        si_low = np.array([c.si_low for c in OBSERVATION_CHANNELS])
        si_high = np.array([c.si_high for c in OBSERVATION_CHANNELS])
        if self.normalize_observation:
            low = np.full(len(OBSERVATION_CHANNELS), -NORMALISED_LIMIT)
            high = np.full(len(OBSERVATION_CHANNELS), NORMALISED_LIMIT)
            for name in ("in_contact", "stance_phase", "load_scale"):
                i = OBSERVATION_NAMES.index(name)
                low[i], high[i] = si_low[i], si_high[i]
        else:
            low, high = si_low, si_high
        self._obs_low, self._obs_high = low, high
        self.observation_space = spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)

        # Build the first episode now, so that bad arguments fail at construction.
        self.model: FootModel | None = None
        self._episode = self._episode_parameters({}, randomize=False)
        self._start_episode()
        self._ended = True   # reset() is still required before step()
        self._failed_reset: str | None = None

    # ================================================================ episode set-up
    def _episode_parameters(self, options: dict, randomize: bool) -> dict:
        """Design, material, body weight and stance of the next episode (see :meth:`reset`)."""
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(f"reset options {unknown}: unknown; allowed: {', '.join(RESET_OPTIONS)}")
        dr = _flag("options['domain_randomization']", options.get("domain_randomization",
                                                                self._domain_randomization))
        ranges = dict(self._ranges)
        for key in ranges:
            if key in options:
                where = f"options[{key!r}]"
                ranges[key] = (_body_weight_range(where, options[key]) if key == "body_weight_range_N"
                               else _range(where, options[key], positive=True))
        young = options.get("young_modulus_Pa", self._young_modulus_Pa)
        damping = options.get("damping_Nms_per_rad", self._damping)
        body_weight = self._body_weight_N
        if "body_weight_N" in options:     # the constructor's checks, for this episode's value
            body_weight = check_body_weight(validate_body_weight(options["body_weight_N"]),
                                            "options['body_weight_N']")
        if randomize and dr:
            rng = self.np_random
            lo, hi = ranges["young_modulus_range_Pa"]
            drawn_young = float(rng.uniform(lo, hi))
            lo, hi = ranges["damping_range_Nms_per_rad"]
            drawn_damping = float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
            lo, hi = ranges["body_weight_range_N"]
            drawn_bw = float(rng.uniform(lo, hi))
            # An explicit per-episode option beats the draw; constructor values do not.
            young = options.get("young_modulus_Pa", drawn_young)
            damping = options.get("damping_Nms_per_rad", drawn_damping)
            body_weight = body_weight if "body_weight_N" in options else drawn_bw
        if young is not None:
            young = v.positive("young_modulus_Pa", young)
        if damping is not None:
            damping = v.non_negative("damping_Nms_per_rad", damping)
        if "stance" in options:
            stance = stance_data(options["stance"])
        elif randomize and len(self._stances) > 1:      # a folder of stances: one drawn per episode
            stance = self._stances[int(self.np_random.integers(len(self._stances)))]
        else:
            stance = self._stance
        body_weight = _episode_body_weight(options.get("body_weight_N"), body_weight, stance)
        return {"design": options.get("design", self._design), "young_modulus_Pa": young,
                "damping_Nms_per_rad": damping, "body_weight_N": body_weight,
                "stance": stance, "domain_randomization": dr}

    def _start_episode(self) -> None:
        p = self._episode
        design = p["design"] if isinstance(p["design"], Design) else load_design(p["design"])
        _check_design(design)
        model = FootModel(design, fidelity=self.fidelity, young_modulus_Pa=p["young_modulus_Pa"],
                          damping_Nms_per_rad=p["damping_Nms_per_rad"], pylon="servo", ground=True,
                          physics_step_s=self.physics_step_s,
                          step_safety=PRESET if self.physics_step_safety is None else self.physics_step_safety,
                          inertia_scale=self.inertia_scale, sole_layer=self.sole_layer,
                          hysteresis=self.hysteresis)
        task = dataclasses.replace(self.task, stance=p["stance"], body_weight_N=p["body_weight_N"])
        task.initialize_episode(model)      # refuses a start outside pylon_angle_range_rad; places the foot
        self.model, self.task = model, task
        self.stance: StanceData = task.stance
        self.body_weight_N = task.body_weight_N
        self.heel_x_m, self.toe_x_m = task.foot_frame.heel_x_m, task.foot_frame.toe_x_m
        self.foot_length_m = task.foot_frame.length_m
        self._times = task.times_s
        self.n_steps = task.n_steps
        self._k = 0
        self.pylon_angle_command_rad = float(task.stance.pylon_angle_rad[0])
        self._load_scale = 1.0
        self._cop_last = self.heel_x_m
        self._ended = False
        self._last_sensors = model.sensors()
        self._last_applied = (0.0, 0.0)
        offset = np.zeros(len(OBSERVATION_CHANNELS))
        scale = np.ones(len(OBSERVATION_CHANNELS))
        for name, off, sc in (("pylon_angle", 0.0, ANGLE_SCALE_RAD),
                              ("pylon_angular_rate", 0.0, self.max_pylon_rate_rad_s),
                              ("grf_vertical", 0.0, self.body_weight_N),
                              ("grf_ap", 0.0, self.body_weight_N),
                              ("cop", self.heel_x_m, self.foot_length_m),
                              ("deflection_back", 0.0, DEFLECTION_SCALE_M),
                              ("deflection_mid", 0.0, DEFLECTION_SCALE_M),
                              ("deflection_front", 0.0, DEFLECTION_SCALE_M),
                              ("reference_cop", self.heel_x_m, self.foot_length_m),
                              ("reference_grf_vertical", 0.0, self.body_weight_N)):
            i = OBSERVATION_NAMES.index(name)
            offset[i], scale[i] = off, sc
        self._norm_offset, self._norm_scale = offset, scale

    # ================================================================ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start a stance phase.

        ``options`` (all optional, this episode only): ``design``,
        ``young_modulus_Pa``, ``damping_Nms_per_rad``, ``body_weight_N``,
        ``stance``, ``domain_randomization`` (bool) and the ranges
        ``young_modulus_range_Pa``, ``damping_range_Nms_per_rad``,
        ``body_weight_range_N``. Without randomisation a parameter comes from
        the options, else from the constructor. With randomisation it comes
        from the options, else it is drawn from its range with
        ``self.np_random`` (so the seed fixes it).
        """
        super().reset(seed=seed)
        self._ended = True              # a reset that fails leaves no episode to step
        self._failed_reset = None
        try:
            if options is not None and not isinstance(options, dict):
                raise ValueError(f"options = {options!r}: expected a dict or None")
            self._episode = self._episode_parameters(options or {}, randomize=True)
            self._start_episode()
        except Exception as exc:
            self._failed_reset = " ".join(str(exc).split()) or type(exc).__name__
            raise
        obs_si = self._observation_si(self._last_sensors)
        info = self._episode_info()
        info["observation_si"] = obs_si
        if self.render_mode == "human":
            self.render()
        return self._observation(obs_si), info

    def step(self, action):
        if self._ended:
            if self._failed_reset is not None:
                raise RuntimeError(f"FootStanceEnv.step: the last reset() failed ({self._failed_reset}); "
                                   "no episode is running: call reset() with valid options first")
            raise RuntimeError("FootStanceEnv.step: the episode has ended (or reset() was never "
                               "called); call reset() first")
        a = self._checked_action(action)
        model, task = self.model, self.task
        k = self._k
        t0, t1 = task.step_interval_s(k)
        rate = float(a[0]) * self.max_pylon_rate_rad_s
        self.pylon_angle_command_rad += rate * (t1 - t0)
        load_scale = 1.0
        if self.load_scale_action:
            lo, hi = self.load_scale_range
            load_scale = lo + 0.5 * (float(a[1]) + 1.0) * (hi - lo)
        applied = task.before_step(model, k, self.pylon_angle_command_rad, vertical_scale=load_scale)
        self._load_scale = load_scale
        self._k = k + 1
        truncated = self._k >= self.n_steps
        try:
            sensors = model.step(t1 - t0)
            obs_si = self._observation_si(sensors)
            if not np.all(np.isfinite(obs_si)):
                raise SimulationDiverged(f"t = {model.time_s:.6f} s: a sensor is not finite")
        except SimulationDiverged as exc:
            self._ended = True
            obs_si = self._observation_si(self._last_sensors, diverged=True)
            info = self._step_info(None, 0.0, {}, a, load_scale, applied)
            info.update(termination_reason="diverged", termination_message=str(exc),
                        observation_si=obs_si)
            return self._observation(obs_si), 0.0, True, False, info
        self._last_sensors = sensors
        self._last_applied = applied
        reason, message = task.termination(sensors, applied)
        reward, terms = task.reward(model, sensors, a, k, healthy=reason is None)
        info = self._step_info(sensors, reward, terms, a, load_scale, applied)
        info.update(termination_reason=reason, termination_message=message, observation_si=obs_si)
        terminated = reason is not None
        self._ended = terminated or truncated
        if self.render_mode == "human":
            self.render()
        return self._observation(obs_si), reward, terminated, truncated and not terminated, info

    def reference_action(self) -> np.ndarray:
        """The action of the scripted reference policy for the next step (float64).

        Its first channel turns the pylon to the reference stance's angle at the
        end of the next step (what ``replay(mode="contact")`` prescribes); the load
        channel, if any, asks for the reference load (scale 1). Stepping the env
        with it reproduces ``replay(mode="contact")`` with the same settings.
        """
        if self._ended:
            raise RuntimeError("FootStanceEnv.reference_action: the episode has ended; call reset() first")
        t0, t1 = self.task.step_interval_s(self._k)
        target = self.task.reference_pylon_angle_rad(t1)
        rate = (target - self.pylon_angle_command_rad) / (t1 - t0)
        action = [rate / self.max_pylon_rate_rad_s]
        if self.load_scale_action:
            lo, hi = self.load_scale_range
            action.append(2.0 * (1.0 - lo) / (hi - lo) - 1.0)
        return np.array(action, dtype=np.float64)

    def render(self):
        if self.render_mode is None:
            gymnasium.logger.warn("FootStanceEnv.render: no render_mode was given at construction "
                                  "(use render_mode='rgb_array' or 'human')")
            return None
        from .render import FootRenderer, display_available
        if self.render_mode == "human" and not display_available():
            return None   # documented: no window without a display, and no frame to draw
        if self._renderer is None:
            self._renderer = FootRenderer(self.width, self.height, human=self.render_mode == "human",
                                          fps=self.metadata["render_fps"])
        frame = self._renderer.draw(self._render_scene())
        if self.render_mode == "rgb_array":
            return frame
        self._renderer.show(frame)
        return None

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ================================================================ pieces
    def _checked_action(self, action) -> np.ndarray:
        try:
            raw = np.asarray(action)
        except (TypeError, ValueError):
            raw = None
        if raw is None or raw.dtype.kind not in "iuf":   # no strings, booleans, complex or objects
            kind = "" if raw is None else {"U": ", not strings", "S": ", not strings", "b": ", not booleans",
                                           "c": ", not complex numbers"}.get(raw.dtype.kind, "")
            raise ValueError(f"action = {action!r}: expected an array of shape {self.action_space.shape} "
                             f"of real numbers{kind}")
        a = raw.astype(np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action has shape {a.shape}: expected {self.action_space.shape} "
                             f"({'pylon rate, load scale' if self.load_scale_action else 'pylon rate'})")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action = {a.tolist()}: NaN and inf are not allowed")
        return np.clip(a, -1.0, 1.0)

    def _observation_si(self, s: Sensors, diverged: bool = False) -> np.ndarray:
        cop = cop_in_foot_frame(self.model, s.cop_x_m) if not diverged else None
        if cop is not None and math.isfinite(cop):
            self._cop_last = cop
        k = min(self._k, self.n_steps - 1)
        cop_ref, fy_ref = self.task.reference(self.task.step_middle_s(k))
        d = s.deflection_m
        return np.array([s.pylon_angle_rad, s.pylon_angular_rate_rad_s, s.grf_vertical_N,
                         s.grf_horizontal_N, self._cop_last, float(s.in_contact), d["back"], d["mid"],
                         d["front"], self._times[self._k] / self.stance.duration_s, cop_ref, fy_ref,
                         self._load_scale], dtype=np.float64)

    def _observation(self, obs_si: np.ndarray) -> np.ndarray:
        obs = (obs_si - self._norm_offset) / self._norm_scale if self.normalize_observation else obs_si
        return np.clip(obs, self._obs_low, self._obs_high).astype(np.float32)

    def _episode_info(self) -> dict:
        p = self._episode
        return {"young_modulus_Pa": self.model.young_modulus_Pa, "damping_Nms_per_rad": self.model.damping,
                "body_weight_N": self.body_weight_N, "design": self.model.design.name,
                "physics_step_s": self.model.physics_step_s, "n_steps": self.n_steps,
                "domain_randomization": p["domain_randomization"], "time_s": 0.0}

    def _step_info(self, s: Sensors | None, reward: float, terms: dict, a: np.ndarray,
                   load_scale: float, applied: tuple[float, float]) -> dict:
        info = {name: 0.0 for name in (*stance_task.REWARD_TERMS, *stance_task.REWARD_ERRORS)}
        info.update(terms)
        info.update(time_s=float(self._times[self._k]), step=self._k,
                    pylon_angle_command_rad=self.pylon_angle_command_rad, load_scale=load_scale,
                    pylon_load_N=np.array(applied, dtype=np.float64), action_applied=a.copy())
        return info

    def _render_scene(self) -> dict:
        """World-frame drawing data read from the model (no computation of its own)."""
        m = self.model
        o = m.outline()
        n = len(o.laminas)
        segments = [(tuple(a), tuple(b), 2 * r, lamina) for (a, b), r, lamina
                    in zip(o.capsules_m[:n].tolist(), o.radii_m[:n].tolist(), o.laminas)]
        # the sole layer, as blocks of its thickness
        segments += [(tuple(a), tuple(b), m.sole_layer.thickness_m, "sole layer")
                     for a, b in o.pad_blocks_m.tolist()]
        pylon = [tuple(p) for p in o.pylon_axis_m.tolist()]
        # the pylon's adapter: rigid from the pylon's axis bottom to the keel's proximal node
        attachment = [pylon[0], segments[0][0]] if m.design.base.kind == "pylon" else []
        s = self._last_sensors
        return {"segments": segments, "pylon": pylon, "pylon_attachment": attachment,
                "ground_y": m.ground_height_m,
                "cop_x": s.cop_x_m, "grf": (s.grf_horizontal_N, s.grf_vertical_N),
                "body_weight_N": self.body_weight_N, "time_s": m.time_s,
                "phase": self._times[self._k] / self.stance.duration_s,
                "markers": dict(s.markers_m), "synthetic": self.stance.synthetic}


# ==================================================================== helpers
def accepted_arguments() -> list[str]:
    """Keyword arguments accepted by :class:`FootStanceEnv` (and ``gymnasium.make``)."""
    params = inspect.signature(FootStanceEnv.__init__).parameters
    return [n for n, p in params.items() if p.kind == p.KEYWORD_ONLY]


def _flag(name: str, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} = {value!r}: expected True or False")
    return bool(value)


def _range(name: str, value, positive: bool) -> tuple[float, float]:
    if not isinstance(value, (tuple, list, np.ndarray)) or len(value) != 2:
        raise ValueError(f"{name} = {value!r}: expected (low, high)")
    check = v.positive if positive else v.finite
    lo, hi = check(f"{name}[0]", value[0]), check(f"{name}[1]", value[1])
    if lo > hi:
        raise ValueError(f"{name} = {value!r}: low must be <= high")
    return lo, hi


MAX_FRAME_PX = 4096     # a frame side; 4096 x 4096 RGB is 48 MB


def _frame_size(name: str, value) -> int:
    size = v.positive_int(name, value, minimum=16)
    if size > MAX_FRAME_PX:
        raise ValueError(f"{name} = {value!r}: at most {MAX_FRAME_PX} px")
    return size


def _angle_range(name: str, value) -> tuple[float, float]:
    """A pylon-angle range within ±π/2 rad (a stance CSV's limits: radians, not degrees)."""
    lo, hi = _range(name, value, positive=False)
    if max(abs(lo), abs(hi)) > math.pi / 2:
        raise ValueError(f"{name} = {value!r}: expected angles within ±1.5708 rad (radians, not degrees)")
    return lo, hi


def _body_weight_range(name: str, value) -> tuple[float, float]:
    """A body-weight range whose ends pass :func:`check_body_weight` (a range in kg warns once)."""
    lo, hi = _range(name, value, positive=True)
    check_body_weight(lo, f"{name}[0]")
    if hi >= BODY_WEIGHT_KG_HINT_N:          # below it, the low end has warned already
        check_body_weight(hi, f"{name}[1]")
    return lo, hi


def _check_design(design: Design) -> None:
    if design.base.kind != "pylon":
        raise ValueError(f"design = {design.name!r}: FootStanceEnv needs a design with a pylon base, "
                         f"not {design.base.kind!r}")
    names = {m.name for m in design.markers}
    missing = [n for n in MARKER_NAMES_FOOT if n not in names]
    if missing:
        raise ValueError(f"design = {design.name!r}: FootStanceEnv needs the markers {missing} "
                         "for the deflections")


def _stances(value) -> list[StanceData]:
    """The stances of the ``stance`` argument: one (data, a file, None) or several (a folder of
    stance CSVs, or a list of stances and files)."""
    from ..stance.stances import stance_files
    if isinstance(value, (list, tuple)):
        if not value:
            raise ValueError("stance = []: give at least one stance")
        out = []
        for item in value:
            out += _stances(item)
        return out
    if isinstance(value, (str, Path)) and Path(value).is_dir():
        return [stance_data(p) for p in stance_files(value)]
    return [stance_data(value)]


def _episode_body_weight(option, default, stance: StanceData) -> float:
    """An episode's body weight: the reset option, else the constructor's (or its draw), else the
    stance's own (its file's header), else 80 kg; every one passes the constructor's checks."""
    for value in (option, default, stance.body_weight_N):
        if value is not None:
            return check_body_weight(validate_body_weight(value))
    return DEFAULT_BODY_WEIGHT_N
