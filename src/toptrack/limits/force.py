"""Limits on the generalized forces: boxes ``|Q_j| ≤ C_j`` (eq. 3 of the seed paper), with
optional friction, and general linear combinations ``lo ≤ W·Q ≤ hi``."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import LimitError
from ..integrate.scalar import brentq
from ..path.base import Path
from ..system.base import System
from .base import FloatArray, SecondOrderLimit

__all__ = ["ForceLimit", "LinearForceLimit", "motion_sign", "positive_vector"]


def positive_vector(values: Any, field: str, *, allow_zero: bool = False) -> FloatArray:
    """A 1-D array of positive numbers (``inf`` allowed), or a :class:`LimitError`."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise LimitError(field, "must be a list of numbers", values) from None
    if arr.ndim != 1 or arr.size == 0:
        raise LimitError(field, "must be a list of numbers", values)
    for j, value in enumerate(arr):
        ok = value >= 0 if allow_zero else value > 0  # also rejects NaN
        if not ok:
            raise LimitError(
                f"{field}[{j}]", "must be ≥ 0" if allow_zero else "must be > 0", float(value)
            )
    return arr


def _check_size(values: FloatArray | None, system: System, field: str) -> None:
    if values is not None and values.size != system.n:
        raise LimitError(
            field,
            f"needs {system.n} values (one per coordinate), got {values.size}",
            values.tolist(),
        )


class ForceLimit(SecondOrderLimit):
    """``−C_j ≤ τ_j ≤ C_j`` for each coordinate j (N or N m; ``inf`` = unbounded), where the
    actuator force ``τ = M(q) q̈ + h(q, q̇) + g(q) + B q̇ + F sign(q̇)`` includes the optional
    viscous (``B``, N s/m or N m s/rad) and Coulomb (``F``, N or N m) friction.

    Viscous friction enters the rows as the exact ``d(s)·ṡ`` term; Coulomb friction as
    ``F sign(q′_j(s))`` in ``c`` (the motion runs forward, ``ṡ > 0``), discontinuous where a
    joint's velocity changes sign — those points are breakpoints of the integration.
    """

    kind = "force"

    def __init__(
        self,
        bounds: Sequence[Any],
        *,
        viscous: Sequence[Any] | None = None,
        coulomb: Sequence[Any] | None = None,
        field: str = "limits.force",
        friction_fields: tuple[str, str] = ("limits.viscous_friction", "limits.coulomb_friction"),
    ):
        self.field = field
        self.values: FloatArray = positive_vector(bounds, field)
        self.viscous = (
            None
            if viscous is None
            else positive_vector(viscous, friction_fields[0], allow_zero=True)
        )
        self.coulomb = (
            None
            if coulomb is None
            else positive_vector(coulomb, friction_fields[1], allow_zero=True)
        )
        self._friction_fields = friction_fields

    def _check(self, system: System) -> None:
        _check_size(self.values, system, self.field)
        _check_size(self.viscous, system, self._friction_fields[0])
        _check_size(self.coulomb, system, self._friction_fields[1])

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
        d = np.zeros_like(a) if self.viscous is None else self.viscous * dq
        if self.coulomb is not None:
            c = c + self.coulomb * np.sign(dq)
        return a, b, c, d

    def quantity(
        self,
        system: System,
        q: FloatArray,
        v: FloatArray,
        acc: FloatArray,
        direction: FloatArray | None = None,
    ) -> FloatArray:
        return system.inverse_dynamics(q, v, acc) + self.friction(v, motion_sign(v, direction))

    @property
    def has_friction(self) -> bool:
        return self.viscous is not None or self.coulomb is not None

    def friction(self, v: FloatArray, sign_of: FloatArray | None = None) -> FloatArray:
        """``B q̇ + F sign(q̇)`` (the sign may be taken from ``sign_of`` instead of ``v``)."""
        out = np.zeros(np.shape(v))
        if self.viscous is not None:
            out = out + self.viscous * v
        if self.coulomb is not None:
            out = out + self.coulomb * np.sign(v if sign_of is None else sign_of)
        return out

    def breakpoints(self, system: System, path: Path) -> FloatArray:
        if self.coulomb is None or not np.any(self.coulomb > 0):
            return np.zeros(0)
        return joint_velocity_reversals(path, np.nonzero(self.coulomb > 0)[0])


