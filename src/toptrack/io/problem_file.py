"""YAML problem files.

Numbers are SI (radians for angles).  Any number may also be a string expression in sympy
syntax that uses the parameters and ``pi`` (``"15.8279*pi/180"``).  The schema is strict:
missing required fields and unknown keys are :class:`~toptrack.errors.SchemaError` naming the
field.  Example (the seed paper's case a)::

    system:
      coordinates: [q1, q2]
      parameters: {m: 1.0, l: 1.0}
      mass_matrix:
        - ["m*l**2*(3 + 2*cos(q2))", "m*l**2*(1 + cos(q2))"]
        - ["m*l**2*(1 + cos(q2))", "m*l**2"]
      potential: "0"
    path:
      constraints: ["l*(cos(q1) + cos(q1 + q2) + sin(q1) + sin(q1 + q2)) - 2*l"]
      progress: "q1"
      start: {q: ["15.8279*pi/180", "86.4167*pi/180"]}
      end: {q: ["33.8038*pi/180", "75.5225*pi/180"]}   # or {progress: VALUE, guess: [...]}
    limits:
      force: [3.0, 2.0]
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any

from ..errors import InputError, SchemaError
from ..problem import Problem

__all__ = ["SCHEMA", "load", "loads", "problem_from_dict"]


def evaluate_number(
    value: Any, field: str, parameters: Mapping[str, float] | None = None, **options: Any
) -> float:
    """:func:`toptrack.expressions.evaluate_number`, imported (with sympy) on first use."""
    from ..expressions import evaluate_number as evaluate

    return evaluate(value, field, parameters, **options)


# field -> (required, nested schema or None)
_END: dict[str, Any] = {"q": (False, None), "progress": (False, None), "guess": (False, None)}
SCHEMA: dict[str, Any] = {
    "name": (False, None),
    "description": (False, None),
    "system": (
        True,
        {
            "coordinates": (False, None),
            "parameters": (False, None),
            "mass_matrix": (False, None),
            "potential": (False, None),
            "urdf": (False, None),
            "robot": (False, None),
            "locked_joints": (False, None),
            "gravity": (False, None),
        },
    ),
    "path": (
        True,
        {
            "constraints": (False, None),
            "progress": (False, None),
            "start": (False, _END),
            "end": (False, _END),
            "endpoint_tolerance": (False, None),
            "waypoints": (False, None),
            "knots": (False, None),
            "interpolation": (False, None),
            "start_velocity": (False, None),
            "end_velocity": (False, None),
            "frame": (False, None),
            "line": (
                False,
                {"direction": (False, None), "length": (False, None), "to": (False, None)},
            ),
            "arc": (
                False,
                {"center": (True, None), "axis": (True, None), "angle": (True, None)},
            ),
            "orientation": (False, None),
            "equations": (False, None),
        },
    ),
    "limits": (
        True,
        {
            "force": (False, None),
            "torque": (False, None),
            "velocity": (False, None),
            "acceleration": (False, None),
            "viscous_friction": (False, None),
            "coulomb_friction": (False, None),
            "voltage": (False, None),
            "current": (False, None),
            "linear": (
                False,
                {"matrix": (True, None), "lower": (True, None), "upper": (True, None)},
            ),
        },
    ),
    "drives": (
        False,
        {
            "gear_ratio": (True, None),
            "torque_constant": (True, None),
            "resistance": (True, None),
            "rotor_inertia": (False, None),
            "back_emf_constant": (False, None),
            "viscous_friction": (False, None),
            "coulomb_friction": (False, None),
        },
    ),
    "solver": (
        False,
        {
            "rtol": (False, None),
            "method": (False, None),
        },
    ),
}


def _check(data: Any, schema: dict[str, Any], prefix: str) -> None:
    where = prefix.rstrip(".") or "problem"
    if not isinstance(data, Mapping):
        raise SchemaError(where, "must be a mapping (key: value)", data)
    for key in data:
        if key not in schema:
            allowed = ", ".join(schema)
            raise SchemaError(
                f"{prefix}{key}", f"unknown field (allowed here: {allowed})", data[key]
            )
    for key, (required, sub) in schema.items():
        if key not in data or data[key] is None:
            if required:
                raise SchemaError(
                    f"{prefix}{key}", "missing required field", None, show_value=False
                )
            continue
        if sub is not None:
            _check(data[key], sub, f"{prefix}{key}.")


def _list(data: Mapping[str, Any], key: str, field: str) -> list[Any]:
    value = data[key]
    if isinstance(value, str) or not isinstance(value, list):
        raise SchemaError(field, "must be a list", value)
    return value


def _numbers(
    value: Any, field: str, params: Mapping[str, float], *, allow_infinite: bool = False
) -> list[float]:
    if isinstance(value, str) or not isinstance(value, list):
        raise SchemaError(field, "must be a list of numbers", value)
    return [
        evaluate_number(v, f"{field}[{i}]", params, allow_infinite=allow_infinite)
        for i, v in enumerate(value)
    ]


def problem_from_dict(data: Any, *, source: str = "") -> Problem:
    """Build a :class:`Problem` from a parsed problem file (a dict)."""
    from ..system.tensor import TensorSystem

    _check(data, SCHEMA, "")
    sysd = data["system"]
    if sysd.get("urdf") is not None or sysd.get("robot") is not None:
        system = _robot_system(sysd, source)
        params_raw = sysd.get("parameters") or {}
        if not isinstance(params_raw, Mapping):
            raise SchemaError("system.parameters", "must be a mapping name: value", params_raw)
        params = {
            str(k): evaluate_number(v, f"system.parameters.{k}", {}) for k, v in params_raw.items()
        }
    else:
        for key in ("locked_joints", "gravity"):
            if sysd.get(key) is not None:
                raise SchemaError(f"system.{key}", "is only used with urdf: or robot:", sysd[key])
        for key in ("coordinates", "mass_matrix"):
            if sysd.get(key) is None:
                raise SchemaError(
                    f"system.{key}",
                    "missing required field (or give urdf: PATH or robot: NAME)",
                    None,
                    show_value=False,
                )
        coords = _list(sysd, "coordinates", "system.coordinates")
        params_raw = sysd.get("parameters") or {}
        if not isinstance(params_raw, Mapping):
            raise SchemaError("system.parameters", "must be a mapping name: value", params_raw)
        matrix = _list(sysd, "mass_matrix", "system.mass_matrix")
        try:
            system = TensorSystem(coords, matrix, sysd.get("potential", 0) or 0, params_raw)
        except InputError as exc:
            raise exc.with_prefix("system.") from None
        params = system.parameters

    pathd = data["path"]
    path = _path(pathd, system, params)
    drives = _drives(data["drives"], params, system.n) if data.get("drives") else None
    limits = _limits(data["limits"], params, system, drives)
    solver = data.get("solver") or {}
    metadata: dict[str, object] = {"source": source}
    if solver.get("rtol") is not None:
        metadata["rtol"] = evaluate_number(solver["rtol"], "solver.rtol", params)
    if solver.get("method") is not None:
        metadata["method"] = solver["method"]
    name = data.get("name") or (os.path.splitext(os.path.basename(source))[0] if source else "")
    if not isinstance(name, str):
        raise SchemaError("name", "must be a string", name)
    desc = data.get("description") or ""
    if not isinstance(desc, str):
        raise SchemaError("description", "must be a string", desc)
    velocities = {
        key: evaluate_number(pathd[key], f"path.{key}", params)
        for key in ("start_velocity", "end_velocity")
        if pathd.get(key) is not None
    }
    try:
        return Problem(
            system, path, limits, name=name, description=desc, metadata=metadata, **velocities
        )
    except InputError as exc:
        if exc.field.startswith(("system", "path", "limits")):
            raise
        if exc.field in ("start_velocity", "end_velocity"):
            raise exc.with_prefix("path.") from None
        raise exc.with_prefix("system.") from None


def _robot_system(sysd: Mapping[str, Any], source: str) -> Any:
    """``system: {urdf: PATH}`` or ``{robot: NAME}`` (Pinocchio)."""
    from ..system.urdf import UrdfSystem

    if sysd.get("urdf") is not None and sysd.get("robot") is not None:
        raise SchemaError("system.robot", "give either urdf: or robot:, not both", sysd["robot"])
    for key in ("coordinates", "mass_matrix", "potential"):
        if sysd.get(key) is not None:
            raise SchemaError(
                f"system.{key}", "is not used with urdf: or robot: (the model gives it)", sysd[key]
            )
    locked = sysd.get("locked_joints")
    if locked is not None and not isinstance(locked, list | Mapping):
        raise SchemaError(
            "system.locked_joints", "must be a list of joint names or name: value", locked
        )
    if isinstance(locked, Mapping):
        locked = {
            str(k): evaluate_number(v, f"system.locked_joints.{k}", {}) for k, v in locked.items()
        }
    gravity = (
        (0.0, 0.0, -9.81)
        if sysd.get("gravity") is None
        else _numbers(sysd["gravity"], "system.gravity", {})
    )
    if sysd.get("robot") is not None:
        return UrdfSystem.from_robot(sysd["robot"], locked_joints=locked, gravity=gravity)
    urdf = sysd["urdf"]
    if not isinstance(urdf, str):
        raise SchemaError("system.urdf", "must be a file path", urdf)
    base = os.path.dirname(os.path.abspath(source)) if source else os.getcwd()
    full = urdf if os.path.isabs(urdf) else os.path.join(base, urdf)
    return UrdfSystem(full, locked_joints=locked or (), gravity=gravity)


def _path(pathd: Mapping[str, Any], system: Any, params: Mapping[str, float]) -> Any:
    from ..path.explicit import INTERPOLATIONS, LinearPath, SplinePath
    from ..path.implicit import EndPoint, ImplicitPath, SymbolicEquations

    cartesian_keys = ("frame", "line", "arc", "orientation", "equations")
    if any(pathd.get(k) is not None for k in cartesian_keys):
        return _cartesian(pathd, system, params)
    implicit = [
        k
        for k in ("constraints", "progress", "start", "end", "endpoint_tolerance")
        if pathd.get(k) is not None
    ]
    if pathd.get("waypoints") is not None:
        if implicit:
            raise SchemaError(
                f"path.{implicit[0]}",
                "cannot be combined with waypoints "
                "(a path is either implicit or a spline through waypoints)",
                pathd[implicit[0]],
            )
        rows = _list(pathd, "waypoints", "path.waypoints")
        waypoints = [_numbers(row, f"path.waypoints[{i}]", params) for i, row in enumerate(rows)]
        knots = (
            None if pathd.get("knots") is None else _numbers(pathd["knots"], "path.knots", params)
        )
        kind = pathd.get("interpolation") or "cubic"
        if kind not in INTERPOLATIONS:
            raise SchemaError(
                "path.interpolation", f"must be one of {', '.join(INTERPOLATIONS)}", kind
            )
        if kind == "linear":
            return LinearPath(waypoints, knots, system.coordinates, field="path.waypoints")
        return SplinePath(
            waypoints, knots, system.coordinates, interpolation=kind, field="path.waypoints"
        )
    for key in ("knots", "interpolation"):
        if pathd.get(key) is not None:
            raise SchemaError(f"path.{key}", "is only used with waypoints", pathd[key])
    for key in ("constraints", "start", "end"):
        if pathd.get(key) is None:
            raise SchemaError(
                f"path.{key}", "missing required field (or give waypoints)", None, show_value=False
            )
    constraints = _list(pathd, "constraints", "path.constraints")

    def endpoint(key: str) -> EndPoint:
        d = pathd[key]
        field = f"path.{key}"
        has_q, has_p = d.get("q") is not None, d.get("progress") is not None
        if has_q == has_p:
            raise SchemaError(field, "give either q: [...] or progress: VALUE (with guess)", d)
        if has_q:
            if d.get("guess") is not None:
                raise SchemaError(f"{field}.guess", "only used with progress:", d["guess"])
            return EndPoint(q=_numbers(d["q"], f"{field}.q", params))
        if d.get("guess") is None:
            raise SchemaError(
                f"{field}.guess",
                "missing: inverse kinematics needs a starting guess",
                None,
                show_value=False,
            )
        return EndPoint(
            progress=evaluate_number(d["progress"], f"{field}.progress", params),
            guess=_numbers(d["guess"], f"{field}.guess", params),
        )

    start, end = endpoint("start"), endpoint("end")
    tol_raw = pathd.get("endpoint_tolerance")
    tol = 1e-5 if tol_raw is None else evaluate_number(tol_raw, "path.endpoint_tolerance", params)
    try:
        equations = SymbolicEquations(
            system.coordinates, constraints, pathd.get("progress"), params
        )
        return ImplicitPath(equations, start, end, endpoint_tolerance=tol)
    except InputError as exc:
        raise exc.with_prefix("path.") from None


def _cartesian(pathd: Mapping[str, Any], system: Any, params: Mapping[str, float]) -> Any:
    """``path: {frame, line | arc, orientation, equations, start: {q}}`` (URDF systems)."""
    from ..path.cartesian import cartesian_path
    from ..system.urdf import UrdfSystem

    if not isinstance(system, UrdfSystem):
        key = next(k for k in ("frame", "line", "arc", "orientation", "equations") if k in pathd)
        raise SchemaError(
            f"path.{key}",
            "Cartesian paths need a robot model (system: urdf: or robot:)",
            pathd[key],
        )
    for key in ("constraints", "progress", "end", "waypoints", "knots", "interpolation"):
        if pathd.get(key) is not None:
            raise SchemaError(
                f"path.{key}",
                "cannot be combined with a Cartesian path (frame/line/arc)",
                pathd[key],
            )
    if (pathd.get("line") is None) == (pathd.get("arc") is None):
        raise SchemaError("path.line", "a Cartesian path needs exactly one of line: or arc:", None)
    frame = pathd.get("frame") or system.tool_frame
    if not frame:
        raise SchemaError("path.frame", "missing: name the frame that follows the path", None)
    start = pathd.get("start")
    if start is None or start.get("q") is None:
        raise SchemaError(
            "path.start.q",
            "missing: a Cartesian path starts at a given configuration (start: {q: [...]})",
            None,
            show_value=False,
        )
    for key in ("progress", "guess"):
        if start.get(key) is not None:
            raise SchemaError(f"path.start.{key}", "is not used with a Cartesian path", start[key])
    q0 = _numbers(start["q"], "path.start.q", params)

    def shape(key: str) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in pathd[key].items():
            if v is None:
                continue
            field = f"path.{key}.{k}"
            out[k] = (
                evaluate_number(v, field, params)
                if k in ("length", "angle")
                else (_numbers(v, field, params))
            )
        return out

    orientation = pathd.get("orientation") or "fixed"
    equations = pathd.get("equations") or []
    if not isinstance(equations, list):
        raise SchemaError("path.equations", "must be a list of expressions", equations)
    tol_raw = pathd.get("endpoint_tolerance")
    tol = 1e-5 if tol_raw is None else evaluate_number(tol_raw, "path.endpoint_tolerance", params)
    try:
        return cartesian_path(
            system.model,
            system.coordinates,
            frame,
            q0,
            line=shape("line") if pathd.get("line") is not None else None,
            arc=shape("arc") if pathd.get("arc") is not None else None,
            orientation=orientation,
            equations=equations,
            parameters=params,
            endpoint_tolerance=tol,
        )
    except InputError as exc:  # fields of the traced path (start, end, …) are under path.
        if exc.field.startswith("path"):
            raise
        raise exc.with_prefix("path.") from None


def _from_model(system: Any, key: str) -> list[float]:
    """``torque: urdf`` / ``velocity: urdf``: the model's effort or velocity limits."""
    field = f"limits.{key}"
    attr = "velocity_limits" if key == "velocity" else "effort_limits"
    if not hasattr(system, attr):
        raise SchemaError(
            field, "'urdf' takes the limits from a URDF model (system: urdf/robot)", "urdf"
        )
    values = getattr(system, attr)
    for name, v in zip(system.coordinates, values, strict=True):
        if not (math.isfinite(v) and v > 0):
            what = "velocity" if key == "velocity" else "effort"
            raise SchemaError(
                field,
                f"the URDF gives joint {name!r} no {what} limit ({v:g}): give the limits as a list",
                "urdf",
            )
    return [float(v) for v in values]


