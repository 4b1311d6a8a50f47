"""Cartesian tool paths of a robot frame as implicit path equations (needs Pinocchio).

A frame of a fixed-base robot (a :class:`pinocchio.Model` whose n joints all have one degree of
freedom) moves its origin ``p(q)`` along a straight **line** or a circular **arc**, keeping its
world orientation ``R(q)`` **fixed** at the start orientation ``R₀ = R(q₀)`` or leaving it
**free**.  Together with optional extra equations over the joint coordinates these are the
n−1 equations ``f(q) = 0`` and the progress variable σ(q) of
:class:`~toptrack.path.implicit.ImplicitPath`, which traces the path; inverse kinematics is
solved only at the end.

Rows of ``G(q) = [f(q); σ(q)]`` (``p₀ = p(q₀)``, all vectors in world coordinates):

* line through ``p₀`` with unit direction ``d``: ``Eᵀ(p − p₀) = 0`` (2 rows; ``E`` an
  orthonormal basis of the plane ⟂ ``d``), progress ``σ = dᵀ(p − p₀)`` (metres along the
  line, 0 at the start, ``length`` at the end);
* arc about the unit axis ``k`` through ``c``, of radius ``r = |P(p₀ − c)|`` (``P = I − kkᵀ``):
  ``kᵀ(p − p₀) = 0`` and ``|P(p − c)| − r = 0``, progress ``σ`` = the angle (rad, right-handed
  about ``k``) from the start point, continuous on the whole arc for ``0 < |angle| < 2π``
  (the atan2 branch cut is put on the part of the circle the motion does not visit);
* orientation fixed: ``log₃(R₀ᵀ R(q)) = 0`` (3 rows);
* extra equations ``h(q) = 0`` given as sympy strings over the coordinate names.

Derivatives.  With ``ṗ = J_p v`` (linear part of the ``LOCAL_WORLD_ALIGNED`` frame Jacobian)
and ``p̈₀ = ∂²p/∂q∂q·v·v`` (the frame's classical acceleration for ``q̈ = 0``), a row
``g(p(q))`` has ``∂g/∂q = ∇g J_p`` and ``∂²g/∂q∂q·v·v = ∇g·p̈₀ + ṗᵀ ∇²g ṗ`` — exact for any
``q`` and ``v``.

For the orientation rows write ``R₀ᵀR(q) = exp([x])``, so ``x = log₃(R₀ᵀR)`` and, with the body
(LOCAL) angular velocity ``ω = J_ω v`` (``Rᵀ Ṙ = [ω]×``), ``ẋ = Jlog₃(exp[x]) ω``.  The
Jacobian rows used here are ``Jlog₃(R₀ᵀR) J_ω``: exact everywhere, and equal to the LOCAL
angular frame Jacobian ``J_ω`` on the path, where ``x = 0`` and ``Jlog₃ = I``.  Differentiating
once more, ``ẍ = (d/dt Jlog₃) ω + Jlog₃ ω̇``; near ``x = 0``, ``Jlog₃(exp[x]) = I + ½[x]× +
O(|x|²)``, so at ``x = 0``: ``ẍ = ½ ω × ω + ω̇ = ω̇`` for *every* ``v``.  ``ω̇ = J̇_ω v`` (for
``q̈ = 0``) is the angular part of the frame's LOCAL acceleration (spatial and classical
angular accelerations coincide).  The second-derivative rows returned are this ``ω̇``: exact
wherever ``R = R₀``, i.e. at every configuration on the path — which is the only place
:class:`~toptrack.path.implicit.ImplicitPath` uses them (``q″`` at projected path points).
"""

from __future__ import annotations

import functools
import importlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from ..errors import KinematicsError, PathError
from .base import FloatArray
from .implicit import EndPoint, ImplicitEquations, ImplicitPath

__all__ = ["Arc", "FrameEquations", "Line", "cartesian_path"]

_EPS = float(np.finfo(float).eps)


@functools.cache
def _pinocchio() -> Any:
    """The pinocchio module (imported once: the kinematics call this for every point)."""
    try:
        return importlib.import_module("pinocchio")
    except ImportError:  # pragma: no cover - depends on the installation
        raise PathError(
            "path.model",
            "Cartesian paths need Pinocchio (pip install pin)",
            None,
            show_value=False,
        ) from None


@dataclass(frozen=True)
class Line:
    """A straight line from the frame's start position ``p₀``.

    Give either ``direction`` (any non-zero 3-vector, normalised here) and ``length`` (m, > 0),
    or the end point ``to`` (world coordinates).
    """

    direction: Sequence[float] | None = None
    length: float | None = None
    to: Sequence[float] | None = None