def motion_sign(v: FloatArray, direction: FloatArray | None) -> FloatArray:
    """What Coulomb friction takes the sign of: the joint velocity ``v``, or where it is 0 (a
    rest point) the direction of motion ``direction`` (the path tangent q′), if given."""
    return v if direction is None else np.asarray(np.where(v != 0, v, direction), dtype=float)


def joint_velocity_reversals(path: Path, joints: ArrayLike, samples: int = 2049) -> FloatArray:
    """Parameters where ``q′_j(s)`` changes sign for the given joints (Brent's method on a
    sampling of the path)."""
    s = np.linspace(path.s_start, path.s_end, samples)
    dq = path.evaluate(s)[1]
    out: list[float] = []
    for j in np.atleast_1d(np.asarray(joints, dtype=int)):
        v = dq[:, j]

        def tangent(x: float, j: int = int(j)) -> float:
            return float(path.evaluate(np.array([x]))[1][0, j])

        for i in np.nonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0)[0]:
            out.append(brentq(tangent, s[i], s[i + 1], xtol=1e-15 * (path.s_end - path.s_start)))
        out += [float(x) for x in s[1:-1][v[1:-1] == 0]]
    return np.unique(np.asarray(out, dtype=float))


class LinearForceLimit(SecondOrderLimit):
    """``lo_r ≤ Σ_j W_rj Q_j ≤ hi_r`` with ``Q = M q̈ + h + g`` (rows named ``W1``, ``W2``…)."""

    kind = "linear"

    def __init__(
        self, matrix: ArrayLike, lower: ArrayLike, upper: ArrayLike, *, field: str = "limits.linear"
    ):
        try:
            w = np.asarray(matrix, dtype=float)
            lo = np.asarray(lower, dtype=float)
            hi = np.asarray(upper, dtype=float)
        except (TypeError, ValueError):
            raise LimitError(field, "needs a numeric matrix and numeric bounds", matrix) from None
        if w.ndim != 2 or w.shape[0] == 0 or not np.all(np.isfinite(w)):
            raise LimitError(f"{field}.matrix", "must be a non-empty finite matrix", matrix)
        if lo.shape != (w.shape[0],) or hi.shape != (w.shape[0],):
            raise LimitError(
                field, f"lower and upper need {w.shape[0]} values (one per row)", (lower, upper)
            )
        for k in range(w.shape[0]):
            if not lo[k] < hi[k] or np.isnan(lo[k]) or np.isnan(hi[k]):
                raise LimitError(f"{field}.lower[{k}]", "must be less than upper", float(lo[k]))
        self.field = field
        self.matrix, self.lower, self.upper = w, lo, hi

    def _check(self, system: System) -> None:
        if self.matrix.shape[1] != system.n:
            raise LimitError(
                f"{self.field}.matrix",
                f"needs {system.n} columns (one per coordinate)",
                self.matrix.tolist(),
            )

    def row_names(self, system: System) -> list[str]:
        self._check(system)
        return [f"W{k + 1}" for k in range(self.matrix.shape[0])]

    def bounds(self, system: System) -> tuple[FloatArray, FloatArray]:
        self._check(system)
        return self.lower.copy(), self.upper.copy()

    def coefficients(
        self, system: System, q: FloatArray, dq: FloatArray, ddq: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        a, b, c = system.path_coefficients(q, dq, ddq)
        w = self.matrix.T
        return a @ w, b @ w, c @ w, np.zeros((len(q), self.matrix.shape[0]))

    def quantity(
        self,
        system: System,
        q: FloatArray,
        v: FloatArray,
        acc: FloatArray,
        direction: FloatArray | None = None,
    ) -> FloatArray:
        out: FloatArray = system.inverse_dynamics(q, v, acc) @ self.matrix.T
        return out
