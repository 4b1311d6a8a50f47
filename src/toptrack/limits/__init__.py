"""Limits on the motion, each projectable on a path."""

from .base import Coefficients, FirstOrderLimit, Limit, ProjectedLimits, SecondOrderLimit
from .drive import CurrentLimit, VoltageLimit
from .force import ForceLimit, LinearForceLimit
from .kinematic import AccelerationLimit, VelocityLimit

__all__ = [
    "AccelerationLimit",
    "Coefficients",
    "CurrentLimit",
    "FirstOrderLimit",
    "ForceLimit",
    "Limit",
    "LinearForceLimit",
    "ProjectedLimits",
    "SecondOrderLimit",
    "VelocityLimit",
    "VoltageLimit",
]
