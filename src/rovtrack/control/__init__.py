"""Controllers (DSMC, STDSMC, NDO-STDSMC), the NDO, the protocol and its checker."""

from .base import Controller, ControllerCheckError, check_controller
from .gains import TABLE2, SlidingModeGains
from .observer import NonlinearDisturbanceObserver
from .registry import (
    CONTROLLERS,
    PAPER_CONTROLLERS,
    build_controller,
    register_controller,
)
from .sliding import DSMC, NDOSTDSMC, STDSMC, DoubleLoopSlidingMode

__all__ = [
    "CONTROLLERS",
    "DSMC",
    "NDOSTDSMC",
    "PAPER_CONTROLLERS",
    "STDSMC",
    "TABLE2",
    "Controller",
    "ControllerCheckError",
    "DoubleLoopSlidingMode",
    "NonlinearDisturbanceObserver",
    "SlidingModeGains",
    "build_controller",
    "check_controller",
    "register_controller",
]