def _drives(drd: Mapping[str, Any], params: Mapping[str, float], n: int) -> Any:
    """The ``drives:`` section: per-joint lists (or one value for all joints)."""
    from ..system.drive import DriveModel

    values: dict[str, Any] = {}
    for key, raw in drd.items():
        if raw is None:
            continue
        field = f"drives.{key}"
        if isinstance(raw, list):
            values[key] = _numbers(raw, field, params)
        else:
            values[key] = evaluate_number(raw, field, params)
    return DriveModel.create(n, "drives", **values)


def _limits(
    limd: Mapping[str, Any], params: Mapping[str, float], system: Any, drives: Any = None
) -> list[Any]:
    from ..limits.drive import CurrentLimit, VoltageLimit
    from ..limits.force import ForceLimit, LinearForceLimit
    from ..limits.kinematic import AccelerationLimit, VelocityLimit

    def vector(key: str) -> list[float] | None:
        if limd.get(key) is None:
            return None
        if limd[key] == "urdf":
            if key not in ("force", "torque", "velocity"):
                raise SchemaError(
                    f"limits.{key}", "'urdf' is only for force/torque and velocity", "urdf"
                )
            return _from_model(system, key)
        return _numbers(limd[key], f"limits.{key}", params, allow_infinite=True)

    if limd.get("force") is not None and limd.get("torque") is not None:
        raise SchemaError(
            "limits.torque", "is a synonym of limits.force: give only one", limd["torque"]
        )
    key = "torque" if limd.get("torque") is not None else "force"
    limits: list[Any] = []
    viscous, coulomb = vector("viscous_friction"), vector("coulomb_friction")
    if drives is not None and (viscous is not None or coulomb is not None):
        which = "viscous_friction" if viscous is not None else "coulomb_friction"
        raise SchemaError(
            f"limits.{which}",
            "with drives:, give the friction in the drive model (drives.viscous_friction, "
            "drives.coulomb_friction)",
            limd[which],
        )
    bounds = vector(key)
    if bounds is not None:
        limits.append(ForceLimit(bounds, viscous=viscous, coulomb=coulomb, field=f"limits.{key}"))
    elif viscous is not None or coulomb is not None:
        which = "viscous_friction" if viscous is not None else "coulomb_friction"
        raise SchemaError(
            f"limits.{which}",
            "acts on the actuator forces: give force: or torque: limits too",
            limd[which],
        )
    if (velocity := vector("velocity")) is not None:
        limits.append(VelocityLimit(velocity))
    if (acceleration := vector("acceleration")) is not None:
        limits.append(AccelerationLimit(acceleration))
    for key, cls in (("voltage", VoltageLimit), ("current", CurrentLimit)):
        if (values := vector(key)) is None:
            continue
        if drives is None:
            raise SchemaError(
                f"limits.{key}", "needs a drives: section (the DC drive parameters)", limd[key]
            )
        limits.append(cls(drives, values))
    if drives is not None and not any(isinstance(x, VoltageLimit | CurrentLimit) for x in limits):
        raise SchemaError(
            "drives",
            "only act through voltage: or current: limits: give one of them",
            None,
            show_value=False,
        )
    if limd.get("linear") is not None:
        lin = limd["linear"]
        rows = _list(lin, "matrix", "limits.linear.matrix")
        matrix = [_numbers(r, f"limits.linear.matrix[{i}]", params) for i, r in enumerate(rows)]
        limits.append(
            LinearForceLimit(
                matrix,
                _numbers(lin["lower"], "limits.linear.lower", params, allow_infinite=True),
                _numbers(lin["upper"], "limits.linear.upper", params, allow_infinite=True),
            )
        )
    if not limits:
        raise SchemaError(
            "limits",
            "needs at least one limit (force:, torque:, velocity:, acceleration:, voltage:, "
            "current:, linear:)",
            dict(limd),
        )
    return limits


