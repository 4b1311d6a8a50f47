"""Box limits on the generalized forces: ``|Q_j| ≤ C_j`` (eq. 3 of the seed paper)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import LimitError
from ..system.base import System
from .base import FloatArray, Limit

__all__ = ["ForceLimit"]


class ForceLimit(Limit):
    """``−C_j ≤ Q_j ≤ C_j`` for each coordinate j (N or N m; ``inf`` = unbounded).

    Parameters
    ----------
    bounds:
        ``C_j > 0``, one per generalized coordinate.
    """

    kind = "force"

    def __init__(self, bounds: Sequence[Any], *, field: str = "limits.force"):
        try:
            arr = np.asarray(bounds, dtype=float)
        except (TypeError, ValueError):
            raise LimitError(field, "must be a list of numbers", bounds) from None
        if arr.ndim != 1 or arr.size == 0:
            raise LimitError(field, "must be a list of numbers", bounds)
        for j, value in enumerate(arr):
            if not value > 0:  # also catches NaN
                raise LimitError(f"{field}[{j}]", "must be > 0 (|Q_j| ≤ C_j)", float(value))
        self.field = field
        self.values: FloatArray = arr

    def _check(self, system: System) -> None:
        if self.values.size != system.n:
            raise LimitError(
                self.field,
                f"needs {system.n} values (one per coordinate), got {self.values.size}",
                self.values.tolist(),
            )

    def row_names(self, system: System) -> list[str]:
        self._check(system)
        return [f"Q{j + 1}" for j in range(system.n)]

    def bounds(self, system: System) -> tuple[FloatArray, FloatArray]:
        self._check(system)
        return -self.values.copy(), self.values.copy()

    def coefficients(
        self, system: System, q: FloatArray, dq: FloatArray, ddq: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        a, b, c = system.path_coefficients(q, dq, ddq)
        return a, b, c, np.zeros_like(a)

    def quantity(self, system: System, q: FloatArray, v: FloatArray, acc: FloatArray) -> FloatArray:
        return system.inverse_dynamics(q, v, acc)
