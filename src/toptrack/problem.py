"""A time-optimal motion problem: a system, a path along which it moves, and its limits."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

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
        s = np.linspace(self.path.s_start, self.path.s_end, 33)
        q = self.path.evaluate(s)[0]
        self.system.check_metric(q)

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(self.system.coordinates)

    def projected_limits(self) -> ProjectedLimits:
        """The limits projected on the path (what the phase-plane solver sees)."""
        return ProjectedLimits(self.system, self.path, self.limits)
