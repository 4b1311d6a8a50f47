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
        _check_metric_along(self.system, self.path)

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

    def projected_limits(self) -> ProjectedLimits:
        """The limits projected on the path (what the phase-plane solver sees)."""
        return ProjectedLimits(self.system, self.path, self.limits)


def _conditioning(system: System, path: Path, s: np.ndarray) -> np.ndarray:
    eig = np.linalg.eigvalsh(system.mass_matrix(path.evaluate(s)[0]))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(eig[:, 0] / np.abs(eig[:, -1]), dtype=float)


def _check_metric_along(system: System, path: Path) -> None:
    """The mass matrix must be symmetric positive definite all along the path.

    Checked at 257 points, then each local minimum of ``λ_min/λ_max`` is refined by a bounded
    scalar minimization, so an isolated singular point between samples is found too.
    """
    from scipy.optimize import minimize_scalar

    s = np.linspace(path.s_start, path.s_end, 257)
    q = path.evaluate(s)[0]
    system.check_metric(q)  # symmetric, finite, positive definite at the samples
    ratio = _conditioning(system, path, s)
    interior = np.nonzero((ratio[1:-1] <= ratio[:-2]) & (ratio[1:-1] <= ratio[2:]))[0] + 1
    for i in interior[np.argsort(ratio[interior])][:4]:
        res = minimize_scalar(
            lambda x: float(_conditioning(system, path, np.array([x]))[0]),
            bounds=(s[i - 1], s[i + 1]),
            method="bounded",
            options={"xatol": 1e-14 * (path.s_end - path.s_start)},
        )
        system.check_metric(path.evaluate(np.array([res.x]))[0])
