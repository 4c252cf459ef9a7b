"""Simulation: the plain-Python reference loop and labelled results."""

from .loop import ClosedLoop, DivergenceLimits, simulate
from .result import AXES, VELOCITY_AXES, SimResult

__all__ = ["AXES", "VELOCITY_AXES", "ClosedLoop", "DivergenceLimits", "SimResult", "simulate"]
