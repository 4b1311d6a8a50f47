"""The path interface: a curve ``q(s)`` in configuration space with ``q′(s)`` and ``q″(s)``.

``s`` is the path parameter used by the solver; it increases from ``s_start`` to ``s_end``.
For the seed paper's implicit trajectories it is the progress variable σ(q) itself, or −σ when
σ decreases along the motion (``progress(s)`` gives σ back).  Units: ``q`` in the system's
coordinates (rad, m), ``s`` in the progress variable's unit, ``q′ = dq/ds``, ``q″ = d²q/ds²``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Path"]

FloatArray = NDArray[np.float64]


class Path(ABC):
    """A parametrized path ``s ↦ q(s)`` on ``[s_start, s_end]``."""

    s_start: float
    s_end: float
    coordinates: tuple[str, ...]
    progress_name: str = "s"
    direction: float = 1.0
    """``+1`` if the progress value σ increases along the motion (σ = s), ``−1`` if not (σ = −s)."""

    @property
    def n(self) -> int:
        return len(self.coordinates)

    @abstractmethod
    def evaluate(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(q, q′, q″)`` at the parameters ``s`` (shape ``(N,)``), each of shape ``(N, n)``."""

    def progress(self, s: ArrayLike) -> FloatArray:
        """The user's progress value σ at path parameter ``s``."""
        return np.asarray(self.direction * np.asarray(s, dtype=float), dtype=float)

    def residual(self, q: ArrayLike) -> FloatArray:
        """How far configurations ``q`` (``(N, n)``) are from the path's defining equations.

        For an implicit path these are the constraint values ``|f^M(q)|`` (``(N, m)``); paths
        defined explicitly return an empty ``(N, 0)`` array.
        """
        qq = np.atleast_2d(np.asarray(q, dtype=float))
        return np.zeros((qq.shape[0], 0))

    @property
    def breakpoints(self) -> FloatArray:
        """Interior parameters where the path is less smooth (knots): the solver never lets an
        integration step straddle one.  Empty for smooth paths."""
        return np.zeros(0)

    @property
    def stops(self) -> FloatArray:
        """Interior parameters where the motion must come to rest (corners, where ``q′``
        jumps): the solver solves the pieces between them separately.  Empty by default."""
        return np.zeros(0)

    def pieces(self) -> list[Path]:
        """The path split at its :attr:`stops`: smooth paths whose ``q′`` at each end is the
        one-sided derivative of that side (just ``[self]`` without stops)."""
        return [self]

    @property
    def q_start(self) -> FloatArray:
        return np.asarray(self.evaluate(np.array([self.s_start]))[0][0], dtype=float)

    @property
    def q_end(self) -> FloatArray:
        return np.asarray(self.evaluate(np.array([self.s_end]))[0][0], dtype=float)
