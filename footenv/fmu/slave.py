"""FMI co-simulation semantics (2.0 and 3.0) of the FootProsthesis FMU over :class:`footenv.model.FootModel`.

:class:`FootSlave` is the whole behaviour of the FMU, free of any binding: the
native FMI libraries (``native/footprosthesis.c``, FMI 2.0, and
``native/footprosthesis3.c``, FMI 3.0) forward each FMI call to it through
:mod:`footenv.fmu.worker`, and tests may call it directly. The methods carry the
FMI 2.0 names; FMI 3.0 differs only where ``fmi_version=3`` says (value reference
0 is the independent variable time), and its messages name the FMI 3.0 functions
(:meth:`FootSlave.function`: ``fmi3SetFloat64``, not ``fmi2SetReal``). Each method returns normally (OK, or
Warning when it logged a warning) or raises
:class:`FmiError`, whose ``status`` is the FMI status and whose message is
logged; an error leaves the instance as it was before the call, so the master
may go on, reset, restore a state, or terminate and free it.

Model and inputs: ``exitInitializationMode`` builds a ``FootModel`` with
``pylon="servo"`` from the parameters and places the foot at the pylon angle.
``young_modulus`` and ``damping`` replace the design's own material values only
when the master set them; otherwise the design's values are used (their start
values are those of the shipped variflex design, which another design file need
not share), and after initialisation both read back the values the model uses.
Each ``doStep`` hands the inputs to the model (``set_pylon_angle``,
``set_pylon_force((-horizontal_load, -vertical_load))``) and calls
``FootModel.step`` with the communication step. These are the only calls on the
model, so a run through the FMU is the same computation as the same calls made
directly.

FMU state (``fmi2GetFMUstate``/``fmi2SetFMUstate``, serialisable): the phase,
the variables' values and which material parameters the master set (JSON), and
the model, pickled: a pickled
``FootModel`` continues bit-identically (see ``FootModel.__getstate__``), so a
restored state, in this instance or a fresh one, repeats the saved run bit for
bit. Taking the copy makes the original solve its contacts in the copy's order
from then on, which changes a run that saves states from one that never does by
the solver's rounding only (measured: 2e-16 relative over 40 steps). A state is
for the same footenv and pymunk versions, and, being a pickle, is to be restored
only from a trusted source (as any FMU state: the master saved it).
"""

from __future__ import annotations

import json
import math
import pickle
import struct
from enum import IntEnum

from footenv.chain.configurations import CONFIGURED
from footenv.physics.hysteresis import check_hysteresis
from footenv.physics.model import FootModel, SimulationDiverged

from .interface import BY_VR, MODEL_NAME, TIME, check_worker_timeout, start_values, worker_timeout_default

STATE_MAGIC = b"FOOTFMU7"   # bumped when the saved state changes (4: worker_timeout, the last successful time; 5: the shell's dashpots; 6: the contact reader's stale impulses; 7: the shell's mass and its two dampings)
TIME_VR = TIME.vr      # FMI 3.0: the independent variable
# parameters that, when the master leaves them unset, take the design's own value: name -> FootModel argument
_DESIGN_VALUES = {"young_modulus": "young_modulus_Pa", "damping": "damping_Nms_per_rad"}
_CONFIGURED_VALUES = ("sole_layer", "hysteresis")     # left unset: the default configuration's
_DEFLECTION_KEYS = ("back", "mid", "front")
# FMI 2.0 function name (without "fmi2") -> its FMI 3.0 counterpart, where the name differs
_FMI3_FUNCTIONS = {"SetupExperiment": "EnterInitializationMode", "GetReal": "GetFloat64",
                   "SetReal": "SetFloat64", "GetInteger": "GetInt32", "SetInteger": "SetInt32",
                   "GetFMUstate": "GetFMUState", "SetFMUstate": "SetFMUState"}
_OUTPUTS = ("grf_vertical", "grf_horizontal", "cop_x", "deflection_back", "deflection_mid",
            "deflection_front", "pylon_moment", "ankle_x", "ankle_y", "in_contact")


class Status(IntEnum):
    OK = 0
    WARNING = 1
    DISCARD = 2
    ERROR = 3
    FATAL = 4


class Phase(IntEnum):
    INSTANTIATED = 0
    INITIALIZATION = 1
    STEP = 2
    TERMINATED = 3


class FmiError(Exception):
    """An FMI call failed with ``status`` (Status.ERROR unless said otherwise)."""

    def __init__(self, message: str, status: Status = Status.ERROR):
        super().__init__(message)
        self.status = status