@dataclass(frozen=True)
class Arc:
    """A circular arc from the frame's start position ``p₀`` about ``axis`` through ``center``.

    ``angle`` (rad) is the signed rotation about ``axis`` (normalised here; right-handed),
    ``0 < |angle| < 2π``.  The radius is the distance of ``p₀`` from the axis.  Arcs that
    almost close work too (UR5, r = 8 cm, 6.28 rad: traced in 0.4 s).
    """

    center: Sequence[float]
    axis: Sequence[float]
    angle: float


_Shape = TypeVar("_Shape", Line, Arc)


def _coerce_shape(value: Any, cls: type[_Shape], field: str) -> _Shape:
    if isinstance(value, cls):
        return value
    if isinstance(value, Mapping):
        names = {f.name for f in fields(cls)}
        unknown = sorted(str(k) for k in value if k not in names)
        if unknown:
            raise PathError(
                field,
                f"unknown key(s) {', '.join(unknown)} (allowed: {', '.join(sorted(names))})",
                dict(value),
            )
        try:
            return cls(**{str(k): v for k, v in value.items()})
        except TypeError:
            missing = sorted(n for n in names if n not in value)
            raise PathError(field, f"missing key(s) {', '.join(missing)}", dict(value)) from None
    raise PathError(field, f"must be a {cls.__name__} or a mapping", value)


def _vector(value: Any, field: str, size: int = 3) -> FloatArray:
    if isinstance(value, str):
        raise PathError(field, f"must be a list of {size} numbers", value)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise PathError(field, f"must be a list of {size} numbers", value) from None
    if arr.shape != (size,):
        raise PathError(field, f"must be a list of {size} numbers", value)
    if not np.all(np.isfinite(arr)):
        raise PathError(field, "must be finite", value)
    return arr


def _unit(value: Any, field: str) -> FloatArray:
    arr = _vector(value, field)
    scale = float(np.max(np.abs(arr)))
    if scale == 0.0:
        raise PathError(field, "must be a non-zero vector", value)
    arr = arr / scale  # (no underflow in the norm)
    return np.asarray(arr / np.linalg.norm(arr), dtype=float)


