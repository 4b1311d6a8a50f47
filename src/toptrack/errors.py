"""Exception hierarchy of toptrack.

Every error caused by input (a problem file, an API argument) is an :class:`InputError`,
a subclass of :class:`ValueError` that names the offending *field* (a dotted path such as
``path.start.q[1]`` in a problem file, or an argument name in the API) and the offending
*value*.  The message is one line.

An infeasible problem is *not* an error: :func:`toptrack.solve` returns a
:class:`~toptrack.solution.Solution` whose ``status`` says what happened.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "DynamicsError",
    "ExpressionError",
    "InputError",
    "KinematicsError",
    "LimitError",
    "NotSolvedError",
    "PathError",
    "SchemaError",
    "ToptrackError",
]


class ToptrackError(Exception):
    """Base class of every exception raised by toptrack."""


def _short(value: Any, limit: int = 120) -> str:
    text = repr(value)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


class InputError(ToptrackError, ValueError):
    """Bad input: names the field (or argument) and the offending value.

    Attributes
    ----------
    field:
        Dotted name of the offending field (``"limits.force[1]"``) or argument.
    value:
        The offending value (may be ``None`` when the field is missing).
    reason:
        What is wrong, in words.
    """

    def __init__(self, field: str, reason: str, value: Any = None, *, show_value: bool = True):
        self.field = field
        self.reason = reason
        self.value = value
        self.show_value = show_value
        super().__init__(self._message())

    def _message(self) -> str:
        text = f"{self.field}: {self.reason}" if self.field else self.reason
        if self.show_value:
            text += f" (got {_short(self.value)})"
        return text

    def with_prefix(self, prefix: str) -> InputError:
        """Return a copy whose field is prefixed by ``prefix`` (e.g. ``"path."``)."""
        field = prefix + self.field if self.field else prefix.rstrip(".")
        new = type(self).__new__(type(self))
        new.__dict__.update(self.__dict__)
        new.field = field
        Exception.__init__(new, new._message())
        return new

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (type(self), self.__dict__.copy()))


def _rebuild(cls: type[InputError], state: dict[str, Any]) -> InputError:
    new = cls.__new__(cls)
    new.__dict__.update(state)
    Exception.__init__(new, new._message())
    return new


class SchemaError(InputError):
    """A problem file has a missing, unknown or malformed field."""


class ExpressionError(InputError):
    """A string expression cannot be parsed or uses names it may not use."""


class DynamicsError(InputError):
    """The mechanical system is ill-defined (e.g. a singular or non-symmetric metric)."""


class PathError(InputError):
    """The prescribed trajectory is ill-defined.

    Raised for end points off the path, a tangent that loses rank, a progress variable that
    stops being monotone.  ``progress`` and ``q`` give the location when known.
    """

    def __init__(
        self,
        field: str,
        reason: str,
        value: Any = None,
        *,
        show_value: bool = True,
        progress: float | None = None,
        q: Any = None,
    ):
        self.progress = progress
        self.q = q
        super().__init__(field, reason, value, show_value=show_value)


class KinematicsError(PathError):
    """Inverse kinematics at an end point did not converge."""


class LimitError(InputError):
    """A limit is malformed (wrong length, non-positive bound, ...)."""


class NotSolvedError(ToptrackError, RuntimeError):
    """A trajectory was requested from a solution whose status is not ``"optimal"``."""
