"""The documented import path of the physics model: ``from footenv.model import FootModel``.

The model lives in :mod:`footenv.physics`; this module only re-exports it.
"""

from .physics.model import (BALANCE_FLOOR, GRAVITY_M_S2, MAX_DRAG_RATE_PER_S, MIN_SUBSTEP_FRACTION,
                            PYLON_MODES, SERVO_OMEGA_RAD_S, SERVO_STEP_NUMBER, FootModel, Sensors,
                            SettleResult, SimulationDiverged)
from .physics.settings import PRESET, ModelSettings

__all__ = ["BALANCE_FLOOR", "GRAVITY_M_S2", "MAX_DRAG_RATE_PER_S", "MIN_SUBSTEP_FRACTION", "PYLON_MODES",
           "PRESET", "SERVO_OMEGA_RAD_S", "SERVO_STEP_NUMBER", "FootModel", "ModelSettings", "Sensors",
           "SettleResult", "SimulationDiverged"]
