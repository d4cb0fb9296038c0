"""Stance-phase input data: the stance CSV format, the shipped SYNTHETIC stances, gait-data import.

Rule: imports only :mod:`footenv.common`. ``from footenv.stance import load_stance`` is the
documented path; the format lives in :mod:`footenv.stance.stances`, the C3D and force-plate
import in :mod:`footenv.stance.gait`.
"""

from .stances import (COLUMN_NAMES, COLUMNS, MIN_SAMPLES, REFERENCE_COMMENTS, REFERENCE_RESOURCE,
                      StanceData, load_stance, save_stance, stance_to_csv_text, synthetic_brisk_stance,
                      synthetic_reference_stance, synthetic_running_stance, validate_body_weight, write_reference_stance)

__all__ = ["COLUMN_NAMES", "COLUMNS", "MIN_SAMPLES", "REFERENCE_COMMENTS", "REFERENCE_RESOURCE",
           "StanceData", "load_stance", "save_stance", "stance_to_csv_text", "synthetic_brisk_stance",
           "synthetic_reference_stance", "synthetic_running_stance", "validate_body_weight", "write_reference_stance"]
