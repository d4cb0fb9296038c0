"""The FootProsthesis FMU's interface: its variables (one table) and its modelDescription.xml.

One writer, :func:`model_description`, writes the FMI 2.0 and the FMI 3.0 file from
the same table; what the two versions spell differently (root attributes,
capability flags, type names, where unit and start sit, the model structure) is
data in :data:`STANDARDS`. FMI 3.0 adds the independent variable ``time``
(value reference 0, :data:`TIME`). Value references are unique over all types. Outputs are computed in
``doStep`` (and ``exitInitializationMode``) from the inputs held over the
step, so no output depends directly on an input (``dependencies=""``: no
algebraic loop through the foot); at initialisation they depend on the
pylon angle and on the parameters.

The parameter ``worker_timeout`` is not the model's: it bounds how long the
native library waits for the worker's reply to any one call (see
:data:`WORKER_TIMEOUT_DEFAULT_S` for its default and why, and
:func:`worker_timeout_default` for the environment variable that changes it).
"""

from __future__ import annotations

import math
import os
import uuid
from dataclasses import dataclass
from xml.etree.ElementTree import Element, SubElement, indent, tostring

import footenv
from footenv.design.designs import load_design
from footenv.chain.fidelity import DEFAULT_FIDELITY, FIDELITY_NAMES
from footenv.chain.configurations import CONFIGURATIONS, DEFAULT_CONFIGURATION
from footenv.chain.sole import SOLE_LAYER_NAMES
from footenv.physics.budget import MAX_SUBSTEPS_PER_STEP, SUBSTEP_COST_PER_BODY_S

_REALISTIC = CONFIGURATIONS[DEFAULT_CONFIGURATION]   # the parameters' start values for the foot's losses and contact

MODEL_NAME = "FootProsthesis"
REFERENCE_DESIGN = "variflex"
LOG_CATEGORIES = {
    "logStatusWarning": "warnings",
    "logStatusError": "errors (the instance stays usable)",
    "logStatusFatal": "the worker process is gone",
    "logAll": "every message, including information",
}

# How long the native library waits for the worker's reply to one FMI call before it kills the
# worker and returns Fatal. The longest honest call is a doStep at the work budget's cap
# (footenv.physics.budget): MAX_SUBSTEPS_PER_STEP substeps at SUBSTEP_COST_PER_BODY_S per body,
# about 160 s for the shipped foot's 27 bodies (22 of the chain, 5 of the default realistic
# configuration's heel and toe mounts, footenv.chain.configurations) on a shared two-core
# machine. 900 s leaves a factor of 5.5 over that (a design of up to about 150 bodies at the
# cap), and a hung worker still ends in minutes, not never.
WORKER_TIMEOUT_DEFAULT_S = 900.0
WORKER_TIMEOUT_ENV = "FOOTENV_FMU_TIMEOUT_S"
# The wait for a new worker to announce itself (Python start-up and imports of numpy, scipy and
# pymunk: seconds, more on a loaded machine); fixed, since no parameter is set yet.
WORKER_START_TIMEOUT_S = 600.0
SHIPPED_FOOT_BODIES = 27    # for the estimate above (chain and mount bodies); tests/test_fmu.py checks it against the model


def longest_honest_step_s(n_bodies: int = SHIPPED_FOOT_BODIES) -> float:
    """Estimated wall time [s] of a communication step at the work budget's cap."""
    return MAX_SUBSTEPS_PER_STEP * SUBSTEP_COST_PER_BODY_S * n_bodies


def check_worker_timeout(value: float, what: str = "parameter worker_timeout") -> float:
    """``value`` as a float if it is a finite number > 0 [s]; ValueError naming ``what`` otherwise."""
    try:
        seconds = float(value)
    except (TypeError, ValueError):
        seconds = math.nan
    if not (math.isfinite(seconds) and seconds > 0.0):
        raise ValueError(f"{what} = {value!r}: expected a finite number of seconds > 0 (there is no "
                         f"'no timeout'; the default is {WORKER_TIMEOUT_DEFAULT_S:g} s)")
    return seconds


