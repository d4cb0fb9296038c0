"""FootProsthesis: the footenv foot model as an FMI 2.0 co-simulation slave (PythonFMU).

:mod:`fmu.build` packs this slave into ``FootProsthesis.fmu``. The FMU carries
no simulator of its own: its packed script imports this module, and with it
``footenv``, from the Python interpreter that loads the FMU, so that
interpreter needs ``footenv`` installed (``pip install footenv``, or the
checkout with ``pip install -e .``). Without it, instantiation fails with a
message that says so.

The slave is a thin face on :class:`footenv.model.FootModel` with
``pylon="servo"``: ``exitInitializationMode`` builds the model from the
parameters and places the foot at the initial ``pylon_angle``; every
``doStep`` hands the inputs to the model and calls ``FootModel.step`` with the
communication step, which the model splits into equal substeps no longer than
the physics step (so the communication step need not be a multiple of it).
``fmi2Reset`` gives a new slave with the start values (PythonFMU re-creates it).

Variables (SI units; directions: x forward, y up, angles counter-clockwise)
--------------------------------------------------------------------------

=================  ==========  =========  ====================================================
name               causality   unit       meaning
=================  ==========  =========  ====================================================
pylon_angle        input       rad        prescribed pylon angle from the design pose,
                                          positive = foot ahead of the shank (heel strike);
                                          the servo ramps to it over the next step
vertical_load      input       N          load of the body on the pylon, positive downward
horizontal_load    input       N          load of the body on the pylon, positive backward (-x)
grf_vertical       output      N          ground on foot, +y, mean over the last step
grf_horizontal     output      N          ground on foot, +x, mean over the last step
cop_x              output      m          centre of pressure on the ground (world x)
deflection_back    output      m          TibiaUpFront-FootBack distance minus unloaded
deflection_mid     output      m          TibiaUpFront-FootMid distance minus unloaded
deflection_front   output      m          TibiaUpFront-FootFront distance minus unloaded
pylon_moment       output      N.m        moment of the angle servo on the pylon
ankle_x, ankle_y   output      m          world position of the ankle point
in_contact         output      -          the foot touched the ground during the last step
young_modulus      parameter   Pa         laminas' Young's modulus (replaces the design's)
damping            parameter   N.m.s/rad  joint damping (replaces the design's)
design             parameter   -          shipped design name or design file path
physics_step       parameter   s          largest physics substep; 0 = stability default
=================  ==========  =========  ====================================================

The two loads are signed so that, in equilibrium, ``grf_vertical`` equals
``vertical_load`` and ``grf_horizontal`` equals ``horizontal_load``: the force
on the pylon is ``(-horizontal_load, -vertical_load)``, the same force as
:func:`footenv.protocols.replay.pylon_load_N` gives for a stance whose GRF is
(``horizontal_load``, ``vertical_load``). ``cop_x`` is undefined without
contact; it then equals ``ankle_x`` and ``in_contact`` is false.

Errors
------
A bad input (NaN, inf), a parameter the model refuses (e.g. a negative
``young_modulus``, an unknown ``design``) or a diverging simulation makes the
FMI call fail; the message is logged through the FMI logger (when the master
turned logging on) and through Python's ``logging`` (logger ``footenv.fmu``,
shown on stderr by default). PythonFMU turns every exception raised by a slave
into ``fmi2Fatal``; the slave stays usable for ``fmi2Terminate``,
``fmi2Reset`` and ``fmi2FreeInstance``. The outputs keep their last valid
values; they never become NaN.
"""

from __future__ import annotations

import ctypes
import functools
import logging
import sys
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status

import footenv
from footenv import validation as v
from footenv.design import load_design
from footenv.model import FootModel, SimulationDiverged

MODEL_NAME = "FootProsthesis"
_LOG = logging.getLogger("footenv.fmu")
_REFERENCE_DESIGN = "variflex"
_DEFLECTION_KEYS = ("back", "mid", "front")

