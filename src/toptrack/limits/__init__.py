"""Limits on the motion, each projectable on a path."""

from .base import Coefficients, FirstOrderLimit, Limit, ProjectedLimits, SecondOrderLimit
from .force import ForceLimit, LinearForceLimit
from .kinematic import AccelerationLimit, VelocityLimit

__all__ = [
    "AccelerationLimit",
    "Coefficients",
    "FirstOrderLimit",
    "ForceLimit",
    "Limit",
    "LinearForceLimit",
    "ProjectedLimits",
    "SecondOrderLimit",
    "VelocityLimit",
]
