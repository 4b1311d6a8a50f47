"""toptrack — time-optimal motion of mechanical systems along prescribed trajectories.

Quick start::

    import toptrack
    problem = toptrack.load("examples/paper_case_a.yaml")
    solution = toptrack.solve(problem)
    print(solution.status, solution.duration)
    samples = solution.sample(1000.0)       # t, q, qd, qdd, force at 1 kHz

Heavy dependencies (sympy, scipy's integrators, matplotlib) are imported on first use.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from .errors import (
    DynamicsError,
    ExpressionError,
    InputError,
    KinematicsError,
    LimitError,
    NotSolvedError,
    PathError,
    SchemaError,
    ToptrackError,
)

__version__ = "0.1.0"

_LAZY: dict[str, tuple[str, str]] = {
    "load": ("toptrack.io.problem_file", "load"),
    "loads": ("toptrack.io.problem_file", "loads"),
    "solve": ("toptrack.optimize", "solve"),
    "Problem": ("toptrack.problem", "Problem"),
    "Solution": ("toptrack.solution", "Solution"),
    "Event": ("toptrack.solution", "Event"),
    "Samples": ("toptrack.trajectory", "Samples"),
    "System": ("toptrack.system.base", "System"),
    "TensorSystem": ("toptrack.system.tensor", "TensorSystem"),
    "CallableSystem": ("toptrack.system.callables", "CallableSystem"),
    "Path": ("toptrack.path.base", "Path"),
    "ImplicitPath": ("toptrack.path.implicit", "ImplicitPath"),
    "SymbolicEquations": ("toptrack.path.implicit", "SymbolicEquations"),
    "EndPoint": ("toptrack.path.implicit", "EndPoint"),
    "ForceLimit": ("toptrack.limits.force", "ForceLimit"),
    "VelocityLimit": ("toptrack.limits.kinematic", "VelocityLimit"),
    "AccelerationLimit": ("toptrack.limits.kinematic", "AccelerationLimit"),
    "SplinePath": ("toptrack.path.explicit", "SplinePath"),
    "LinearPath": ("toptrack.path.explicit", "LinearPath"),
    "CallablePath": ("toptrack.path.explicit", "CallablePath"),
    "UrdfSystem": ("toptrack.system.urdf", "UrdfSystem"),
    "cartesian_path": ("toptrack.path.cartesian", "cartesian_path"),
    "DriveModel": ("toptrack.system.drive", "DriveModel"),
    "VoltageLimit": ("toptrack.limits.drive", "VoltageLimit"),
    "CurrentLimit": ("toptrack.limits.drive", "CurrentLimit"),
}

__all__ = [
    "AccelerationLimit",
    "CallablePath",
    "CallableSystem",
    "CurrentLimit",
    "DriveModel",
    "DynamicsError",
    "EndPoint",
    "Event",
    "ExpressionError",
    "ForceLimit",
    "ImplicitPath",
    "InputError",
    "KinematicsError",
    "LimitError",
    "LinearPath",
    "NotSolvedError",
    "Path",
    "PathError",
    "Problem",
    "Samples",
    "SchemaError",
    "Solution",
    "SplinePath",
    "SymbolicEquations",
    "System",
    "TensorSystem",
    "ToptrackError",
    "UrdfSystem",
    "VelocityLimit",
    "VoltageLimit",
    "cartesian_path",
    "load",
    "loads",
    "solve",
]


def __getattr__(name: str) -> Any:
    try:
        module, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'toptrack' has no attribute {name!r}") from None
    value = getattr(import_module(module), attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


if TYPE_CHECKING:
    from .io.problem_file import load, loads
    from .limits.force import ForceLimit
    from .limits.kinematic import AccelerationLimit, VelocityLimit
    from .optimize import solve
    from .path.base import Path
    from .path.cartesian import cartesian_path
    from .path.explicit import CallablePath, LinearPath, SplinePath
    from .path.implicit import EndPoint, ImplicitPath, SymbolicEquations
    from .problem import Problem
    from .solution import Event, Solution
    from .system.base import System
    from .system.callables import CallableSystem
    from .system.tensor import TensorSystem
    from .system.urdf import UrdfSystem
    from .trajectory import Samples