# FMI 2.0 unit name -> exponents of the SI base units (modelDescription UnitDefinitions)
UNITS = {
    "rad": {"rad": 1},
    "m": {"m": 1},
    "s": {"s": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
}

DESCRIPTION = (
    "Passive carbon-fibre prosthetic foot (Vari-Flex-like design, lumped-parameter pymunk model) "
    "loaded through its pylon, on flat ground. Needs a Python interpreter with the footenv package "
    "installed on the host (pip install footenv): the FMU imports footenv from the Python that loads "
    "it. Generated by footenv " + footenv.__version__ + " with PythonFMU.")


class FmuError(RuntimeError):
    """An FMI call of the FootProsthesis slave failed; the message says why."""


class _UnitReal(Real):
    """A PythonFMU Real with a ``unit`` attribute (PythonFMU 0.7 writes none)."""

    def __init__(self, name: str, unit: str, **kwargs):
        super().__init__(name, **kwargs)
        if unit not in UNITS:
            raise ValueError(f"unit = {unit!r}: not in UNITS ({', '.join(UNITS)})")
        self.unit = unit

    def to_xml(self):
        node = super().to_xml()
        node.find("Real").set("unit", self.unit)
        return node


def _fmi_text(message: str) -> str:
    """The FMI logger treats a message as a printf format: write a literal '%' as '%%'."""
    return message.replace("%", "%%")


def _survive_pythonfmu_cleanup(slave: "FootProsthesis") -> None:
    """Keep the slave alive through PythonFMU's release of it after an exception.

    When a slave method raises, PythonFMU (0.6.5 to 0.7.0, ``PySlaveInstance::
    handle_py_exception`` -> ``cleanPyObject``) releases its references to the
    slave class, the slave and its log queue, and releases them again when the
    instance is freed. Without one extra reference each, the next FMI call on the
    instance (terminate, free) reads freed memory and crashes the master.
    """
    for obj in (type(slave), slave, slave.log_queue):
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))


def _drop_repeated_path(folder: str) -> None:
    """PythonFMU puts the FMU's resources folder at the front of sys.path at every
    instantiation; keep one copy so that sys.path does not grow with each instance."""
    kept, seen = [], False
    for entry in sys.path:
        if entry == folder:
            if seen:
                continue
            seen = True
        kept.append(entry)
    sys.path[:] = kept


def _fmi_call(function: str):
    """Report any exception of an FMI entry point as a logged, readable error."""
    def wrap(method):
        @functools.wraps(method)
        def call(self, *args):
            try:
                return method(self, *args)
            except FmuError:
                raise
            except Exception as exc:  # every failure of the model becomes an FMI error
                self._fail(f"{function}: {exc}")
        return call
    return wrap


