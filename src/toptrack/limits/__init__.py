"""Limits on the motion, each projectable on a path."""

from .base import Coefficients, Limit, ProjectedLimits
from .force import ForceLimit

__all__ = ["Coefficients", "ForceLimit", "Limit", "ProjectedLimits"]
