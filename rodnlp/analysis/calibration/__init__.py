"""Calibration against measurements: a specimen's rigidities and drag coefficient from
wind-tunnel data, with confidence intervals and what the data cannot tell (:func:`calibrate`)."""

from .data import QUANTITIES, read_measurements
from .fit import FITTABLE, LOSSES, calibrate
from .result import CalibrationResult, CalibrationStats

__all__ = ["calibrate", "CalibrationResult", "CalibrationStats", "read_measurements", "QUANTITIES", "FITTABLE",
           "LOSSES"]