def worker_timeout_default() -> float:
    """The start value of ``worker_timeout`` in a worker: ``$FOOTENV_FMU_TIMEOUT_S`` [s] when set
    and not empty, else :data:`WORKER_TIMEOUT_DEFAULT_S`; ValueError for a bad value."""
    text = os.environ.get(WORKER_TIMEOUT_ENV, "").strip()
    if not text:
        return WORKER_TIMEOUT_DEFAULT_S
    return check_worker_timeout(text, f"${WORKER_TIMEOUT_ENV}")


# FMI unit name -> exponents of the SI base units
UNITS = {
    "rad": {"rad": 1},
    "m": {"m": 1},
    "s": {"s": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
}


@dataclass(frozen=True)
class Variable:
    name: str
    vr: int
    type: str            # "Real", "Boolean" or "String" (FMI 2.0 names; FMI 3.0 Real is Float64)
    causality: str       # "input", "output", "parameter" (or "independent": FMI 3.0 time)
    unit: str | None
    description: str

    @property
    def variability(self) -> str:
        if self.causality == "parameter":
            return "fixed"
        return "discrete" if self.type == "Boolean" else "continuous"


def _table() -> tuple[Variable, ...]:
    rows = [
        ("pylon_angle", "Real", "input", "rad",
         "Prescribed pylon angle from the design pose, counter-clockwise positive (positive = foot ahead "
         "of the shank, as at heel strike). Its value at exitInitializationMode places the foot; in each "
         "doStep the angle servo ramps from the current angle to it, reaching it at the end of the step."),
        ("vertical_load", "Real", "input", "N",
         "Load the body puts on the pylon (at the design's load point), vertical component, positive "
         "downward; in equilibrium grf_vertical equals it."),
        ("horizontal_load", "Real", "input", "N",
         "Load the body puts on the pylon, horizontal component, positive backward (-x); in equilibrium "
         "grf_horizontal equals it."),
        ("grf_vertical", "Real", "output", "N",
         "Ground reaction force on the foot, vertical (+y up), mean over the last communication step."),
        ("grf_horizontal", "Real", "output", "N",
         "Ground reaction force on the foot, horizontal (+x forward), mean over the last communication step."),
        ("cop_x", "Real", "output", "m",
         "Centre of pressure on the ground, world x (+x forward), over the last communication step; "
         "equals ankle_x when the foot is not in contact."),
        ("deflection_back", "Real", "output", "m", "Distance from marker TibiaUpFront to FootBack minus its unloaded value."),
        ("deflection_mid", "Real", "output", "m", "Distance from marker TibiaUpFront to FootMid minus its unloaded value."),
        ("deflection_front", "Real", "output", "m", "Distance from marker TibiaUpFront to FootFront minus its unloaded value."),
        ("pylon_moment", "Real", "output", "N.m",
         "Moment the angle servo applies to the pylon, counter-clockwise positive, mean over the last "
         "communication step."),
        ("ankle_x", "Real", "output", "m", "World x of the ankle point on the pylon."),
        ("ankle_y", "Real", "output", "m", "World y of the ankle point on the pylon (ground at y = 0)."),
        ("in_contact", "Boolean", "output", None,
         "Whether the foot touched the ground during the last communication step."),
        ("young_modulus", "Real", "parameter", "Pa",
         "Young's modulus of the laminas; when set, replaces the design's own value. The start value is "
         "that of the shipped variflex design; left unset, the design's own value is used (and reads back "
         "after initialisation)."),
        ("damping", "Real", "parameter", "N.m.s/rad",
         "Damping of every joint; when set, replaces the design's own value. The start value is that of "
         "the shipped variflex design; left unset, the design's own value is used (and reads back after "
         "initialisation)."),
        ("physics_step", "Real", "parameter", "s",
         "Largest physics substep; each doStep is split into equal substeps no longer than this. "
         "0 = the model's default from its stability estimate."),
        ("design", "String", "parameter", None,
         "Shipped design name (variflex) or path of a footenv design JSON file on the host; the design "
         "must have a pylon base."),
    ]
    rows.append(("fidelity", "String", "parameter", None,
                 "Fidelity preset of the model: " + ", ".join(FIDELITY_NAMES) + f" (default {DEFAULT_FIDELITY})."))
    rows.append(("sole_layer", "String", "parameter", None,
                 "Compliant, damped layer under the sole (footenv.chain.sole): " + ", ".join(SOLE_LAYER_NAMES)
                 + f" (default {_REALISTIC.sole_layer}, the realistic foot's: heel and toe mounts and the foot "
                 "shell's two dashpots, footenv.chain.configurations; mounts-only without the dashpots; "
                 "none is the thesis' bare foot). Left unset, a design without sole segments gets none."))
    rows.append(("worker_timeout", "Real", "parameter", "s",
                 "Longest wait [s] for the Python worker's reply to any one FMI call; past it the library "
                 "kills the worker and the call returns Fatal (a hung or stopped worker never blocks the "
                 f"master). Default {WORKER_TIMEOUT_DEFAULT_S:g} s, several times the longest step the work "
                 f"budget allows; ${WORKER_TIMEOUT_ENV} sets the default when the master does not set "
                 "it. Must be > 0."))
    rows.append(("hysteresis", "Real", "parameter", None,
                 "Laminate loss (footenv.physics.hysteresis): the share of a slow body-weight load cycle "
                 f"the joints' friction sliders dissipate, 0 to 0.5; default {_REALISTIC.hysteresis:g}, the "
                 "realistic foot's (footenv.chain.configurations); 0 is the thesis' lossless laminate."))
    return tuple(Variable(name, vr, kind, causality, unit, text)
                 for vr, (name, kind, causality, unit, text) in enumerate(rows, start=1))


VARIABLES = _table()
BY_VR = {var.vr: var for var in VARIABLES}
BY_NAME = {var.name: var for var in VARIABLES}


def start_values() -> dict[str, float | str | bool]:
    """Start values of the inputs and parameters as modelDescription.xml declares them (a worker
    takes ``worker_timeout`` from :func:`worker_timeout_default`)."""
    material = load_design(REFERENCE_DESIGN).material
    values = {"pylon_angle": 0.0, "vertical_load": 0.0, "horizontal_load": 0.0,
              "young_modulus": float(material.young_modulus_Pa),
              "damping": float(material.damping_Nms_per_rad),
              "physics_step": 0.0, "design": REFERENCE_DESIGN,
              "fidelity": DEFAULT_FIDELITY, "sole_layer": _REALISTIC.sole_layer,
              "worker_timeout": WORKER_TIMEOUT_DEFAULT_S, "hysteresis": _REALISTIC.hysteresis}
    return values


def _start_text(value: float | str) -> str:
    return value if isinstance(value, str) else repr(float(value))


@dataclass(frozen=True)
class Standard:
    """What differs between the FMI 2.0 and FMI 3.0 modelDescription.xml of this FMU; the
    variables, units, log categories and dependencies are the same table in both."""
    version: str                  # fmiVersion
    token: str                    # root attribute holding the build's identity
    root_tail: dict               # root attributes after variableNamingConvention
    cosimulation: dict            # attributes of <CoSimulation>
    types: dict                   # table type -> variable element (FMI 3) or type child (FMI 2)
    scalar_variable: bool         # FMI 2: <ScalarVariable> with a type child holding unit and start
    string_start_element: bool    # FMI 3: a String's start is a <Start value=...> child
    independent: tuple            # variables only this version declares, before the table's
    structure: tuple              # (outputs, initial unknowns): (group element or None, element)
    reference: str                # how ModelStructure names a variable: "index" or "valueReference"


TIME = Variable("time", 0, "Real", "independent", "s", "Simulation time")

STANDARDS = {
    2: Standard(
        version="2.0", token="guid", root_tail={"numberOfEventIndicators": "0"},
        cosimulation={
            "modelIdentifier": MODEL_NAME, "needsExecutionTool": "false",
            "canHandleVariableCommunicationStepSize": "true", "canInterpolateInputs": "false",
            "maxOutputDerivativeOrder": "0", "canRunAsynchronuously": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false", "canNotUseMemoryManagementFunctions": "true",
            "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
            "providesDirectionalDerivative": "false"},
        types={"Real": "Real", "Boolean": "Boolean", "String": "String"},
        scalar_variable=True, string_start_element=False, independent=(),
        structure=(("Outputs", "Unknown"), ("InitialUnknowns", "Unknown")), reference="index"),
    3: Standard(
        version="3.0", token="instantiationToken", root_tail={},
        cosimulation={
            "modelIdentifier": MODEL_NAME, "needsExecutionTool": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false", "canGetAndSetFMUState": "true",
            "canSerializeFMUState": "true", "providesDirectionalDerivatives": "false",
            "providesAdjointDerivatives": "false", "providesPerElementDependencies": "false",
            "canHandleVariableCommunicationStepSize": "true", "maxOutputDerivativeOrder": "0",
            "providesIntermediateUpdate": "false", "canReturnEarlyAfterIntermediateUpdate": "false",
            "providesEvaluateDiscreteStates": "false", "hasEventMode": "false"},
        types={"Real": "Float64", "Boolean": "Boolean", "String": "String"},
        scalar_variable=False, string_start_element=True, independent=(TIME,),
        structure=((None, "Output"), (None, "InitialUnknown")), reference="valueReference"),
}


def _variable(parent: Element, var: Variable, start, standard: Standard) -> None:
    attrs = {"name": var.name, "valueReference": str(var.vr), "description": var.description,
             "causality": var.causality, "variability": var.variability}
    if var.causality == "parameter":
        attrs["initial"] = "exact"
    typed = {"unit": var.unit} if var.unit else {}
    start_element = start is not None and var.type == "String" and standard.string_start_element
    if start is not None and not start_element:
        typed["start"] = _start_text(start)
    if standard.scalar_variable:
        SubElement(SubElement(parent, "ScalarVariable", attrs), standard.types[var.type], typed)
    else:
        node = SubElement(parent, standard.types[var.type], attrs | typed)
        if start_element:
            SubElement(node, "Start", {"value": start})


def model_description(fmi_version: int = 2, token: str | None = None,
                      generation_tool: str | None = None) -> tuple[str, str]:
    """modelDescription.xml text of FMI ``fmi_version`` (2 or 3) and its GUID (FMI 2.0) or
    instantiation token (FMI 3.0), a new one unless given. Both versions declare the same
    variables and value references; FMI 3.0 adds the independent variable ``time``
    (value reference 0)."""
    if fmi_version not in STANDARDS:
        raise ValueError(f"fmi_version = {fmi_version!r}: expected one of {', '.join(map(str, STANDARDS))}")
    standard = STANDARDS[fmi_version]
    token = token or "{" + str(uuid.uuid4()) + "}"
    declared = standard.independent + VARIABLES
    root = Element("fmiModelDescription", {
        "fmiVersion": standard.version, "modelName": MODEL_NAME, standard.token: token,
        "description": ("Passive carbon-fibre prosthetic foot (Vari-Flex-like design, lumped-parameter "
                        "pymunk model) loaded through its pylon, on flat ground. The native FMI library "
                        "runs the footenv model packed in resources/ in a Python worker process; the "
                        "host needs a Python with numpy, scipy and pymunk."),
        "author": "footenv", "version": footenv.__version__, "license": "MIT",
        "generationTool": generation_tool or f"footenv {footenv.__version__}",
        "variableNamingConvention": "flat", **standard.root_tail})
    SubElement(root, "CoSimulation", standard.cosimulation)
    units = SubElement(root, "UnitDefinitions")
    for unit in sorted({var.unit for var in declared if var.unit}):
        SubElement(SubElement(units, "Unit", {"name": unit}), "BaseUnit",
                   {k: str(e) for k, e in UNITS[unit].items()})
    categories = SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES.items():
        SubElement(categories, "Category", {"name": name, "description": text})
    SubElement(root, "DefaultExperiment", {"startTime": "0.0", "stepSize": "0.01"})
    variables = SubElement(root, "ModelVariables")
    starts = start_values()
    for var in declared:
        _variable(variables, var, starts.get(var.name), standard)
    if standard.reference == "index":     # FMI 2.0: position in ModelVariables, from 1
        reference = {var.name: i for i, var in enumerate(declared, start=1)}
    else:
        reference = {var.name: var.vr for var in declared}
    outputs = [var for var in VARIABLES if var.causality == "output"]
    at_start = sorted(reference[v.name] for v in VARIABLES if v.name == "pylon_angle" or v.causality == "parameter")
    structure = SubElement(root, "ModelStructure")
    for (group, element), dependencies in zip(standard.structure, ("", " ".join(map(str, at_start)))):
        node = SubElement(structure, group) if group else structure
        for var in outputs:
            SubElement(node, element, {standard.reference: str(reference[var.name]), "dependencies": dependencies})
    indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="unicode") + "\n", token
