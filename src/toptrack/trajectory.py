"""The optimal motion in configuration space: the time law composed with the path."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InputError
from .path.base import Path
from .solver.time_law import Segments, TimeLaw
from .system.base import System
from .system.drive import DriveModel

__all__ = ["Samples", "Trajectory"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Samples:
    """A sampled motion.  Arrays have one row per sample.

    ``t`` (s); ``q`` (rad or m), ``qd = q̇``, ``qdd = q̈`` (``(N, n)``); ``force`` the actuator
    forces (N or N m, ``(N, n)``): the generalized forces ``Q = M q̈ + h + g`` plus the friction
    of the problem's force limits, if any; ``s``, ``sd``, ``sdd`` the path parameter and its
    derivatives; ``progress`` the user's progress value σ.  With DC drives (seed §6),
    ``force`` is the link torque τ the gears deliver, and ``voltage`` (V), ``current`` (A) and
    ``back_emf`` (V) are the drives' (``None`` without drives).
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    force: FloatArray
    s: FloatArray
    sd: FloatArray
    sdd: FloatArray
    progress: FloatArray
    coordinates: tuple[str, ...]
    voltage: FloatArray | None = None
    current: FloatArray | None = None
    back_emf: FloatArray | None = None

    @property
    def Q(self) -> FloatArray:
        """Alias of ``force`` (the seed paper's ``Q_j``, plus friction if any)."""
        return self.force

    def columns(self) -> tuple[list[str], FloatArray]:
        """Header and table ``t, q…, q̇…, q̈…, Q…`` (for CSV), then with drives the voltages
        ``U…``, currents ``I…`` and back-EMFs ``E…``."""
        names = list(self.coordinates)
        header = (
            ["t"]
            + names
            + [f"{c}_dot" for c in names]
            + [f"{c}_ddot" for c in names]
            + [f"Q_{c}" for c in names]
        )
        parts = [self.t, self.q, self.qd, self.qdd, self.force]
        for prefix, values in (("U", self.voltage), ("I", self.current), ("E", self.back_emf)):
            if values is not None:
                header += [f"{prefix}_{c}" for c in names]
                parts.append(values)
        return header, np.column_stack(parts)


class Trajectory:
    """``q(t) = q(s(t))``, ``q̇ = q′ṡ``, ``q̈ = q′s̈ + q″ṡ²`` and ``Q`` by inverse dynamics."""

    def __init__(
        self,
        system: System,
        path: Path,
        time_law: TimeLaw,
        friction: Callable[[FloatArray, FloatArray], FloatArray] | None = None,
        drives: DriveModel | None = None,
    ):
        self.friction = friction
        self.drives = drives
        self.system = system
        self.path = path
        self.time_law = time_law
        self._pieces = path.pieces() if len(path.stops) else []

    @property
    def duration(self) -> float:
        return self.time_law.duration

    def evaluate(self, t: ArrayLike, segment: Segments = None) -> Samples:
        """The motion at times ``t`` (s).  After the end the system rests at the end point,
        held by the static forces ``Q = ∂Π/∂q``.  With ``segment`` (an index into
        ``time_law.segments``, or an array of one per time) all times are evaluated on that
        segment: at its ends, the one-sided values of the forces, which jump at a switch."""
        return self.evaluate_with_dynamics(t, segment)[0]

    def evaluate_with_dynamics(
        self, t: ArrayLike, segment: Segments = None
    ) -> tuple[Samples, FloatArray, FloatArray]:
        """:meth:`evaluate`, the inverse dynamics ``RNEA(q, q̇, q̈)`` of the samples without
        friction (``(N, n)``, N·m) computed once for the forces, and the path tangent ``q′``
        there (``(N, n)``; :meth:`tangent` where ``segment`` is ``None``)."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        s, sd, sdd = self.time_law.evaluate(tt, segment)
        after = tt > self.duration
        sd = np.where(after, 0.0, sd)
        sdd = np.where(after, 0.0, sdd)
        q, dq, ddq = self._path_at(tt, s, segment)
        qd = dq * sd[:, None]
        qdd = dq * sdd[:, None] + ddq * (sd * sd)[:, None]
        rnea = self.system.inverse_dynamics(q, qd, qdd)
        force = rnea
        if self.friction is not None:  # Coulomb friction opposes the direction of motion q′
            force = force + self.friction(qd, dq)
        drive: dict[str, FloatArray] = {}
        if self.drives is not None:  # Coulomb friction takes the sign of the motion q′
            drive = {
                "voltage": self.drives.voltage(force, qd, qdd, sign_of=dq),
                "current": self.drives.current(force, qd, qdd, sign_of=dq),
                "back_emf": self.drives.back_emf(qd),
            }
        samples = Samples(
            tt,
            q,
            qd,
            qdd,
            force,
            s,
            sd,
            sdd,
            self.path.progress(s),
            tuple(self.system.coordinates),
            **drive,
        )
        return samples, rnea, dq

    def configuration(self, t: ArrayLike) -> FloatArray:
        """The configuration ``q(t)`` alone (``(N, n)``, coordinate units): the ``q`` of
        :meth:`evaluate`, without the velocities' and forces' work."""
        return self._on_path(t)[0]

    def tangent(self, t: ArrayLike) -> FloatArray:
        """The path tangent ``q′`` at times ``t`` (``(N, n)``; the direction the motion moves
        in, defined at rest points too)."""
        return self._on_path(t)[1]

    def _on_path(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        return self._path_at(tt, self.time_law.evaluate(tt)[0])

    def _path_at(
        self, t: FloatArray, s: FloatArray, segment: Segments = None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``q, q′, q″`` at ``s(t)``; on a path with stops, from the piece the motion is on
        at ``t`` (at a corner ``q′`` jumps, and ``s`` alone does not say which side)."""
        if not self._pieces:
            return self.path.evaluate(s)
        idx = self.time_law.pieces(t, segment)
        q, dq, ddq = (np.empty((len(s), self.path.n)) for _ in range(3))
        for k in np.unique(idx):
            mask = idx == k
            q[mask], dq[mask], ddq[mask] = self._pieces[int(k)].evaluate(s[mask])
        return q, dq, ddq

    def sample(self, rate: float) -> Samples:
        """Samples at ``rate`` Hz: ``t_k = k / rate`` for ``k = 0 … ⌈t₁·rate⌉``.

        The grid is uniform; its last sample is the first one at or after the end of the
        motion (the system is at rest there).
        """
        if (
            isinstance(rate, bool)
            or not isinstance(rate, int | float)
            or not math.isfinite(rate)
            or rate <= 0
        ):
            raise InputError("rate", "must be a positive number of samples per second (Hz)", rate)
        count = math.ceil(self.duration * rate - 1e-9) + 1
        if count > 50_000_000:
            raise InputError("rate", f"gives {count} samples; too many", rate)
        return self.evaluate(np.arange(count) / float(rate))