def _number(value: Any, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise PathError(field, "must be a number", value)
    number = float(value)
    if not math.isfinite(number):
        raise PathError(field, "must be finite", value)
    return number


def _plane_basis(d: FloatArray) -> FloatArray:
    """Rows: an orthonormal basis of the plane ⟂ the unit vector ``d`` (shape ``(2, 3)``)."""
    helper = np.zeros(3)
    helper[int(np.argmin(np.abs(d)))] = 1.0
    e1 = np.cross(d, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    return np.array([e1, e2 / np.linalg.norm(e2)])


def _fmt(x: ArrayLike) -> str:
    return "[" + ", ".join(f"{float(v):.6g}" for v in np.ravel(np.asarray(x))) + "]"


class FrameEquations(ImplicitEquations):
    """The path of a robot frame along a line or an arc, as implicit path equations.

    Parameters
    ----------
    model:
        A fixed-base :class:`pinocchio.Model` whose joints all have one degree of freedom
        (revolute or prismatic: ``nq == nv == n``).
    coordinates:
        One name per joint coordinate, in the model's configuration order (``None``: the joint
        names ``model.names[1:]``).  Extra equations use these names.
    frame:
        Name of the model frame that follows the path (e.g. ``"tool0"``).
    q_start:
        The start configuration (all n coordinates, including locked ones); fixes ``p₀`` and
        ``R₀``.
    line, arc:
        Exactly one: a :class:`Line` or an :class:`Arc` (or a mapping with their fields).
    orientation:
        ``"fixed"`` (keep ``R₀``: 3 equations) or ``"free"`` (none).
    equations:
        Extra equations ``h(q) = 0`` (sympy syntax over the coordinate names and
        ``parameters``).
    parameters:
        Numeric values of names used in ``equations``.
    locked_joints:
        Coordinate names held at their ``q_start`` value (the model is reduced with
        ``pinocchio.buildReducedModel``; :attr:`coordinates` are the remaining ones).

    The equations (2 for the line or arc, 3 for a fixed orientation, plus the extra ones) must
    number exactly n−1 for the n coordinates that remain.
    """

    def __init__(
        self,
        model: Any,
        coordinates: Sequence[str] | None,
        frame: str,
        q_start: ArrayLike,
        *,
        line: Line | Mapping[str, Any] | None = None,
        arc: Arc | Mapping[str, Any] | None = None,
        orientation: str = "fixed",
        equations: Sequence[Any] = (),
        parameters: Mapping[str, float] | None = None,
        locked_joints: Sequence[str] = (),
    ):
        from ..expressions import check_name

        pin = _pinocchio()
        if not isinstance(model, pin.Model):
            raise PathError("path.model", "must be a pinocchio.Model", type(model).__name__)
        self._check_joints(model)
        full = (
            tuple(str(name) for name in list(model.names)[1:])
            if coordinates is None
            else self._names(coordinates, model.nq, check_name)
        )
        q_full = self._configuration(q_start, model.nq)
        # -- locked joints ------------------------------------------------------------------
        if isinstance(locked_joints, str) or not isinstance(locked_joints, Sequence):
            raise PathError(
                "path.locked_joints", "must be a list of coordinate names", locked_joints
            )
        locked: list[int] = []
        for i, name in enumerate(locked_joints):
            if name not in full:
                raise PathError(
                    f"path.locked_joints[{i}]",
                    f"is not a coordinate (coordinates: {', '.join(full)})",
                    name,
                )
            if full.index(name) in locked:
                raise PathError(f"path.locked_joints[{i}]", "is listed twice", name)
            locked.append(full.index(name))
        if len(locked) >= len(full):
            raise PathError("path.locked_joints", "would lock every joint", list(locked_joints))
        if locked:
            # coordinate index → joint id (1-DOF joints: the joint whose idx_q is the index)
            joint_of = {int(model.joints[j].idx_q): j for j in range(1, model.njoints)}
            ids = sorted(joint_of[i] for i in locked)
            model = pin.buildReducedModel(model, ids, q_full)
        kept = [i for i in range(len(full)) if i not in locked]
        self.model = model
        self.data = model.createData()
        self.coordinates = tuple(full[i] for i in kept)
        self.locked_joints = tuple(full[i] for i in sorted(locked))
        self.q_start: FloatArray = np.asarray(q_full[kept], dtype=float)
        n = self.n
        # -- frame ----------------------------------------------------------------------------
        if not isinstance(frame, str) or not model.existFrame(frame):
            names = [f.name for f in model.frames if str(f.type) in {"BODY", "OP_FRAME"}]
            hint = ", ".join(reversed(names[-6:]))
            raise PathError(
                "path.frame",
                f"is not a frame of the model (available frames include: {hint}, ...)",
                frame,
            )
        self.frame = frame
        self.frame_id = int(model.getFrameId(frame))
        pin.framesForwardKinematics(model, self.data, self.q_start)
        placement = self.data.oMf[self.frame_id]
        self.p0: FloatArray = np.array(placement.translation, dtype=float)
        self.R0: FloatArray = np.array(placement.rotation, dtype=float)
        # -- geometry -------------------------------------------------------------------------
        if (line is None) == (arc is None):
            raise PathError(
                "path.line", "give exactly one of line and arc", {"line": line, "arc": arc}
            )
        if line is not None:
            self._setup_line(_coerce_shape(line, Line, "path.line"))
        else:
            self._setup_arc(_coerce_shape(arc, Arc, "path.arc"))
        # -- orientation ----------------------------------------------------------------------
        if orientation not in ("fixed", "free"):
            raise PathError("path.orientation", "must be 'fixed' or 'free'", orientation)
        self.orientation = orientation
        n_rot = 3 if orientation == "fixed" else 0
        # -- extra equations ------------------------------------------------------------------
        if isinstance(equations, str) or not isinstance(equations, Sequence):
            raise PathError("path.equations", "must be a list of expressions", equations)
        self._setup_extra(list(equations), parameters)
        n_extra = len(equations)
        # -- count ----------------------------------------------------------------------------
        count = 2 + n_rot + n_extra
        need = n - 1
        if count != need:
            self._count_error(count, need, n_rot, n_extra, equations)
        rot_names = ("rot_x", "rot_y", "rot_z") if n_rot else ()
        geo_names = ("line_e1", "line_e2") if self.kind == "line" else ("arc_axial", "arc_radial")
        self.constraint_names = (
            *geo_names,
            *rot_names,
            *(str(e).strip() for e in equations),
        )
        self.progress_name = "line_distance" if self.kind == "line" else "arc_angle"

    # -- construction helpers --------------------------------------------------------------
    @staticmethod
    def _check_joints(model: Any) -> None:
        if model.njoints < 2:
            raise PathError("path.model", "has no joints", model.name)
        for j in range(1, model.njoints):
            joint = model.joints[j]
            if joint.nq != 1 or joint.nv != 1:
                raise PathError(
                    "path.model",
                    f"joint {model.names[j]!r} ({joint.shortname()}) has nq = {joint.nq}, "
                    f"nv = {joint.nv}: only fixed-base models whose joints all have one degree "
                    "of freedom (revolute, prismatic) are supported",
                    model.names[j],
                )
        if model.nq != model.nv or model.nq != model.njoints - 1:  # pragma: no cover
            raise PathError("path.model", "must have nq == nv == number of joints", model.name)

    @staticmethod
    def _names(coordinates: Sequence[str], n: int, check_name: Any) -> tuple[str, ...]:
        if isinstance(coordinates, str) or not isinstance(coordinates, Sequence):
            raise PathError("path.coordinates", "must be a list of names", coordinates)
        if len(coordinates) != n:
            raise PathError(
                "path.coordinates",
                f"must have one name per joint coordinate ({n}), got {len(coordinates)}",
                list(coordinates),
            )
        names = tuple(check_name(c, f"path.coordinates[{i}]") for i, c in enumerate(coordinates))
        if len(set(names)) != len(names):
            raise PathError("path.coordinates", "has duplicate names", list(coordinates))
        return names

    @staticmethod
    def _configuration(q: ArrayLike, n: int) -> FloatArray:
        try:
            arr = np.asarray(q, dtype=float)
        except (TypeError, ValueError):
            raise PathError("path.start.q", "must be a list of numbers", q) from None
        if arr.shape != (n,):
            raise PathError("path.start.q", f"must have {n} values (one per coordinate)", q)
        if not np.all(np.isfinite(arr)):
            raise PathError("path.start.q", "must be finite", q)
        return arr

    def _setup_line(self, line: Line) -> None:
        self.kind = "line"
        if line.to is not None:
            if line.direction is not None or line.length is not None:
                raise PathError(
                    "path.line", "give either to, or direction and length (not both)", line
                )
            to = _vector(line.to, "path.line.to")
            delta = to - self.p0
            length = float(np.linalg.norm(delta))
            if not length > 1e-12 * max(1.0, float(np.max(np.abs(self.p0)))):
                raise PathError(
                    "path.line.to",
                    f"coincides with the frame's start position p0 = {_fmt(self.p0)}",
                    line.to,
                )
            direction = delta / length
        else:
            if line.direction is None:
                raise PathError("path.line.direction", "is required (or give to)", None)
            if line.length is None:
                raise PathError("path.line.length", "is required with direction", None)
            direction = _unit(line.direction, "path.line.direction")
            length = _number(line.length, "path.line.length")
            if not length > 0:
                raise PathError("path.line.length", "must be > 0", line.length)
        self.line_direction: FloatArray = direction
        self.length = length
        self.end_progress = length
        self._basis = _plane_basis(direction)
        self._line_gradients = np.vstack([self._basis, direction])  # (constant on a line)

    def _setup_arc(self, arc: Arc) -> None:
        self.kind = "arc"
        center = _vector(arc.center, "path.arc.center")
        axis = _unit(arc.axis, "path.arc.axis")
        angle = _number(arc.angle, "path.arc.angle")
        if not 0 < abs(angle) < 2 * math.pi:
            raise PathError("path.arc.angle", "must satisfy 0 < |angle| < 2π (rad)", arc.angle)
        rel = self.p0 - center
        radial = rel - axis * float(axis @ rel)
        radius = float(np.linalg.norm(radial))
        if not radius > 1e-9 * max(1.0, float(np.linalg.norm(rel))):
            raise PathError(
                "path.arc.center",
                f"the frame's start position p0 = {_fmt(self.p0)} lies on the arc's axis "
                "(radius 0)",
                arc.center,
            )
        self.center: FloatArray = center
        self.axis: FloatArray = axis
        self.angle = angle
        self.radius = radius
        self.end_progress = angle
        self._height = float(axis @ rel)
        e1 = radial / radius
        e2 = np.cross(axis, e1)
        # in-plane basis turned by half the motion: atan2 in it is continuous on the visited arc
        half = 0.5 * angle
        self._half = half
        self.progress_period = 2 * math.pi  # σ is an angle on the branch (half − π, half + π]
        self._e1 = math.cos(half) * e1 + math.sin(half) * e2
        self._e2 = -math.sin(half) * e1 + math.cos(half) * e2

    def _setup_extra(self, equations: list[Any], parameters: Mapping[str, float] | None) -> None:
        self._extra: tuple[Any, Any, Any] | None = None
        if not equations:
            return
        import sympy as sp

        from ..expressions import check_name, compile_function, parse_expression

        params = dict(parameters or {})
        q = [sp.Symbol(c, real=True) for c in self.coordinates]
        namespace = dict(zip(self.coordinates, q, strict=True))
        for k in params:
            check_name(k, f"path.parameters.{k}")
            if k in namespace:
                raise PathError(f"path.parameters.{k}", "clashes with a coordinate name", k)
            namespace[k] = sp.Symbol(k, real=True)
        subs = {
            namespace[k]: sp.Float(_number(v, f"path.parameters.{k}"), 17)
            for k, v in params.items()
        }
        rows = [
            parse_expression(e, f"path.equations[{i}]", namespace).xreplace(subs)
            for i, e in enumerate(equations)
        ]
        for i, row in enumerate(rows):
            if not row.free_symbols & set(q):
                raise PathError(
                    f"path.equations[{i}]", "does not depend on the coordinates", equations[i]
                )
        n, m = self.n, len(rows)
        v = [sp.Symbol(f"v{i}", real=True) for i in range(n)]
        jac = [sp.diff(r, x) for r in rows for x in q]
        second = [
            sp.expand(sum(sp.diff(r, q[i], q[k]) * v[i] * v[k] for i in range(n) for k in range(n)))
            for r in rows
        ]
        self._extra = (
            compile_function("frame_extra_values", [q], rows, (m,)),
            compile_function("frame_extra_jacobian", [q], jac, (m, n)),
            compile_function("frame_extra_second", [q, v], second, (m,)),
        )

    def _count_error(
        self, count: int, need: int, n_rot: int, n_extra: int, equations: Sequence[Any]
    ) -> None:
        parts = [f"2 for the {self.kind}"]
        if n_rot:
            parts.append("3 for the fixed orientation")
        if n_extra:
            parts.append(f"{n_extra} extra")
        have = f"{count} equation(s) ({', '.join(parts)})"
        n = self.n
        if count < need:
            missing = need - count
            example = f"{self.coordinates[-1]} - {float(self.q_start[-1]):.6g}"
            raise PathError(
                "path.equations",
                f"the path has {have} but {n} joint coordinates need exactly n−1 = {need}: "
                f"{missing} equation(s) missing — add {missing} under equations: (e.g. "
                f"{example!r} holds a joint at its start value) or lock {missing} joint(s) "
                "with locked_joints",
                list(equations),
            )
        extra = count - need
        fixes = []
        if n_extra:
            fixes.append(f"remove {min(extra, n_extra)} of the extra equations (equations:)")
        if n_rot:
            then = f", then add {3 - extra} under equations:" if extra < 3 else ""
            fixes.append(f"use orientation: free (drops the 3 orientation equations{then})")
        hint = (
            " or ".join(fixes)
            if fixes
            else f"a Cartesian {self.kind} needs a robot with at least 3 joint coordinates"
        )
        raise PathError(
            "path.equations" if n_extra else "path.orientation",
            f"the path has {have} but {n} joint coordinates need exactly n−1 = {need}: "
            f"{extra} too many — {hint}",
            list(equations) if n_extra else self.orientation,
        )

    # -- kinematics -------------------------------------------------------------------------
    def _flat(self, q: ArrayLike) -> tuple[FloatArray, tuple[int, ...]]:
        arr = np.ascontiguousarray(q, dtype=float)
        if arr.shape[-1:] != (self.n,):
            raise ValueError(f"configurations must have {self.n} values in the last axis")
        return arr.reshape(-1, self.n), arr.shape[:-1]

    def _placement(self, qi: FloatArray) -> tuple[FloatArray, FloatArray]:
        pin = _pinocchio()
        pin.framesForwardKinematics(self.model, self.data, qi)
        placement = self.data.oMf[self.frame_id]
        return np.asarray(placement.translation), np.asarray(placement.rotation)

    def _geometry_values(self, p: FloatArray) -> FloatArray:
        if self.kind == "line":
            rel = p - self.p0
            return np.array([*(self._basis @ rel), float(self.line_direction @ rel)])
        rel = p - self.center
        x, y = float(self._e1 @ rel), float(self._e2 @ rel)
        return np.array(
            [
                float(self.axis @ rel) - self._height,
                math.hypot(x, y) - self.radius,
                self._half + math.atan2(y, x),
            ]
        )

    def _geometry_gradients(self, p: FloatArray) -> FloatArray:
        """``∇g`` w.r.t. ``p`` of the geometric rows and σ: shape ``(3, 3)``."""
        if self.kind == "line":
            return self._line_gradients
        rel = p - self.center
        x, y = float(self._e1 @ rel), float(self._e2 @ rel)
        rho2 = x * x + y * y
        rho = math.sqrt(rho2)
        return np.vstack(
            [
                self.axis,
                (x * self._e1 + y * self._e2) / rho,
                (x * self._e2 - y * self._e1) / rho2,
            ]
        )

    def _geometry_curvature(self, p: FloatArray, dp: FloatArray) -> FloatArray:
        """``ṗᵀ ∇²g ṗ`` of the geometric rows and σ: shape ``(3,)``."""
        if self.kind == "line":
            return np.zeros(3)
        rel = p - self.center
        x, y = float(self._e1 @ rel), float(self._e2 @ rel)
        dx, dy = float(self._e1 @ dp), float(self._e2 @ dp)
        rho2 = x * x + y * y
        rho = math.sqrt(rho2)
        radial = (dx * dx + dy * dy) / rho - (x * dx + y * dy) ** 2 / (rho * rho2)
        angular = (2 * x * y * (dx * dx - dy * dy) + 2 * (y * y - x * x) * dx * dy) / (rho2 * rho2)
        return np.array([0.0, radial, angular])

    def _layout(self) -> tuple[slice, slice, int]:
        """Where a row of ``values`` (and of ``jacobian`` and ``second``) takes the
        orientation rows, the extra equations and ``σ``: the two geometric rows come first,
        ``σ`` last."""
        k = 2 + (3 if self.orientation == "fixed" else 0)
        extra = 0 if self._extra is None else self.n - 1 - k
        return slice(2, k), slice(k, k + extra), k + extra

    def values(self, q: ArrayLike) -> FloatArray:
        pin = _pinocchio()
        flat, lead = self._flat(q)
        extra = self._extra[0](flat) if self._extra is not None else None
        out = np.empty((len(flat), self.n))
        rot_rows, extra_rows, last = self._layout()
        fixed, line = self.orientation == "fixed", self.kind == "line"
        model, data, frame, oMf = self.model, self.data, self.frame_id, self.data.oMf
        kinematics, log3 = pin.framesForwardKinematics, pin.log3
        r0t, p0, basis, direction = self.R0.T, getattr(self, "p0", None), None, None
        if line:
            basis, direction = self._basis, self.line_direction
        # (each point: the arithmetic of _geometry_values, written into its row in place)
        for i, qi in enumerate(flat):
            kinematics(model, data, qi)
            placement = oMf[frame]
            p = placement.translation
            row = out[i]
            if line:
                rel = p - p0
                row[:2] = basis @ rel
                row[last] = float(direction @ rel)
            else:
                geo = self._geometry_values(p)
                row[:2] = geo[:2]
                row[last] = geo[2]
            if fixed:
                row[rot_rows] = log3(r0t @ placement.rotation)
            if extra is not None:
                row[extra_rows] = extra[i]
        return out.reshape(*lead, self.n)

    def jacobian(self, q: ArrayLike) -> FloatArray:
        pin = _pinocchio()
        flat, lead = self._flat(q)
        extra = self._extra[1](flat) if self._extra is not None else None
        out = np.empty((len(flat), self.n, self.n))
        rot_rows, extra_rows, last = self._layout()
        fixed, line = self.orientation == "fixed", self.kind == "line"
        model, data, frame, oMf = self.model, self.data, self.frame_id, self.data.oMf
        joints, frames = pin.computeJointJacobians, pin.updateFramePlacements
        frame_jacobian, jlog3 = pin.getFrameJacobian, pin.Jlog3
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        r0t = self.R0.T
        for i, qi in enumerate(flat):
            joints(model, data, qi)
            frames(model, data)
            placement = oMf[frame]
            p, rot = placement.translation, placement.rotation
            jac = frame_jacobian(model, data, frame, world)
            geo = (self._line_gradients if line else self._geometry_gradients(p)) @ jac[:3]
            row = out[i]
            row[:2] = geo[:2]
            row[last] = geo[2]
            if fixed:
                # body angular Jacobian Rᵀ J_ω(world), mapped by Jlog3 (= I on the path)
                row[rot_rows] = jlog3(r0t @ rot) @ (rot.T @ jac[3:])
            if extra is not None:
                row[extra_rows] = extra[i]
        return out.reshape(*lead, self.n, self.n)

    def second(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        pin = _pinocchio()
        flat, lead = self._flat(q)
        vv = np.broadcast_to(np.asarray(v, dtype=float), (*lead, self.n)).reshape(-1, self.n)
        extra = self._extra[2](flat, vv) if self._extra is not None else None
        out = np.empty((len(flat), self.n))
        rot_rows, extra_rows, last = self._layout()
        fixed, line = self.orientation == "fixed", self.kind == "line"
        model, data, frame, oMf = self.model, self.data, self.frame_id, self.data.oMf
        kinematics, frames = pin.forwardKinematics, pin.updateFramePlacements
        velocity, classical = pin.getFrameVelocity, pin.getFrameClassicalAcceleration
        acceleration = pin.getFrameAcceleration
        world, local = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED, pin.ReferenceFrame.LOCAL
        zero = np.zeros(self.n)
        for i, (qi, vi) in enumerate(zip(flat, vv, strict=True)):
            kinematics(model, data, qi, vi, zero)
            frames(model, data)
            ddp = classical(model, data, frame, world).linear
            if line:  # (∇g constant, no curvature term: _geometry_curvature is 0)
                geo = self._line_gradients @ ddp + np.zeros(3)
            else:
                p = oMf[frame].translation
                dp = velocity(model, data, frame, world).linear
                geo = self._geometry_gradients(p) @ ddp + self._geometry_curvature(p, dp)
            row = out[i]
            row[:2] = geo[:2]
            row[last] = geo[2]
            if fixed:
                row[rot_rows] = acceleration(model, data, frame, local).angular
            if extra is not None:
                row[extra_rows] = extra[i]
        return out.reshape(*lead, self.n)

    # -- reporting --------------------------------------------------------------------------
    def positions(self, q: ArrayLike) -> FloatArray:
        """World position of the frame's origin: shape ``(..., 3)``."""
        flat, lead = self._flat(q)
        out = np.array([self._placement(qi)[0] for qi in flat]).reshape(len(flat), 3)
        return out.reshape(*lead, 3)

    def deviation(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Cartesian deviation from the prescribed path at configurations ``q``.

        Returns ``(position error in m, orientation error in rad)``, each of shape ``q``'s
        leading axes: the distance of the frame's origin from the (infinite) line or from the
        circle, and the rotation angle ``|log₃(R₀ᵀR)|`` away from the start orientation
        (0 when the orientation is free).
        """
        pin = _pinocchio()
        flat, lead = self._flat(q)
        pos = np.empty(len(flat))
        rot = np.zeros(len(flat))
        fixed, line = self.orientation == "fixed", self.kind == "line"
        model, data, frame, oMf = self.model, self.data, self.frame_id, self.data.oMf
        kinematics, log3 = pin.framesForwardKinematics, pin.log3
        r0t = self.R0.T
        for i, qi in enumerate(flat):
            kinematics(model, data, qi)
            placement = oMf[frame]
            p = placement.translation
            # (Euclidean norms as numpy.linalg.norm computes them: sqrt of x.dot(x))
            if line:
                x = self._basis @ (p - self.p0)
                pos[i] = math.sqrt(float(x.dot(x)))
            else:
                g = self._geometry_values(p)
                pos[i] = math.hypot(g[0], g[1])
            if fixed:
                w = log3(r0t @ placement.rotation)
                rot[i] = math.sqrt(float(w.dot(w)))
        return pos.reshape(lead), rot.reshape(lead)


def _newton(eq: ImplicitEquations, q: FloatArray, target: FloatArray) -> tuple[FloatArray, bool]:
    """Plain Newton on ``G(q) = target`` (a few iterations; no damping: a failure shortens the
    continuation step instead)."""
    x = q.copy()
    scale = max(1.0, float(np.max(np.abs(x))))
    for _ in range(12):
        r = eq.values(x) - target
        try:
            dx = np.linalg.solve(eq.jacobian(x), -r)
        except np.linalg.LinAlgError:
            return x, False
        if not np.all(np.isfinite(dx)):
            return x, False
        x = x + dx
        if float(np.linalg.norm(dx)) <= 1e3 * _EPS * scale:
            return x, True
    return x, False


def _continue_to_end(
    eq: ImplicitEquations, q0: FloatArray, end: float, pieces: int = 8
) -> tuple[FloatArray, float, bool]:
    """Follow ``G(q) = [0; σ]`` from ``σ = 0`` to ``σ = end`` (tangent predictor, Newton
    corrector, step halving).  Returns ``(q, σ reached, success)``."""
    n = eq.n
    e_n = np.zeros(n)
    e_n[-1] = 1.0
    q, sigma = q0.copy(), 0.0
    full = end / pieces
    h = full
    target = np.zeros(n)
    while sigma != end:
        last = abs(end - sigma) <= abs(h)
        step = end - sigma if last else h
        try:
            tangent = np.linalg.solve(eq.jacobian(q), e_n)
        except np.linalg.LinAlgError:
            return q, sigma, False
        predicted = q + step * tangent
        target[-1] = end if last else sigma + step
        q_new, ok = _newton(eq, predicted, target)
        moved = float(np.linalg.norm(predicted - q))
        if ok and float(np.linalg.norm(q_new - predicted)) <= 0.25 * moved + 1e-12:
            q, sigma = q_new, float(target[-1])
            h = full if abs(2 * h) > abs(full) else 2 * h
            continue
        h *= 0.5
        if abs(h) < 1e-9 * abs(end):
            return q, sigma, False
    return q, sigma, True


def cartesian_path(
    model: Any,
    coordinates: Sequence[str] | None,
    frame: str,
    q_start: ArrayLike,
    *,
    line: Line | Mapping[str, Any] | None = None,
    arc: Arc | Mapping[str, Any] | None = None,
    orientation: str = "fixed",
    equations: Sequence[Any] = (),
    parameters: Mapping[str, float] | None = None,
    locked_joints: Sequence[str] = (),
    endpoint_tolerance: float = 1e-5,
) -> ImplicitPath:
    """The :class:`~toptrack.path.implicit.ImplicitPath` of ``frame`` along a line or an arc.

    Arguments as for :class:`FrameEquations`.  The path starts at ``q_start`` (without locked
    joints) and ends where the progress variable reaches the end of the line (its length, m) or
    arc (its angle, rad); the end configuration is found by Newton's method there, from a guess
    obtained by following the path in a few predictor–corrector steps.  Singular
    configurations on the way are reported as :class:`~toptrack.errors.PathError` with the
    progress value (``.progress``) and configuration (``.q``) where they occur.
    """
    eq = FrameEquations(
        model,
        coordinates,
        frame,
        q_start,
        line=line,
        arc=arc,
        orientation=orientation,
        equations=equations,
        parameters=parameters,
        locked_joints=locked_joints,
    )
    q0 = eq.q_start
    end = eq.end_progress
    sv_start = np.linalg.svd(eq.jacobian(q0), compute_uv=False)
    if not sv_start[-1] > 1e-8 * sv_start[0]:
        n_extra = len(list(equations))
        if n_extra:  # is it the extra equations' fault (dependent on the others)?
            first = 2 + (3 if eq.orientation == "fixed" else 0)
            keep = [i for i in range(eq.n) if not first <= i < first + n_extra]
            sv_rest = np.linalg.svd(eq.jacobian(q0)[keep], compute_uv=False)
            if sv_rest[-1] > 1e-8 * sv_rest[0]:
                raise PathError(
                    "path.equations",
                    "are not independent of the path's other equations at the start (their "
                    "Jacobian rows are linearly dependent on those of the line or arc and the "
                    "orientation, or on each other): they must fix the freedom the path leaves, "
                    "e.g. one joint's value or a relation between joints",
                    list(equations),
                )
        raise PathError(
            "path.start.q",
            "is a kinematic singularity for this path: the Jacobian of its equations (with "
            f"{eq.progress_name}) is singular there (smallest singular value "
            f"{sv_start[-1] / sv_start[0]:.2g} of the largest), so the joint motion that moves "
            f"{eq.frame} along the {eq.kind} is not defined (a wrist singularity such as "
            "q5 = 0 on a UR arm, or the arm at full stretch); start away from it",
            q0.tolist(),
            q=q0,
        )
    guess, reached, ok = _continue_to_end(eq, q0, end)
    start = EndPoint(q=q0.tolist())
    if ok:
        return ImplicitPath(
            eq,
            start,
            EndPoint(progress=end, guess=guess.tolist()),
            endpoint_tolerance=endpoint_tolerance,
        )
    # the path could not be followed to its end: let ImplicitPath try from the start
    # configuration (its tracing names a singularity it meets on the way) ...
    try:
        return ImplicitPath(
            eq,
            start,
            EndPoint(progress=end, guess=q0.tolist()),
            endpoint_tolerance=endpoint_tolerance,
        )
    except KinematicsError:
        pass
    # ... and if its end is not reachable either, say where following the path stopped
    jac = eq.jacobian(guess)
    sv = np.linalg.svd(jac, compute_uv=False)
    sv0 = np.linalg.svd(eq.jacobian(q0), compute_uv=False)
    field = "path.line" if eq.kind == "line" else "path.arc"
    unit = "m" if eq.kind == "line" else "rad"
    raise PathError(
        field,
        f"cannot be followed to its end {eq.progress_name} = {end:.10g} {unit}: it stops at "
        f"{eq.progress_name} = {reached:.10g}, where the path equations become singular "
        f"(smallest singular value of their Jacobian {sv[-1] / sv0[0]:.2g} of its start value; "
        f"a kinematic singularity such as the arm at full stretch, or the edge of the "
        f"workspace), {eq.frame} at {_fmt(eq.positions(guess))}, q = {_fmt(guess)}",
        None,
        show_value=False,
        progress=reached,
        q=guess,
    )
