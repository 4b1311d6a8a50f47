"""Limits of DC drives: the drive voltages (the seed paper's eq. 30, ``|U_i| ≤ C*_i``) and
the motor currents, with the drive model of :mod:`toptrack.system.drive`.

On a path both are rows ``a s̈ + b ṡ² + d ṡ + c`` whose ``d ṡ`` term (back-EMF, viscous
friction) the phase-plane solver keeps exact; Coulomb friction makes ``c`` jump where a
joint's velocity changes sign, and those points are breakpoints of the integration.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import LimitError
from ..path.base import Path
from ..system.base import System
from ..system.drive import DriveModel
from .base import FloatArray, SecondOrderLimit
from .force import _check_size, joint_velocity_reversals, motion_sign, positive_vector

__all__ = ["CurrentLimit", "DriveLimit", "VoltageLimit"]


class DriveLimit(SecondOrderLimit):
    """Common part of the voltage and current limits: ``|X_j| ≤ X_max,j`` per joint."""

    symbol = ""
    _which = 0  # 0: current rows, 1: voltage rows

    def __init__(self, drives: DriveModel, bounds: Sequence[Any], *, field: str):
        if not isinstance(drives, DriveModel):
            raise LimitError(field, "needs a DriveModel (drives:)", type(drives).__name__)
        self.field = field
        self.drives = drives
        self.values: FloatArray = positive_vector(bounds, field)

    def _check(self, system: System) -> None:
        _check_size(self.values, system, self.field)
        if self.drives.n != system.n:
            raise LimitError(
                "drives",
                f"describe {self.drives.n} drives, the system has {system.n} coordinates",
                self.drives.n,
            )

    def row_names(self, system: System) -> list[str]:
        self._check(system)
        return [f"{self.symbol}{j + 1}" for j in range(system.n)]

    def bounds(self, system: System) -> tuple[FloatArray, FloatArray]:
        self._check(system)
        return -self.values.copy(), self.values.copy()

    def coefficients(
        self, system: System, q: FloatArray, dq: FloatArray, ddq: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        a, b, c, d = self.drives.path_rows(system, q, dq, ddq)[self._which]
        return a, b, c, d

    def quantity(
        self,
        system: System,
        q: FloatArray,
        v: FloatArray,
        acc: FloatArray,
        direction: FloatArray | None = None,
    ) -> FloatArray:
        of = self.drives.voltage if self._which else self.drives.current
        return of(system.inverse_dynamics(q, v, acc), v, acc, motion_sign(v, direction))

    def breakpoints(self, system: System, path: Path) -> FloatArray:
        f = self.drives.coulomb_friction
        if not np.any(f > 0):
            return np.zeros(0)
        return joint_velocity_reversals(path, np.nonzero(f > 0)[0])


class VoltageLimit(DriveLimit):
    """``|U_j| ≤ U_max,j`` (V): the drive voltages ``U = R i + k_e N q̇`` (rows ``U1``…)."""

    kind = "voltage"
    symbol = "U"
    _which = 1

    def __init__(self, drives: DriveModel, bounds: Sequence[Any], *, field: str = "limits.voltage"):
        super().__init__(drives, bounds, field=field)


class CurrentLimit(DriveLimit):
    """``|i_j| ≤ I_max,j`` (A): the armature currents (rows ``I1``…)."""

    kind = "current"
    symbol = "I"
    _which = 0

    def __init__(self, drives: DriveModel, bounds: Sequence[Any], *, field: str = "limits.current"):
        super().__init__(drives, bounds, field=field)
