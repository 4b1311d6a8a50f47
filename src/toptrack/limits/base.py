"""Limits and their projection on a path.

Every limit becomes, on a path ``q(s)``, a set of *rows* — one per bounded quantity:

* second-order rows (forces, torques, accelerations, linear combinations of forces):
  ``lo ≤ a(s)·s̈ + b(s)·ṡ² + d(s)·ṡ + c(s) ≤ hi`` (``../shared/design.md`` §1);
* first-order rows (joint velocities): ``lo ≤ e(s)·ṡ ≤ hi``.

:class:`ProjectedLimits` stacks the rows of all limits of a problem; the phase-plane solver
sees only these rows, never the robot.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..path.base import Path
from ..system.base import System

__all__ = ["Coefficients", "FirstOrderLimit", "Limit", "ProjectedLimits", "SecondOrderLimit"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Coefficients:
    """Row coefficients at ``N`` path parameters.

    Second-order rows: ``a, b, c, d, lo, hi`` of shape ``(N, m)``.  First-order rows:
    ``e, elo, ehi`` of shape ``(N, r)`` (``r`` may be 0), and ``ed = de/ds``.
    """

    a: FloatArray
    b: FloatArray
    c: FloatArray
    d: FloatArray
    lo: FloatArray
    hi: FloatArray
    e: FloatArray
    elo: FloatArray
    ehi: FloatArray
    ed: FloatArray

    def values(self, sd: ArrayLike, sdd: ArrayLike) -> FloatArray:
        """The bounded quantities ``a s̈ + b ṡ² + d ṡ + c`` at ``(ṡ, s̈)`` (``(N,)`` each)."""
        v = np.asarray(sd, dtype=float)[:, None]
        u = np.asarray(sdd, dtype=float)[:, None]
        out: FloatArray = self.a * u + self.b * v * v + self.d * v + self.c
        return out

    def velocity_cap(self) -> FloatArray:
        """Largest ``ṡ ≥ 0`` the first-order rows allow at each point (``inf`` if none)."""
        if self.e.shape[1] == 0:
            return np.full(self.e.shape[0], np.inf)
        with np.errstate(divide="ignore", invalid="ignore"):
            cap = np.where(
                self.e > 0, self.ehi / self.e, np.where(self.e < 0, self.elo / self.e, np.inf)
            )
        return np.asarray(np.min(np.where(np.isnan(cap), np.inf, cap), axis=1), dtype=float)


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
    def quantity(
        self,
        system: System,
        q: FloatArray,
        v: FloatArray,
        acc: FloatArray,
        direction: FloatArray | None = None,
    ) -> FloatArray:
        """The bounded quantity computed directly from the motion ``(q, q̇, q̈)``.

        Used by the independent verification of a result: it must not go through the
        projected coefficients.  ``direction`` (``(N, n)``, optional) is the direction of the
        motion (the path tangent q′): Coulomb friction takes its sign where ``q̇ = 0`` (at a
        rest point static friction may take any value up to F, and the motion uses F in the
        direction it moves off).
        """

    def breakpoints(self, system: System, path: Path) -> FloatArray:
        """Path parameters where this limit's rows are not smooth (e.g. Coulomb friction
        where a joint's velocity changes sign); empty by default."""
        return np.zeros(0)