class FootProsthesis(Fmi2Slave):
    """FMI 2.0 co-simulation slave around :class:`footenv.model.FootModel` (see module doc)."""

    author = "footenv"
    description = DESCRIPTION
    license = "MIT"
    version = footenv.__version__
    default_experiment = DefaultExperiment(start_time=0.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # PythonFMU's native layer passes its logger; a Python caller does not
        self._native = "logger" in kwargs
        if self._native and self.resources:
            _drop_repeated_path(self.resources)
        material = load_design(_REFERENCE_DESIGN).material
        self._model: FootModel | None = None
        self._failed: str | None = None
        self._start_time_s = 0.0
        self.pylon_angle = 0.0
        self.vertical_load = 0.0
        self.horizontal_load = 0.0
        self.young_modulus = float(material.young_modulus_Pa)
        self.damping = float(material.damping_Nms_per_rad)
        self.design = _REFERENCE_DESIGN
        self.physics_step = 0.0
        self.grf_vertical = self.grf_horizontal = self.cop_x = 0.0
        self.deflection_back = self.deflection_mid = self.deflection_front = 0.0
        self.pylon_moment = self.ankle_x = self.ankle_y = 0.0
        self.in_contact = False
        self._register_variables()

    # ------------------------------------------------------------ variables
    def _register_variables(self) -> None:
        for name, unit, text in (
            ("pylon_angle", "rad", "Prescribed pylon angle from the design pose, counter-clockwise positive "
                                   "(positive = foot ahead of the shank, as at heel strike). Its value at "
                                   "exitInitializationMode places the foot; in each doStep the angle servo "
                                   "ramps from the current angle to it, reaching it at the end of the step."),
            ("vertical_load", "N", "Load the body puts on the pylon (at the design's load point), vertical "
                                   "component, positive downward; in equilibrium grf_vertical equals it."),
            ("horizontal_load", "N", "Load the body puts on the pylon, horizontal component, positive "
                                     "backward (-x); in equilibrium grf_horizontal equals it."),
        ):
            self.register_variable(_UnitReal(
                name, unit, description=text, causality=Fmi2Causality.input,
                variability=Fmi2Variability.continuous, setter=self._input_setter(name)))
        for name, unit, text in (
            ("grf_vertical", "N", "Ground reaction force on the foot, vertical (+y up), mean over the last "
                                  "communication step."),
            ("grf_horizontal", "N", "Ground reaction force on the foot, horizontal (+x forward), mean over "
                                    "the last communication step."),
            ("cop_x", "m", "Centre of pressure on the ground, world x (+x forward), over the last "
                           "communication step; equals ankle_x when the foot is not in contact."),
            ("deflection_back", "m", "Distance from marker TibiaUpFront to FootBack minus its unloaded value."),
            ("deflection_mid", "m", "Distance from marker TibiaUpFront to FootMid minus its unloaded value."),
            ("deflection_front", "m", "Distance from marker TibiaUpFront to FootFront minus its unloaded value."),
            ("pylon_moment", "N.m", "Moment the angle servo applies to the pylon, counter-clockwise positive, "
                                    "mean over the last communication step."),
            ("ankle_x", "m", "World x of the ankle point on the pylon."),
            ("ankle_y", "m", "World y of the ankle point on the pylon (ground at y = 0)."),
        ):
            self.register_variable(_UnitReal(
                name, unit, description=text, causality=Fmi2Causality.output,
                variability=Fmi2Variability.continuous, setter=self._read_only(name)))
        self.register_variable(Boolean(
            "in_contact", description="Whether the foot touched the ground during the last communication step.",
            causality=Fmi2Causality.output, variability=Fmi2Variability.discrete,
            setter=self._read_only("in_contact")))
        for name, unit, text in (
            ("young_modulus", "Pa", "Young's modulus of the laminas; replaces the design's value. The start "
                                    "value is that of the shipped variflex design."),
            ("damping", "N.m.s/rad", "Damping of every joint; replaces the design's value. The start value "
                                     "is that of the shipped variflex design."),
            ("physics_step", "s", "Largest physics substep; each doStep is split into equal substeps no "
                                  "longer than this. 0 = the model's default from its stability estimate."),
        ):
            self.register_variable(_UnitReal(
                name, unit, description=text, causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.fixed, initial=Fmi2Initial.exact,
                setter=self._parameter_setter(name, float)))
        self.register_variable(String(
            "design", description="Shipped design name (variflex) or path of a footenv design JSON file on "
                                  "the host; the design must have a pylon base.",
            causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed, initial=Fmi2Initial.exact,
            setter=self._parameter_setter("design", str)))

    def _input_setter(self, name: str):
        def set_input(value):
            setattr(self, name, v.finite(f"input {name}", value))
        return set_input

    def _parameter_setter(self, name: str, kind):
        def set_parameter(value):
            if self._model is not None:
                raise ValueError(f"parameter {name} is fixed: set it before exitInitializationMode "
                                 "(or reset the FMU first)")
            setattr(self, name, kind(value))
        return set_parameter

    @staticmethod
    def _read_only(name: str):
        def refuse(value):
            raise ValueError(f"{name} is an output; it cannot be set")
        return refuse

    def to_xml(self, model_options=None):
        """PythonFMU's modelDescription plus what FMI 2.0 asks and PythonFMU 0.7 leaves out:
        UnitDefinitions for the variables' units, and ModelStructure/InitialUnknowns
        (the outputs, computed in exitInitializationMode)."""
        root = super().to_xml(model_options or {})
        structure = root.find("ModelStructure")
        outputs = structure.find("Outputs")
        if outputs is not None and structure.find("InitialUnknowns") is None:
            initial = SubElement(structure, "InitialUnknowns")
            for unknown in outputs:
                SubElement(initial, "Unknown", {"index": unknown.get("index")})
        units = Element("UnitDefinitions")
        used = sorted({var.unit for var in self.vars.values() if isinstance(var, _UnitReal)})
        for unit in used:
            node = SubElement(units, "Unit", {"name": unit})
            SubElement(node, "BaseUnit", {k: str(e) for k, e in UNITS[unit].items()})
        # the FMI 2.0 schema puts UnitDefinitions right after the CoSimulation element
        position = list(root).index(root.find("CoSimulation")) + 1
        root.insert(position, units)
        return root

    # -------------------------------------------------------------- errors
    def _fail(self, message: str):
        text = f"{MODEL_NAME} instance {self.instance_name!r}: {message}"
        _LOG.error(text)
        self.log(_fmi_text(message), Fmi2Status.error)
        if self._native:
            _survive_pythonfmu_cleanup(self)
            raise FmuError(_fmi_text(text)) from None
        raise FmuError(text) from None

    # --------------------------------------------------------- FMI calls
    @_fmi_call("setupExperiment")
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._start_time_s = v.finite("start time", start_time)

    @_fmi_call("exitInitializationMode")
    def exit_initialization_mode(self):
        model = self._build_model()
        model.place(self.pylon_angle)
        sensors = model.sensors()
        if any(key not in sensors.deflection_m for key in _DEFLECTION_KEYS):
            raise ValueError(f"design {model.design.name!r} lacks the markers TibiaUpFront, FootBack, "
                             "FootMid and FootFront that the deflection outputs need")
        self._model, self._failed = model, None
        self._publish(sensors)

    def _build_model(self) -> FootModel:
        step = None if self.physics_step == 0.0 else self.physics_step
        try:
            model = FootModel(self.design, young_modulus_Pa=self.young_modulus,
                              damping_Nms_per_rad=self.damping, pylon="servo", physics_step_s=step)
        except ValueError as exc:
            raise ValueError(
                f"cannot build the foot model from the parameters design = {self.design!r}, "
                f"young_modulus = {self.young_modulus!r} Pa, damping = {self.damping!r} N.m.s/rad, "
                f"physics_step = {self.physics_step!r} s: {exc}") from None
        limit = model.stability.stable_step_limit_s
        if model.physics_step_s > limit:
            self.log(_fmi_text(f"physics_step = {model.physics_step_s:g} s is above the stability limit "
                               f"2/omega_max = {limit:g} s: the simulation will likely diverge"),
                     Fmi2Status.warning)
        return model

    @_fmi_call("doStep")
    def do_step(self, current_time, step_size):
        model = self._require_model()
        v.positive("communication step size", step_size)
        now = self._start_time_s + model.time_s
        if abs(current_time - now) > 1e-9 * max(1.0, abs(now)):
            raise ValueError(f"current time {current_time!r} s, but the FMU is at {now!r} s: it steps "
                             "only forward from where it is (no rollback)")
        model.set_pylon_angle(self.pylon_angle)
        model.set_pylon_force((-self.horizontal_load, -self.vertical_load))
        try:
            sensors = model.step(step_size)
        except SimulationDiverged as exc:
            self._failed = str(exc)
            raise ValueError(f"the simulation diverged ({exc}); outputs keep the values of "
                             f"t = {now!r} s. Reset the FMU to start again.") from None
        self._publish(sensors)
        return True

    @_fmi_call("terminate")
    def terminate(self):
        self._model = None

    def _require_model(self) -> FootModel:
        if self._failed is not None:
            raise ValueError(f"the simulation diverged earlier ({self._failed}); reset the FMU to start again")
        if self._model is None:
            raise ValueError("the FMU is not initialised (call exitInitializationMode first) or is terminated")
        return self._model

    def _publish(self, s) -> None:
        """Copy the model's sensors to the output variables."""
        self.grf_vertical = s.grf_vertical_N
        self.grf_horizontal = s.grf_horizontal_N
        self.ankle_x, self.ankle_y = float(s.ankle_m[0]), float(s.ankle_m[1])
        self.cop_x = s.cop_x_m if s.cop_x_m is not None else self.ankle_x
        self.in_contact = bool(s.in_contact)
        self.deflection_back = s.deflection_m["back"]
        self.deflection_mid = s.deflection_m["mid"]
        self.deflection_front = s.deflection_m["front"]
        self.pylon_moment = s.pylon_moment_Nm

    # ------------------------------------------------- variable access
    set_real = _fmi_call("setReal")(Fmi2Slave.set_real)
    set_boolean = _fmi_call("setBoolean")(Fmi2Slave.set_boolean)
    set_integer = _fmi_call("setInteger")(Fmi2Slave.set_integer)
    set_string = _fmi_call("setString")(Fmi2Slave.set_string)
    get_real = _fmi_call("getReal")(Fmi2Slave.get_real)
    get_boolean = _fmi_call("getBoolean")(Fmi2Slave.get_boolean)
    get_integer = _fmi_call("getInteger")(Fmi2Slave.get_integer)
    get_string = _fmi_call("getString")(Fmi2Slave.get_string)
