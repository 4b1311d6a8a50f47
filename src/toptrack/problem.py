"""A time-optimal motion problem: a system, a path along which it moves, and its limits."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import InputError
from .limits.base import Limit, ProjectedLimits
from .path.base import Path
from .system.base import System

__all__ = ["Problem"]


@dataclass
class Problem:
    """Move ``system`` from rest at the start of ``path`` to rest at its end in minimum time,
    subject to ``limits``.

    Construction validates the pieces against each other (coordinates, limit sizes) and checks
    that the mass matrix is positive definite along the path.
    """

    system: System
    path: Path
    limits: Sequence[Limit]
    start_velocity: float = 0.0
    """Path velocity of the progress variable at the start, ``dσ/dt`` (0: from rest)."""
    end_velocity: float = 0.0
    """Path velocity of the progress variable at the end (0: to rest)."""
    name: str = ""
    description: str = ""
    metadata: dict[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.system, System):
            raise InputError("system", "must be a toptrack System", type(self.system).__name__)
        if not isinstance(self.path, Path):
            raise InputError("path", "must be a toptrack Path", type(self.path).__name__)
        if tuple(self.path.coordinates) != tuple(self.system.coordinates):
            raise InputError(
                "path",
                f"is over coordinates {list(self.path.coordinates)} but the system has "
                f"{list(self.system.coordinates)}",
                list(self.path.coordinates),
            )
        limits = list(self.limits)
        if not limits:
            raise InputError("limits", "at least one limit is required", limits)
        for k, limit in enumerate(limits):
            if not isinstance(limit, Limit):
                raise InputError(f"limits[{k}]", "must be a toptrack Limit", type(limit).__name__)
            limit.row_names(self.system)  # validates sizes against the system
        self.limits = limits
        self._check_drives()
        for label in ("start_velocity", "end_velocity"):
            value = getattr(self, label)
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not np.isfinite(value)
            ):
                raise InputError(label, "must be a finite number", value)
            if value * self.path.direction < 0:
                raise InputError(
                    label,
                    f"must have the sign of the motion ({self.path.progress_name}"
                    f" {'increases' if self.path.direction > 0 else 'decreases'})",
                    value,
                )
        # the path at 1,025 points (257 without position limits): each check takes its
        # samples from the one evaluation (257 is every fourth of 1,025, bitwise), which for
        # an implicit or Cartesian path is a Newton projection a point
        fine = self.system.position_limits is not None
        s = np.linspace(self.path.s_start, self.path.s_end, 1025 if fine else 257)
        q, dq, ddq = self.path.evaluate(s)
        every = 4 if fine else 1
        _check_metric_along(self.system, self.path, s[::every], q[::every])
        if fine:
            _check_position_limits(self.system, self.path, s, q, ddq)
        _check_end_tangents(self.path, s[::every], dq[::every])

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(self.system.coordinates)

    @property
    def friction_limit(self) -> Any:
        """The force limit that carries friction (``None`` without friction)."""
        from .limits.force import ForceLimit

        for limit in self.limits:
            if isinstance(limit, ForceLimit) and limit.has_friction:
                return limit
        return None

    @property
    def drives(self) -> Any:
        """The DC drive model of the problem's voltage/current limits (``None`` without)."""
        from .limits.drive import DriveLimit

        for limit in self.limits:
            if isinstance(limit, DriveLimit):
                return limit.drives
        return None

    def _check_drives(self) -> None:
        from .limits.drive import DriveLimit

        models = [lim.drives for lim in self.limits if isinstance(lim, DriveLimit)]
        if not models:
            return
        if any(not m.same_as(models[0]) for m in models[1:]):
            raise InputError(
                "limits", "voltage and current limits must share one drive model", len(models)
            )
        fl = self.friction_limit
        if fl is not None:
            raise InputError(
                fl._friction_fields[0] if fl.viscous is not None else fl._friction_fields[1],
                "with DC drives, give the friction in the drive model "
                "(drives: viscous_friction, coulomb_friction)",
                "friction on the torque limit",
            )

    def projected_limits(self) -> ProjectedLimits:
        """The limits projected on the path (what the phase-plane solver sees)."""
        return ProjectedLimits(self.system, self.path, self.limits)


def _conditioning(system: System, path: Path, s: np.ndarray) -> np.ndarray:
    eig = np.linalg.eigvalsh(system.mass_matrix(path.evaluate(s)[0]))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(eig[:, 0] / np.abs(eig[:, -1]), dtype=float)