class SecondOrderLimit(Limit):
    """Rows ``lo ≤ a s̈ + b ṡ² + d ṡ + c ≤ hi``."""

    @abstractmethod
    def coefficients(
        self, system: System, q: FloatArray, dq: FloatArray, ddq: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(a, b, c, d)`` of each row at path points (``(N, rows)`` each)."""


class FirstOrderLimit(Limit):
    """Rows ``lo ≤ e ṡ ≤ hi``."""

    @abstractmethod
    def coefficients(
        self, system: System, q: FloatArray, dq: FloatArray, ddq: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """``(e, de/ds)`` of each row at path points (``(N, rows)`` each)."""


class ProjectedLimits:
    """All limits of a problem projected on its path (rows with a finite bound only)."""

    def __init__(self, system: System, path: Path, limits: Sequence[Limit]):
        self.system = system
        self.path = path
        self.limits = list(limits)
        self.second = [lim for lim in self.limits if isinstance(lim, SecondOrderLimit)]
        self.first = [lim for lim in self.limits if isinstance(lim, FirstOrderLimit)]
        self.names, self.kinds, self.lo, self.hi, self._keep2 = self._stack(self.second)
        self.vnames, self.vkinds, self.elo, self.ehi, self._keep1 = self._stack(self.first)
        bps = [path.breakpoints] + [lim.breakpoints(system, path) for lim in self.limits]
        inner = np.unique(np.concatenate(bps)) if bps else np.zeros(0)
        self.breakpoints: FloatArray = inner[(inner > path.s_start) & (inner < path.s_end)]

    def _stack(
        self, limits: Sequence[Limit]
    ) -> tuple[list[str], list[str], FloatArray, FloatArray, list[NDArray[np.bool_]]]:
        names: list[str] = []
        kinds: list[str] = []
        los: list[FloatArray] = []
        his: list[FloatArray] = []
        keep: list[NDArray[np.bool_]] = []
        for limit in limits:
            lo, hi = limit.bounds(self.system)
            mask = np.isfinite(lo) | np.isfinite(hi)
            keep.append(mask)
            names += [nm for nm, k in zip(limit.row_names(self.system), mask, strict=True) if k]
            kinds += [limit.kind] * int(mask.sum())
            los.append(lo[mask])
            his.append(hi[mask])
        lo_all = np.concatenate(los) if los else np.zeros(0)
        hi_all = np.concatenate(his) if his else np.zeros(0)
        return names, kinds, lo_all, hi_all, keep

    @property
    def m(self) -> int:
        """Number of second-order rows."""
        return len(self.names)

    @property
    def r(self) -> int:
        """Number of first-order (velocity) rows."""
        return len(self.vnames)

    def evaluate(self, s: ArrayLike) -> Coefficients:
        """Row coefficients at path parameters ``s`` (``(N,)``)."""
        return self.evaluate_with_tangent(s)[0]

    def evaluate_with_tangent(self, s: ArrayLike) -> tuple[Coefficients, FloatArray]:
        """Row coefficients at ``s`` and the path's tangent ``q′(s)`` (``(N, n)``) that went
        into them."""
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        q, dq, ddq = self.path.evaluate(ss)
        return self._coefficients(q, dq, ddq), dq

    def _coefficients(self, q: FloatArray, dq: FloatArray, ddq: FloatArray) -> Coefficients:
        count = len(q)
        parts = [lim.coefficients(self.system, q, dq, ddq) for lim in self.second]
        if parts:
            a, b, c, d = (
                np.concatenate(
                    [p[i][:, k] for p, k in zip(parts, self._keep2, strict=True)], axis=1
                )
                for i in range(4)
            )
        else:
            a = b = c = d = np.zeros((count, 0))
        if self.first:
            pairs = [lim.coefficients(self.system, q, dq, ddq) for lim in self.first]
            e = np.concatenate(
                [p[0][:, k] for p, k in zip(pairs, self._keep1, strict=True)], axis=1
            )
            ed = np.concatenate(
                [p[1][:, k] for p, k in zip(pairs, self._keep1, strict=True)], axis=1
            )
        else:
            e = ed = np.zeros((count, 0))
        return Coefficients(
            a,
            b,
            c,
            d,
            np.broadcast_to(self.lo, (count, self.m)),
            np.broadcast_to(self.hi, (count, self.m)),
            e,
            np.broadcast_to(self.elo, (count, self.r)),
            np.broadcast_to(self.ehi, (count, self.r)),
            ed,
        )
