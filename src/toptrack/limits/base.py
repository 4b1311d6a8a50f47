"""Limits and their projection on a path.

Every limit that is linear in the generalized forces becomes, on a path ``q(s)``, a set of
*rows* — one per bounded quantity — of the form

    lo(s) ≤ a(s)·s̈ + b(s)·ṡ² + d(s)·ṡ + c(s) ≤ hi(s)

(``../shared/design.md`` §1).  :class:`ProjectedLimits` stacks the rows of all limits of a
problem; the phase-plane solver sees only these rows, never the robot.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..path.base import Path
from ..system.base import System

__all__ = ["Coefficients", "Limit", "ProjectedLimits"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Coefficients:
    """Row coefficients at ``N`` path parameters: each array has shape ``(N, m)``."""

    a: FloatArray
    b: FloatArray
    c: FloatArray
    d: FloatArray
    lo: FloatArray
    hi: FloatArray

    def values(self, sd: ArrayLike, sdd: ArrayLike) -> FloatArray:
        """The bounded quantities ``a s̈ + b ṡ² + d ṡ + c`` at ``(ṡ, s̈)`` (``(N,)`` each)."""
        v = np.asarray(sd, dtype=float)[:, None]
        u = np.asarray(sdd, dtype=float)[:, None]
        out: FloatArray = self.a * u + self.b * v * v + self.d * v + self.c
        return out


class Limit(ABC):
    """A kind of limit that knows how to project itself on a path."""

    kind: str
    """Short name used in reports (``"force"``, ``"velocity"`` …)."""

    @abstractmethod
    def row_names(self, system: System) -> list[str]:
        """One name per row, e.g. ``["Q1", "Q2"]``."""

    @abstractmethod
    def bounds(self, system: System) -> tuple[FloatArray, FloatArray]:
        """Constant ``(lo, hi)`` of each row (``±inf`` where unbounded)."""

    @abstractmethod
    def coefficients(
        self, system: System, q: FloatArray, dq: FloatArray, ddq: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(a, b, c, d)`` of each row at path points (``(N, rows)`` each)."""

    @abstractmethod
    def quantity(self, system: System, q: FloatArray, v: FloatArray, acc: FloatArray) -> FloatArray:
        """The bounded quantity computed directly from the motion ``(q, q̇, q̈)``.

        Used by the independent verification of a result: it must not go through the
        projected coefficients.
        """


class ProjectedLimits:
    """All limits of a problem projected on its path (rows with finite bounds only)."""

    def __init__(self, system: System, path: Path, limits: Sequence[Limit]):
        self.system = system
        self.path = path
        self.limits = list(limits)
        names: list[str] = []
        los: list[FloatArray] = []
        his: list[FloatArray] = []
        keep: list[NDArray[np.bool_]] = []
        for limit in self.limits:
            lo, hi = limit.bounds(system)
            mask = np.isfinite(lo) | np.isfinite(hi)
            keep.append(mask)
            names += [nm for nm, k in zip(limit.row_names(system), mask, strict=True) if k]
            los.append(lo[mask])
            his.append(hi[mask])
        self._keep = keep
        self.names: list[str] = names
        self.lo = np.concatenate(los) if los else np.zeros(0)
        self.hi = np.concatenate(his) if his else np.zeros(0)

    @property
    def m(self) -> int:
        """Number of rows."""
        return len(self.names)

    def evaluate(self, s: ArrayLike) -> Coefficients:
        """Row coefficients at path parameters ``s`` (``(N,)``)."""
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        q, dq, ddq = self.path.evaluate(ss)
        parts = [limit.coefficients(self.system, q, dq, ddq) for limit in self.limits]
        a, b, c, d = (
            np.concatenate([p[i][:, k] for p, k in zip(parts, self._keep, strict=True)], axis=1)
            for i in range(4)
        )
        count = len(ss)
        lo = np.broadcast_to(self.lo, (count, self.m))
        hi = np.broadcast_to(self.hi, (count, self.m))
        return Coefficients(a, b, c, d, lo, hi)
