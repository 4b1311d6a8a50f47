"""Kinematic limits: joint velocity boxes (first-order rows) and joint acceleration boxes."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..system.base import System
from .base import FirstOrderLimit, FloatArray, SecondOrderLimit
from .force import _check_size, positive_vector

__all__ = ["AccelerationLimit", "VelocityLimit"]


class VelocityLimit(FirstOrderLimit):
    """``|q̇_j| ≤ v_j`` (rad/s or m/s): on the path ``|q′_j(s)|·ṡ ≤ v_j``."""

    kind = "velocity"

    def __init__(self, bounds: Sequence[Any], *, field: str = "limits.velocity"):
        self.field = field
        self.values: FloatArray = positive_vector(bounds, field)

    def row_names(self, system: System) -> list[str]:
        _check_size(self.values, system, self.field)
        return [f"v{j + 1}" for j in range(system.n)]

    def bounds(self, system: System) -> tuple[FloatArray, FloatArray]:
        _check_size(self.values, system, self.field)
        return -self.values.copy(), self.values.copy()

    def coefficients(
        self, system: System, q: FloatArray, dq: FloatArray, ddq: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        return dq.copy(), ddq.copy()

    def quantity(
        self,
        system: System,
        q: FloatArray,
        v: FloatArray,
        acc: FloatArray,
        direction: FloatArray | None = None,
    ) -> FloatArray:
        return v.copy()


class AccelerationLimit(SecondOrderLimit):
    """``|q̈_j| ≤ A_j`` (rad/s² or m/s²): rows ``q′_j s̈ + q″_j ṡ²``."""

    kind = "acceleration"

    def __init__(self, bounds: Sequence[Any], *, field: str = "limits.acceleration"):
        self.field = field
        self.values: FloatArray = positive_vector(bounds, field)

    def row_names(self, system: System) -> list[str]:
        _check_size(self.values, system, self.field)
        return [f"a{j + 1}" for j in range(system.n)]

    def bounds(self, system: System) -> tuple[FloatArray, FloatArray]:
        _check_size(self.values, system, self.field)
        return -self.values.copy(), self.values.copy()

    def coefficients(
        self, system: System, q: FloatArray, dq: FloatArray, ddq: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        zero = np.zeros_like(dq)
        return dq.copy(), ddq.copy(), zero, zero

    def quantity(
        self,
        system: System,
        q: FloatArray,
        v: FloatArray,
        acc: FloatArray,
        direction: FloatArray | None = None,
    ) -> FloatArray:
        return acc.copy()