class FootSlave:
    """One FMU instance (see module doc). ``log(status, category, message)`` receives
    warnings and information; errors travel as :class:`FmiError`."""

    def __init__(self, instance_name: str = MODEL_NAME, log=None, fmi_version: int = 2):
        self.instance_name = instance_name
        self.fmi_version = fmi_version
        self._log = log or (lambda status, category, message: None)
        self._reset()

    def function(self, name: str) -> str:
        """The FMI function ``name`` (its FMI 2.0 name without "fmi2", e.g. "SetReal") as this
        instance's standard spells it: fmi2SetReal, or fmi3SetFloat64."""
        if self.fmi_version == 3:
            return "fmi3" + _FMI3_FUNCTIONS.get(name, name)
        return "fmi2" + name

    # ------------------------------------------------------------ life cycle
    def _reset(self) -> None:
        self.values: dict[str, float | bool | str] = dict(start_values())
        self.values["worker_timeout"] = worker_timeout_default()
        self.values.update({name: 0.0 for name in _OUTPUTS})
        self.values["in_contact"] = False
        self.overridden: set[str] = set()    # the _DESIGN_VALUES and _CONFIGURED_VALUES parameters the master set
        self.phase = Phase.INSTANTIATED
        self.start_time_s = 0.0
        self.model: FootModel | None = None
        self.diverged: str | None = None
        self.successful_time_s = 0.0   # the time of the outputs: a diverged step does not reach its end

    def reset(self) -> None:
        """fmi2Reset: back to the start values, as after instantiation."""
        self._reset()

    def _require(self, call: str, *phases: Phase) -> None:
        if self.phase not in phases:
            allowed = " or ".join(p.name.lower() for p in phases)
            raise FmiError(f"{self.function(call)}: not allowed in the {self.phase.name.lower()} state "
                           f"(only {allowed})")

    def setup_experiment(self, tolerance_defined, tolerance, start_time, stop_time_defined, stop_time) -> None:
        """fmi2SetupExperiment: the start time (the tolerance is not used)."""
        self._require("SetupExperiment", Phase.INSTANTIATED)
        call = self.function("SetupExperiment")
        if not math.isfinite(start_time):
            raise FmiError(f"{call}: startTime = {start_time!r}: expected a finite number")
        if stop_time_defined and not (math.isfinite(stop_time) and stop_time >= start_time):
            raise FmiError(f"{call}: stopTime = {stop_time!r}: expected a finite number "
                           f">= startTime = {start_time!r}")
        self.start_time_s = self.successful_time_s = float(start_time)

    def enter_initialization_mode(self) -> None:
        """fmi2EnterInitializationMode."""
        self._require("EnterInitializationMode", Phase.INSTANTIATED)
        self.phase = Phase.INITIALIZATION

    def exit_initialization_mode(self) -> None:
        """fmi2ExitInitializationMode: build the model from the parameters and place the foot
        at the pylon angle; on error the instance stays in initialisation mode."""
        self._require("ExitInitializationMode", Phase.INITIALIZATION)
        model = self._build_model()
        model.place(self.values["pylon_angle"])
        sensors = model.sensors()
        missing = [k for k in _DEFLECTION_KEYS if k not in sensors.deflection_m]
        if missing:
            raise FmiError(f"{self.function('ExitInitializationMode')}: design {model.design.name!r} lacks the markers "
                           "TibiaUpFront, FootBack, FootMid and FootFront that the deflection outputs need")
        self.model, self.diverged = model, None
        self.values["young_modulus"], self.values["damping"] = model.young_modulus_Pa, model.damping
        self._publish(sensors)
        self.successful_time_s = self.time_s
        self.phase = Phase.STEP

    def model_arguments(self) -> dict:
        """FootModel's keyword arguments from the parameters (the timing benchmark builds its model from
        them too); an unset material parameter
        is None, the design's own value."""
        values = self.values
        arguments = {argument: values[name] if name in self.overridden else None
                     for name, argument in _DESIGN_VALUES.items()}
        # the foot's losses and contact: the master's values, else the default configuration's
        # (whose sole layer a design without sole segments does not get)
        arguments.update(pylon="servo", fidelity=values["fidelity"],
                         sole_layer=values["sole_layer"] if "sole_layer" in self.overridden else CONFIGURED,
                         hysteresis=values["hysteresis"] if "hysteresis" in self.overridden else CONFIGURED,
                         physics_step_s=None if values["physics_step"] == 0.0 else values["physics_step"])
        return arguments

    def _build_model(self) -> FootModel:
        values = self.values
        try:
            model = FootModel(values["design"], **self.model_arguments())
        except (ValueError, TypeError, OSError) as exc:
            described = ", ".join(
                f"{name} = the design's own" if name in _DESIGN_VALUES and name not in self.overridden
                else f"{name} = {values[name]!r}"
                for name in ("design", "young_modulus", "damping", "physics_step", "fidelity", "sole_layer",
                             "hysteresis"))
            raise FmiError(f"{self.function('ExitInitializationMode')}: cannot build the foot model from the parameters "
                           f"{described}: {exc}") from None
        limit = model.stability.stable_step_limit_s
        if model.physics_step_s > limit:
            self._log(Status.WARNING, "logStatusWarning",
                      f"physics_step = {model.physics_step_s:g} s is above the stability limit "
                      f"2/omega_max = {limit:g} s: the simulation will likely diverge")
        return model

    def do_step(self, current_time: float, step_size: float) -> None:
        """fmi2DoStep: the inputs to the model, one ``FootModel.step`` of ``step_size``."""
        self._require("DoStep", Phase.STEP)
        call = self.function("DoStep")
        if self.diverged is not None:
            raise FmiError(f"{call}: the simulation diverged earlier ({self.diverged}); restore an "
                           "earlier FMU state or reset the FMU")
        if not (math.isfinite(step_size) and step_size > 0.0):
            raise FmiError(f"{call}: communicationStepSize = {step_size!r}: must be a finite number > 0")
        now = self.time_s
        if not (math.isfinite(current_time) and abs(current_time - now) <= 1e-9 * max(1.0, abs(now))):
            raise FmiError(f"{call}: currentCommunicationPoint = {current_time!r} s, but the FMU is at "
                           f"{now!r} s: it steps only forward from where it is (to go back, restore a "
                           "saved FMU state)")
        inputs = (self.values["pylon_angle"], self.values["vertical_load"], self.values["horizontal_load"])
        try:
            sensors = self.advance(self.model, *inputs, step_size)
        except SimulationDiverged as exc:
            self.diverged = str(exc)
            raise FmiError(f"{call}: the simulation diverged ({exc}); outputs keep the values of "
                           f"t = {now!r} s. Restore an earlier FMU state or reset the FMU.") from None
        except ValueError as exc:    # refused before stepping (e.g. too many substeps): nothing changed
            raise FmiError(f"{call}: {exc}") from None
        self._publish(sensors)
        self.successful_time_s = self.time_s

    @staticmethod
    def advance(model: FootModel, angle, vertical_load, horizontal_load, step_size):
        """One communication step of the model: the inputs applied, then ``model.step``."""
        model.set_pylon_angle(angle)
        model.set_pylon_force((-horizontal_load, -vertical_load))
        return model.step(step_size)

    def terminate(self) -> None:
        """Allowed in any state (so that a master may always terminate, then free)."""
        self.phase = Phase.TERMINATED

    @property
    def time_s(self) -> float:
        return self.start_time_s + (self.model.time_s if self.model is not None else 0.0)

    def _publish(self, s) -> None:
        """Copy the model's sensors to the output variables."""
        out = self.values
        out["grf_vertical"], out["grf_horizontal"] = s.grf_vertical_N, s.grf_horizontal_N
        out["ankle_x"], out["ankle_y"] = float(s.ankle_m[0]), float(s.ankle_m[1])
        out["cop_x"] = s.cop_x_m if s.cop_x_m is not None else out["ankle_x"]
        out["in_contact"] = bool(s.in_contact)
        for key in _DEFLECTION_KEYS:
            out[f"deflection_{key}"] = s.deflection_m[key]
        out["pylon_moment"] = s.pylon_moment_Nm

    # -------------------------------------------------------------- variables
    def _variables(self, call: str, kind: str, refs) -> list:
        found = []
        for vr in refs:
            var = BY_VR.get(vr)
            if var is None or var.type != kind:
                names = ", ".join(f"{v.vr} ({v.name})" for v in BY_VR.values() if v.type == kind) or "none"
                spelled = "Float64" if kind == "Real" and self.fmi_version == 3 else kind
                raise FmiError(f"{call}: unknown value reference {vr} for a {spelled} variable "
                               f"(the {spelled} variables are {names})")
            found.append(var)
        return found

    def get(self, kind: str, refs) -> list:
        """fmi2Get<kind> for the value references ``refs``."""
        call = self.function(f"Get{kind}")
        if self.fmi_version == 3 and kind == "Real" and TIME_VR in refs:   # the independent variable
            return [self.successful_time_s if vr == TIME_VR else self.get(kind, [vr])[0] for vr in refs]
        return [self.values[var.name] for var in self._variables(call, kind, refs)]

    def set(self, kind: str, refs, values) -> None:
        """Set all or nothing: every value is checked before any is taken."""
        call = self.function(f"Set{kind}")
        if self.fmi_version == 3 and kind == "Real" and TIME_VR in refs:
            raise FmiError(f"{call}: time (value reference {TIME_VR}) is the independent variable; it cannot be set")
        variables = self._variables(call, kind, refs)
        checked = []
        for var, value in zip(variables, values):
            if var.causality == "output":
                raise FmiError(f"{call}: {var.name} is an output; it cannot be set")
            if var.causality == "parameter" and self.phase not in (Phase.INSTANTIATED, Phase.INITIALIZATION):
                raise FmiError(f"{call}: parameter {var.name} is fixed: set it before "
                               f"{self.function('ExitInitializationMode')} (or reset the FMU first)")
            if var.causality == "input" and self.phase == Phase.TERMINATED:
                raise FmiError(f"{call}: input {var.name} cannot be set after {self.function('Terminate')}")
            if kind == "Real":
                value = float(value)
                if not math.isfinite(value):
                    raise FmiError(f"{call}: {var.causality} {var.name} = {value!r}: expected a finite number "
                                   "(NaN and inf are not allowed); the value was not taken")
                if var.name in ("young_modulus",) and value <= 0.0:
                    raise FmiError(f"{call}: parameter young_modulus = {value!r} Pa: must be > 0")
                if var.name in ("damping", "physics_step") and value < 0.0:
                    raise FmiError(f"{call}: parameter {var.name} = {value!r} {var.unit}: must be >= 0")
                if var.name == "hysteresis":
                    try:
                        check_hysteresis(value)
                    except ValueError as exc:
                        raise FmiError(f"{call}: parameter {exc}; the value was not taken") from None
                if var.name == "worker_timeout":
                    try:
                        check_worker_timeout(value)
                    except ValueError as exc:
                        raise FmiError(f"{call}: {exc}") from None
            elif kind == "String" and not value:
                raise FmiError(f"{call}: parameter {var.name} = {value!r}: expected a non-empty string")
            checked.append((var.name, value))
        self.values.update(checked)
        self.overridden.update(name for name, _ in checked if name in _DESIGN_VALUES or name in _CONFIGURED_VALUES)

    # ------------------------------------------------------------------ state
    def get_state(self) -> bytes:
        """The FMU state as bytes (see module doc): magic, a JSON header, the pickled model."""
        header = {"model": MODEL_NAME, "phase": int(self.phase), "start_time_s": self.start_time_s,
                  "values": self.values, "overridden": sorted(self.overridden), "diverged": self.diverged,
                  "successful_time_s": self.successful_time_s}
        text = json.dumps(header, allow_nan=False).encode()
        model = pickle.dumps(self.model, protocol=pickle.HIGHEST_PROTOCOL) if self.model is not None else b""
        return STATE_MAGIC + struct.pack("<I", len(text)) + text + model

    def set_state(self, state: bytes) -> None:
        """Restore a state from :meth:`get_state`, of this or of another instance; all or nothing."""
        try:
            if state[:len(STATE_MAGIC)] != STATE_MAGIC:
                raise ValueError(f"it does not start with {STATE_MAGIC.decode()} (another footenv version?)")
            at = len(STATE_MAGIC)
            (size,) = struct.unpack_from("<I", state, at)
            header = json.loads(bytes(state[at + 4:at + 4 + size]))
            phase = Phase(header["phase"])
            values = header["values"]
            if set(values) != set(self.values):
                raise ValueError("its variables are not this FMU's (built by another footenv version?)")
            overridden = set(header["overridden"])
            float(header["successful_time_s"])
            if not overridden <= set(_DESIGN_VALUES) | set(_CONFIGURED_VALUES):
                raise ValueError(f"its set parameters {sorted(overridden)} are not this FMU's")
            rest = bytes(state[at + 4 + size:])
            model = pickle.loads(rest) if rest else None
            if (phase == Phase.STEP and model is None) or \
                    (phase in (Phase.INSTANTIATED, Phase.INITIALIZATION) and model is not None) or \
                    (model is not None and not isinstance(model, FootModel)):
                raise ValueError("its model does not match its phase")
        except (ValueError, KeyError, TypeError, struct.error, pickle.UnpicklingError, EOFError,
                AttributeError, ImportError) as exc:
            raise FmiError(f"{self.function('SetFMUstate')}: not a FootProsthesis FMU state: {exc}") from None
        self.values, self.phase, self.model, self.overridden = dict(values), phase, model, overridden
        self.start_time_s, self.diverged = float(header["start_time_s"]), header["diverged"]
        self.successful_time_s = float(header["successful_time_s"])

    # ----------------------------------------------------------------- status
    def last_successful_time(self) -> float:
        """fmi2LastSuccessfulTime (FMI 3.0: fmi3DoStep's lastSuccessfulTime): the end of the last step
        that succeeded, the time the outputs hold (after a diverged step, not that step's end)."""
        return self.successful_time_s

    def terminated(self) -> bool:
        """fmi2Terminated: true once the simulation diverged (nothing more can be computed)."""
        return self.diverged is not None