def _strict_loader() -> Any:
    """A YAML safe loader that rejects duplicate keys (YAML would keep only the last)."""
    import yaml

    class StrictLoader(yaml.SafeLoader):
        pass

    def mapping(loader: Any, node: Any, deep: bool = False) -> dict[Any, Any]:
        loader.flatten_mapping(node)
        out: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=deep)
            if key in out:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark
                )
            out[key] = loader.construct_object(value_node, deep=deep)
        return out

    StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, mapping)
    return StrictLoader


def _parse_yaml(text: str, source: str) -> Any:
    import yaml

    try:
        return yaml.load(text, Loader=_strict_loader())  # a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise SchemaError(
            source or "problem", f"is not valid YAML{where}: {problem}", None, show_value=False
        ) from None


def loads(text: str, *, source: str = "") -> Problem:
    """Parse a problem from YAML text."""
    return problem_from_dict(_parse_yaml(text, source), source=source)


def load(path: str | os.PathLike[str], *, cache: bool = False) -> Problem:
    """Read a problem file (YAML).

    With ``cache=True`` (what ``toptrack solve`` does), a problem given by equations is stored
    on disk after it is parsed and loaded from there, without sympy, while neither the file
    nor toptrack changes: see :mod:`toptrack.io.cache`.
    """
    name = os.fspath(path)
    try:
        with open(name, "rb") as fh:
            content = fh.read()
        text = content.decode("utf-8")
    except FileNotFoundError:
        raise InputError("FILE", "no such problem file", name) from None
    except IsADirectoryError:
        raise InputError("FILE", "is a directory, not a problem file", name) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError("FILE", f"cannot be read: {exc}", name) from None
    if not cache:
        return loads(text, source=name)
    from . import cache as disk

    entry = disk.entry_path(content, name)
    cached = disk.read_entry(entry)
    if isinstance(cached, Problem):
        return cached
    data = _parse_yaml(text, name)
    problem = problem_from_dict(data, source=name)
    system = data.get("system") if isinstance(data, Mapping) else None
    if isinstance(system, Mapping) and system.get("urdf") is None and system.get("robot") is None:
        disk.write_entry(entry, problem)
    return problem
