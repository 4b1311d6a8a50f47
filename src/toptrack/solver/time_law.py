"""The time law ``s(t)`` of a solution: a chain of smooth segments of extremal curves."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..integrate.rk import Step
from .curves import Active, PhaseRhs

__all__ = ["Segment", "TimeLaw"]

FloatArray = NDArray[np.float64]
Segments = int | NDArray[np.int64] | None
"""A segment index for all times, one per time, or ``None`` (the segment each time is in)."""


@dataclass(frozen=True)
class Segment:
    """Part of one integration step, placed on the solution's time axis.

    The step is evaluated in its own (local) time; global time is
    ``start + (local − local_lo)``, so a segment starts exactly where its predecessor ends
    even when the curve's local clock reads large values (a long motion, a curve integrated
    backward from the end).
    """

    step: Step
    local_lo: float
    local_hi: float
    start: float
    rhs: PhaseRhs
    mode: int
    piece: int = 0
    """Index of the path piece (between stops) the segment moves on."""

    @property
    def t_start(self) -> float:
        return self.start

    @property
    def t_end(self) -> float:
        return self.start + (self.local_hi - self.local_lo)

    @property
    def active(self) -> Active:
        return self.rhs.active


class TimeLaw:
    """``s(t)``, ``ṡ(t)``, ``s̈(t)`` on ``[0, duration]`` (dense, to the integrator's order)."""

    def __init__(self, segments: list[Segment]):
        # among segments starting at the same time the lookup takes the last: the longest
        segments = sorted(segments, key=lambda sg: (sg.t_start, sg.t_end - sg.t_start))
        self.segments = segments
        self._starts = np.array([sg.t_start for sg in segments])
        self.duration = float(segments[-1].t_end)

    @property
    def knots(self) -> FloatArray:
        """Segment boundaries (including 0 and the duration)."""
        return np.append(self._starts, self.duration)

    def segment_index(self, t: ArrayLike, segment: Segments = None) -> NDArray[np.int64]:
        """Index of the segment at times ``t`` (at a boundary, the later one), or ``segment``
        for all of them when given."""
        tt = np.asarray(t, dtype=float)
        if segment is not None:  # (one for all times, or one per time)
            return np.broadcast_to(np.asarray(segment, dtype=np.int64), tt.shape).copy()
        idx = np.searchsorted(self._starts, tt, side="right") - 1
        return np.clip(idx, 0, len(self.segments) - 1)

    def pieces(self, t: ArrayLike, segment: Segments = None) -> NDArray[np.int64]:
        """Index of the path piece (between stops) at times ``t``."""
        tt = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration)
        idx = self.segment_index(tt, segment)
        return np.array([self.segments[int(i)].piece for i in idx], dtype=int)

    def evaluate(
        self, t: ArrayLike, segment: Segments = None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(s, ṡ, s̈)`` at times ``t`` (clipped to ``[0, duration]``); with ``segment``, on
        that segment (or, an array of indices, each time on its own), extended to ``t`` — the
        one-sided values at its ends, where the acceleration jumps."""
        given = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration)
        tt = given.ravel()
        idx = self.segment_index(given, segment).ravel()
        s = np.empty(tt.shape)
        sd = np.empty(tt.shape)
        sdd = np.empty(tt.shape)
        # the times of each segment, in their order (a stable sort: the same batches as a
        # mask per segment, without a pass over all times for each of them)
        order = np.argsort(idx, kind="stable")
        cuts = np.flatnonzero(np.diff(idx[order])) + 1
        for mask in np.split(order, cuts) if order.size else []:
            seg = self.segments[int(idx[mask[0]])]
            local = np.clip(seg.local_lo + (tt[mask] - seg.start), seg.local_lo, seg.local_hi)
            y = seg.step(local).reshape(2, -1)
            # clamped just inside the segment's stretch between knots (≤ 1 ulp), so that the
            # path is evaluated on the same side of a knot as the segment's coefficients
            window = seg.rhs.window
            s_seg = seg.rhs.origin + y[0]
            s[mask] = s_seg if window is None else np.clip(s_seg, window[0], window[1])
            sd[mask] = y[1]
            fast = getattr(seg.step, "path_acceleration", None)  # (compiled steps)
            if fast is not None:
                sdd[mask] = fast(y[0], y[1])
            else:
                co = seg.rhs.coefficients(y[0])
                sdd[mask] = seg.rhs.acceleration(co, y[1])
        return s.reshape(given.shape), sd.reshape(given.shape), sdd.reshape(given.shape)
