"""Robots described by URDF files, through Pinocchio (``pip install pin``).

The dynamics ``M(q) q̈ + h(q, q̇) + g(q) = τ`` come from Pinocchio's algorithms: the composite
rigid-body algorithm for ``M`` (CRBA), the recursive Newton–Euler algorithm for inverse
dynamics (RNEA) and the articulated-body algorithm for forward dynamics (ABA).  Units: SI
(rad, m; N m and N; kg m²).

Coordinates are the model's joint angles (or displacements) in joint order.  Joints must be
1-DOF (revolute or prismatic); a continuous joint (Pinocchio stores it as cos/sin, nq = 2) is
taken by its angle.  The base is fixed.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path as FilePath
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DynamicsError, SchemaError
from .base import System
from .pin_batch import MIN_BATCH, rnea_columns

__all__ = ["UrdfSystem"]

FloatArray = NDArray[np.float64]


def _pinocchio() -> Any:
    try:
        import pinocchio  # type: ignore[import-untyped]
    except ImportError:  # pragma: no cover - pin is a dependency
        raise SchemaError(
            "system.urdf", "needs Pinocchio (pip install pin)", None, show_value=False
        ) from None
    return pinocchio


class UrdfSystem(System):
    """A fixed-base robot from a URDF file.

    Parameters
    ----------
    urdf:
        Path of the URDF file (meshes are not needed).
    locked_joints:
        Joints to lock: a list of names (locked at the neutral configuration, 0 for revolute
        joints) or a mapping ``name: value`` (rad or m).
    gravity:
        Gravity vector in world coordinates (m/s²), default ``(0, 0, −9.81)``.
    field:
        Name of the input field, for error messages.
    """

    def __init__(
        self,
        urdf: str | FilePath,
        *,
        locked_joints: Sequence[str] | Mapping[str, float] = (),
        gravity: ArrayLike = (0.0, 0.0, -9.81),
        field: str = "system.urdf",
        name: str = "",
    ):
        pin = _pinocchio()
        path = FilePath(urdf)
        if not path.is_file():
            raise SchemaError(field, "no such URDF file", str(urdf))
        try:
            with _quiet_stderr() as noise:
                full = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as exc:
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else "parse error"
            # urdfdom's own message (which line), without its source location
            detail = " ".join(noise.read().split()).split(" at line ")[0]
            if detail:
                reason += f"; {detail}"
            raise SchemaError(field, f"is not a valid URDF file ({reason})", str(urdf)) from None
        self.urdf = path
        self.name = name or path.stem
        names = list(full.names)[1:]
        locked: dict[str, Any]
        if isinstance(locked_joints, Mapping):
            locked = {str(k): v for k, v in locked_joints.items()}
        elif isinstance(locked_joints, str) or not isinstance(locked_joints, Sequence):
            raise SchemaError(
                "system.locked_joints",
                "must be a list of joint names or name: value",
                locked_joints,
            )
        else:
            locked = {str(k): None for k in locked_joints}
        q_ref = pin.neutral(full)
        ids = []
        for jname, value in locked.items():
            if jname not in names:
                raise SchemaError(
                    "system.locked_joints",
                    f"unknown joint {jname!r} (the model's joints: {', '.join(names)})",
                    jname,
                )
            jid = full.getJointId(jname)
            ids.append(jid)
            if value is not None:
                joint = full.joints[jid]
                if joint.nq != 1:
                    raise SchemaError(
                        f"system.locked_joints.{jname}",
                        "can only be given a value for a 1-DOF joint",
                        value,
                    )
                try:
                    q_ref[joint.idx_q] = float(value)
                except (TypeError, ValueError):
                    raise SchemaError(
                        f"system.locked_joints.{jname}", "must be a number", value
                    ) from None
        try:
            model = pin.buildReducedModel(full, sorted(ids), q_ref) if ids else full
        except (RuntimeError, ValueError) as exc:
            raise SchemaError(
                "system.locked_joints",
                f"Pinocchio cannot lock these joints ({str(exc).strip()})",
                list(locked),
            ) from None
        try:
            g = np.asarray(gravity, dtype=float)
        except (TypeError, ValueError):
            raise SchemaError("system.gravity", "must be 3 numbers (m/s²)", gravity) from None
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise SchemaError("system.gravity", "must be 3 finite numbers (m/s²)", gravity)
        model.gravity.linear = g
        self.locked_joints = {
            k: float(q_ref[full.joints[full.getJointId(k)].idx_q]) for k in locked
        }
        coords: list[str] = []
        self._continuous: list[tuple[int, int]] = []  # (coordinate, idx_q) for cos/sin joints
        for jid in range(1, model.njoints):
            joint = model.joints[jid]
            jname = model.names[jid]
            if joint.nv != 1:
                raise SchemaError(
                    field,
                    f"joint {jname!r} has {joint.nv} degrees of freedom: only 1-DOF joints "
                    "(revolute, prismatic, continuous) on a fixed base are supported",
                    str(urdf),
                )
            if joint.nq == 2:
                self._continuous.append((joint.idx_v, joint.idx_q))
            coords.append(jname)
        if not coords:
            raise SchemaError(field, "the model has no movable joints", str(urdf))
        super().__init__(coords)
        self.model = model
        self.data = model.createData()
        self._pin = pin
        self._simple = model.nq == model.nv

    # -- configuration ----------------------------------------------------------------
    def pin_configuration(self, q: ArrayLike) -> FloatArray:
        """Pinocchio's configuration vector for joint coordinates ``q`` (``(n,)``)."""
        qq = np.asarray(q, dtype=float)
        if self._simple:
            return qq
        out: FloatArray = self._configurations(qq[None, :])[0]
        return out

    def _configurations(self, q: FloatArray) -> FloatArray:
        """:meth:`pin_configuration` of each row of ``q`` (``(N, n)`` → ``(N, nq)``): a
        continuous joint's angle as its cosine and sine."""
        if self._simple:
            return q
        out = np.empty((q.shape[0], self.model.nq))
        cont = dict(self._continuous)
        for jid in range(1, self.model.njoints):
            joint = self.model.joints[jid]
            iv = joint.idx_v
            if iv in cont:
                out[:, joint.idx_q] = np.cos(q[:, iv])
                out[:, joint.idx_q + 1] = np.sin(q[:, iv])
            else:
                out[:, joint.idx_q] = q[:, iv]
        return out

    @property
    def effort_limits(self) -> FloatArray:
        """The URDF's joint effort limits (N m or N); 0 where the file gives none."""
        return np.asarray(self.model.effortLimit, dtype=float).copy()

    @property
    def velocity_limits(self) -> FloatArray:
        """The URDF's joint velocity limits (rad/s or m/s); 0 where the file gives none."""
        return np.asarray(self.model.velocityLimit, dtype=float).copy()

    @property
    def position_limits(self) -> tuple[FloatArray, FloatArray] | None:
        lo = np.full(self.n, -np.inf)
        hi = np.full(self.n, np.inf)
        cont = dict(self._continuous)
        for jid in range(1, self.model.njoints):
            joint = self.model.joints[jid]
            if joint.idx_v in cont:
                continue
            a = float(self.model.lowerPositionLimit[joint.idx_q])
            b = float(self.model.upperPositionLimit[joint.idx_q])
            if a < b:  # a URDF without <limit> gives 0, 0 or ±max-double
                lo[joint.idx_v], hi[joint.idx_v] = a, b
        return lo, hi

    # -- dynamics ---------------------------------------------------------------------
    def _each(self, fn: Any, *arrays: ArrayLike) -> FloatArray:
        """``fn`` of each point's rows of ``arrays`` (``(..., n)`` each), stacked: the results
        are copied straight into one array (Pinocchio returns views of its ``data``)."""
        arrs = [np.asarray(a, dtype=float) for a in arrays]
        lead = arrs[0].shape[:-1]
        flat = [a.reshape(-1, self.n) for a in arrs]
        count = flat[0].shape[0]
        if count == 0:  # (as numpy.asarray of no rows)
            return np.zeros(lead, dtype=float)
        points = iter(zip(*flat, strict=True))
        first = np.array(fn(*next(points)), dtype=float)
        out = np.empty((count, *first.shape))
        out[0] = first
        for k, args in enumerate(points, start=1):
            out[k] = fn(*args)
        return out.reshape(*lead, *out.shape[1:])

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        pin, model, data = self._pin, self.model, self.data

        qq = np.asarray(q, dtype=float)
        if qq.size == 0:  # (no configurations: no matrices)
            return np.zeros((*qq.shape[:-1], self.n, self.n))
        # crba fills the upper triangle; the lower one is copied from it, for all points at once
        m = self._each(lambda x: pin.crba(model, data, self.pin_configuration(x)), qq)
        lower = np.tril_indices(self.n, -1)
        m[..., lower[0], lower[1]] = m[..., lower[1], lower[0]]
        return m

    def gravity(self, q: ArrayLike) -> FloatArray:
        pin, model, data = self._pin, self.model, self.data
        return self._each(
            lambda x: np.array(
                pin.computeGeneralizedGravity(model, data, self.pin_configuration(x))
            ),
            q,
        )

    def velocity_term(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        pin, model, data = self._pin, self.model, self.data
        zero = np.zeros(self.n)

        def one(x: FloatArray, w: FloatArray) -> FloatArray:
            qp = self.pin_configuration(x)
            tau = np.array(pin.rnea(model, data, qp, w, zero), dtype=float)
            return np.asarray(tau - pin.computeGeneralizedGravity(model, data, qp), dtype=float)

        return self._each(one, q, v)

    def _rnea_rows(
        self, q: FloatArray, *motions: tuple[FloatArray, FloatArray]
    ) -> list[FloatArray] | None:
        """RNEA of each row of ``q`` (``(N, n)``) with each ``(q̇, q̈)`` of ``motions`` (rows
        of ``(N, n)`` arrays), batched (:func:`toptrack.system.pin_batch.rnea_columns`);
        ``None``: not available, too few rows, or not ``n`` columns — loop over them
        instead (the loop also reports a wrong shape)."""
        count = q.shape[0]
        arrays = [q, *(x for motion in motions for x in motion)]
        if count < MIN_BATCH or any(x.shape != (count, self.n) for x in arrays):
            return None
        outs = [np.empty((count, self.n)) for _ in motions]
        qp = self._configurations(q)
        jobs = [(v.T, a.T, out.T) for (v, a), out in zip(motions, outs, strict=True)]
        return outs if rnea_columns(self._pin, self.model, qp.T, jobs) else None

    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> FloatArray:
        """``τ = RNEA(q, q̇, q̈)``."""
        pin, model, data = self._pin, self.model, self.data
        arrays = [np.asarray(x, dtype=float) for x in (q, v, a)]
        shape = arrays[0].shape
        if len(shape) > 1 and shape[-1] == self.n and shape == arrays[1].shape == arrays[2].shape:
            flat = [x.reshape(-1, self.n) for x in arrays]
            batch = self._rnea_rows(flat[0], (flat[1], flat[2]))
            if batch is not None:
                return batch[0].reshape(shape)
        rnea = pin.rnea
        if self._simple:
            return self._each(lambda x, w, y: rnea(model, data, x, w, y), q, v, a)
        conf = self.pin_configuration
        return self._each(lambda x, w, y: rnea(model, data, conf(x), w, y), q, v, a)

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, force: ArrayLike) -> FloatArray:
        """``q̈ = ABA(q, q̇, τ)`` (Featherstone's articulated-body algorithm)."""
        pin, model, data = self._pin, self.model, self.data
        aba = pin.aba
        if self._simple and np.ndim(q) == 1:  # one state (the simulation's right-hand side)
            f64 = np.float64
            return np.array(
                aba(model, data, np.asarray(q, f64), np.asarray(v, f64), np.asarray(force, f64)),
                dtype=float,
            )
        if self._simple:
            return self._each(lambda x, w, t: aba(model, data, x, w, t), q, v, force)
        conf = self.pin_configuration
        return self._each(lambda x, w, t: aba(model, data, conf(x), w, t), q, v, force)

    def path_coefficients(
        self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``a = M q′ = RNEA(q, 0, q′) − g``, ``b = RNEA(q, q′, q″) − g``, ``c = g``."""
        pin, model, data = self._pin, self.model, self.data
        zero = np.zeros(self.n)
        qq, d1s, d2s = (np.asarray(x, dtype=float) for x in (q, dq, ddq))
        lead = qq.shape[:-1]
        flat = [x.reshape(-1, self.n) for x in (qq, d1s, d2s)]
        rest = np.zeros_like(flat[1])
        batch = self._rnea_rows(flat[0], (rest, rest), (rest, flat[1]), (flat[1], flat[2]))
        if batch is not None:  # (RNEA(q, 0, 0) is g, bitwise: tests/test_urdf.py)
            g, a, b = batch
            a -= g
            b -= g
            return a.reshape(*lead, self.n), b.reshape(*lead, self.n), g.reshape(*lead, self.n)
        out = np.empty((3, flat[0].shape[0], self.n))  # a, b, c = g, written in place
        conf = self.pin_configuration
        for k, (x, d1, d2) in enumerate(zip(*flat, strict=True)):
            qp = conf(x)
            g = out[2, k]
            g[:] = pin.computeGeneralizedGravity(model, data, qp)
            out[0, k] = pin.rnea(model, data, qp, zero, d1)
            out[0, k] -= g
            out[1, k] = pin.rnea(model, data, qp, d1, d2)
            out[1, k] -= g
        return (
            out[0].reshape(*lead, self.n),
            out[1].reshape(*lead, self.n),
            out[2].reshape(*lead, self.n),
        )

    _metric_field = "system.urdf"

    def metric_spectrum(self, q: ArrayLike, m: ArrayLike, field: str | None = None) -> FloatArray:
        try:
            return super().metric_spectrum(q, m, field)
        except DynamicsError as exc:  # (the offending value: the model's file)
            raise DynamicsError(exc.field, exc.reason, str(self.urdf)) from None

    @classmethod
    def from_robot(
        cls,
        name: str,
        *,
        locked_joints: Sequence[str] | Mapping[str, float] | None = None,
        gravity: ArrayLike = (0.0, 0.0, -9.81),
    ) -> UrdfSystem:
        """A robot shipped by example-robot-data, by name.

        See :data:`toptrack.system.robots.ROBOTS`; ``locked_joints`` defaults to the table's
        (e.g. the Panda's two finger joints)."""
        from .robots import robot_urdf

        path, entry = robot_urdf(name)
        locked = entry.locked if locked_joints is None else locked_joints
        system = cls(path, locked_joints=locked, gravity=gravity, field="system.robot", name=name)
        system.tool_frame = entry.tool_frame
        return system

    tool_frame: str = ""
    """The default tool frame (shipped robots), for Cartesian paths."""


class _Captured:
    def __init__(self) -> None:
        self.text = ""

    def read(self) -> str:
        return self.text


@contextlib.contextmanager
def _quiet_stderr() -> Iterator[_Captured]:
    """Capture what C++ libraries (urdfdom) write to file descriptor 2 while loading, so a bad
    file gives one clear error line instead of a parser's dump on the terminal."""
    captured = _Captured()
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):  # no real stderr (captured by a harness)
        yield captured
        return
    sys.stderr.flush()
    saved = os.dup(fd)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), fd)
        try:
            yield captured
        finally:
            os.dup2(saved, fd)
            os.close(saved)
            tmp.seek(0)
            captured.text = tmp.read().decode("utf-8", "replace")
