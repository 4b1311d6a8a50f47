"""Mechanical systems: the dynamics ``M(q) q̈ + h(q, q̇) + g(q) = Q``.

``TensorSystem`` (symbolic, imports sympy) lives in :mod:`toptrack.system.tensor`.
"""

from .base import System
from .callables import CallableSystem

__all__ = ["CallableSystem", "System"]