def _check_metric_along(system: System, path: Path, s: np.ndarray, q: np.ndarray) -> None:
    """The mass matrix must be symmetric positive definite all along the path.

    Checked at the 257 points ``s`` (``q`` the path there); between two samples ``h`` apart,
    ``λ_min`` is at least the smaller sampled value less ``h² max‖M″‖₂ / 8`` (``λ_min`` is
    concave in ``M`` and ``M`` departs from its chord by at most that — Weyl's inequality),
    ``λ_max`` at most the larger plus it.  Only where that does not keep ``λ_min/λ_max``
    above the singular threshold is a local minimum of the ratio (or the first or last
    interval) refined by a bounded scalar minimization, so an isolated singular point
    between samples is still found.
    ``max‖M″‖`` is *estimated*, by twice the largest sampled second difference (Frobenius
    norm, an upper bound of the spectral one): a metric with detail finer than the sampling
    (aliased away by it) is not seen — as it was not before, unless among the four smallest
    sampled minima.
    """
    from .integrate.scalar import minimize_bounded
    from .system.base import SINGULAR_METRIC

    m = system.mass_matrix(q)
    eig = system.metric_spectrum(q, m)  # symmetric, finite, positive definite at the samples
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = eig[:, 0] / np.abs(eig[:, -1])
    second = m[2:] - 2.0 * m[1:-1] + m[:-2]  # h² M″ (to second order)
    rise = 2.0 * float(np.max(np.sqrt(np.sum(second * second, axis=(1, 2))))) / 8.0
    low = np.minimum(eig[:-1, 0], eig[1:, 0]) - rise  # on each interval between samples
    high = np.maximum(eig[:-1, -1], eig[1:, -1]) + rise
    safe = low > SINGULAR_METRIC * np.maximum(high, 1e-300)
    interior = np.nonzero((ratio[1:-1] <= ratio[:-2]) & (ratio[1:-1] <= ratio[2:]))[0] + 1
    interior = interior[~(safe[interior - 1] & safe[interior])]
    brackets = [(s[i - 1], s[i + 1]) for i in interior[np.argsort(ratio[interior])][:4]]
    # (the end intervals: a minimum there is not a sampled local one)
    brackets += [(s[k], s[k + 1]) for k in sorted({0, len(safe) - 1}) if not safe[k]]
    for lo, hi in brackets:
        x, _ = minimize_bounded(
            lambda x: float(_conditioning(system, path, np.array([x]))[0]),
            lo,
            hi,
            xatol=1e-14 * (path.s_end - path.s_start),
        )
        system.check_metric(path.evaluate(np.array([x]))[0])


def _check_position_limits(
    system: System, path: Path, s: np.ndarray, q: np.ndarray, ddq: np.ndarray
) -> None:
    """The path must stay inside the joint position limits (when the system has them).

    Sampled at the 1025 points ``s`` (``q``, ``q″`` the path there).  Between samples ``h``
    apart a coordinate rises above its sampled values by at most ``h² max|q″| / 8``; only
    where that does not already keep it inside the bound is the extremum refined by a
    bounded scalar search, so an excursion between samples is still found.
    """
    limits = system.position_limits
    if limits is None:
        return
    from .errors import PathError
    from .integrate.scalar import minimize_bounded

    lower, upper = (np.asarray(x, dtype=float) for x in limits)
    # twice the sampled curvature, for safety: the bound on the rise between samples
    rise = 2.0 * np.max(np.abs(ddq), axis=0) * (s[1] - s[0]) ** 2 / 8.0
    for j, name in enumerate(system.coordinates):
        for bound, sign in ((upper[j], 1.0), (lower[j], -1.0)):
            if not np.isfinite(bound):
                continue
            excess = sign * (q[:, j] - bound)
            k = int(np.argmax(excess))
            worst_s, worst = float(s[k]), float(excess[k])
            if -rise[j] <= worst <= 0:
                lo_s, hi_s = float(s[max(k - 1, 0)]), float(s[min(k + 1, len(s) - 1)])

                def inside(x: float, j: int = j, sign: float = sign, bound: float = bound) -> float:
                    return -sign * (float(path.evaluate(np.array([x]))[0][0, j]) - bound)

                worst_s, fun = minimize_bounded(
                    inside, lo_s, hi_s, xatol=1e-12 * (path.s_end - path.s_start)
                )
                worst = -fun
            if worst > 1e-12 * max(1.0, abs(bound)):
                out = np.nonzero(excess > 0)[0]
                if out.size and out[0] > 0:  # where it first leaves: bisect the crossing
                    a, b = float(s[out[0] - 1]), float(s[out[0]])
                    for _ in range(60):
                        mid = 0.5 * (a + b)
                        qm = float(path.evaluate(np.array([mid]))[0][0, j])
                        a, b = (mid, b) if sign * (qm - bound) <= 0 else (a, mid)
                    worst_s = b
                elif out.size:
                    worst_s = float(s[0])
                side = "upper" if sign > 0 else "lower"
                value = float(path.evaluate(np.array([worst_s]))[0][0, j])
                raise PathError(
                    "path",
                    f"leaves the {side} position limit of joint {name!r} ({bound:.6g}) at "
                    f"{path.progress_name} = "
                    f"{float(path.progress(worst_s)):.10g} (q = {value:.6g} there; "
                    f"{'up to' if sign > 0 else 'down to'} {bound + sign * worst:.6g})",
                    value,
                    progress=float(path.progress(worst_s)),
                )


def _check_end_tangents(path: Path, s: np.ndarray, dq: np.ndarray) -> None:
    """``q′`` must not vanish at an end of the path: there ``ṡ`` is not the speed of any
    motion (every joint has ``q′_j = 0``) and the phase plane in ``s`` degenerates (``dq``:
    ``q′`` at the 257 points ``s``, whose largest norm is the scale)."""
    from .errors import PathError

    scale = float(np.max(np.linalg.norm(dq, axis=1)))
    for k, label in ((0, "start"), (-1, "end")):
        if not float(np.linalg.norm(dq[k])) > 1e-9 * scale:
            hint = (
                " (a PCHIP spline has zero end slopes where the data turn back or stand "
                "still: use interpolation: cubic, or an extra waypoint)"
                if getattr(path, "interpolation", "") == "pchip"
                else ""
            )
            raise PathError(
                "path",
                f"its tangent q′ vanishes at the {label} ({path.progress_name} = "
                f"{float(path.progress(s[k])):.10g}): no joint moves with the path parameter "
                f"there, so the path velocity is undefined{hint}",
                None,
                show_value=False,
                progress=float(path.progress(s[k])),
            )
