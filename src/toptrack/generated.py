"""Numpy functions generated as Python source (from sympy expressions, by
:func:`toptrack.expressions.compile_function`).

A :class:`GeneratedFunction` keeps its source text and pickles as that text, so a problem whose
dynamics and path equations were derived symbolically can be stored on disk and loaded again
without sympy (see :mod:`toptrack.io.cache`).  This module imports numpy only.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["GeneratedFunction"]


class GeneratedFunction:
    """A function ``name`` defined by the Python ``source`` (which may use ``numpy``).

    Calling it calls the defined function; pickling it stores ``(name, source)`` and
    unpickling compiles the same source again, so the arithmetic is bitwise the same.
    """

    def __init__(self, name: str, source: str):
        namespace: dict[str, Any] = {"numpy": np}
        exec(compile(source, f"<toptrack:{name}>", "exec"), namespace)
        self.name = name
        self.source = source
        self._function = namespace[name]
        self.__doc__ = f"Compiled by toptrack from sympy expressions.\n\n{source}"

    def __call__(self, *args: Any) -> Any:
        return self._function(*args)

    def __reduce__(self) -> tuple[type[GeneratedFunction], tuple[str, str]]:
        return (GeneratedFunction, (self.name, self.source))

    def __repr__(self) -> str:
        return f"<GeneratedFunction {self.name}>"
