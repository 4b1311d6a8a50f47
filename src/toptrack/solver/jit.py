"""Which implementation of the solver's inner loop runs: the compiled kernel or the numpy path.

The compiled kernel (:mod:`toptrack.solver.kernel`, numba) is 3–20× faster per solve, but a
process pays ~0.5 s once to load it (importing numba and initializing its code generator,
with the machine code itself cached on disk).  The numpy path has no such cost.  So:

* ``"on"`` (the library's default) — the compiled kernel, when numba is installed and
  ``TOPTRACK_NO_JIT`` is not set; the right choice wherever solves repeat in one process;
* ``"off"`` — the numpy path;
* ``"auto"`` (the command line's default: one solve per process) — the numpy path within a
  budget of :data:`AUTO_STEP_BUDGET` accepted integration steps; a problem that needs more is
  solved again from the start with the compiled kernel.  The choice depends only on the
  problem (a count of steps, not a clock), and each result comes entirely from one path.

This module does not import numba; the kernel is imported when first used.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "AUTO_STEP_BUDGET",
    "JIT_MODES",
    "BudgetExceeded",
    "Usage",
    "could_compile",
    "count_step",
    "implementation",
    "jit_enabled",
    "kernel_module",
    "note_compiled",
]

JIT_MODES = ("on", "off", "auto")

AUTO_STEP_BUDGET = 40
"""Accepted steps the numpy path may take under ``jit="auto"`` before the problem is solved
with the compiled kernel instead.  A step of the numpy path costs ~5–9 ms (its event scan
and continuous extension in numpy), so the budget is ~0.2–0.35 s of work, about the cost
of loading the kernel; the seed paper's cases take 9–10 steps, the shipped 6–7-joint robot
problems 14–220."""


class BudgetExceeded(Exception):
    """The numpy path used up its step budget (``jit="auto"``); internal to the solver."""


@dataclass
class Usage:
    """Accepted integration steps taken by each implementation inside :func:`implementation`."""

    numpy_steps: int = 0
    compiled_steps: int = 0
    compiled_calls: int = 0
    """Other uses of compiled code (the MVC of the switch-point search, curve inversions)."""
    compiled: bool = True
    """Whether the compiled kernel may be used."""
    budget: int | None = None
    """Numpy steps left before :class:`BudgetExceeded` (``None``: no limit)."""
    enabled: bool | None = field(default=None, repr=False, compare=False)
    """:func:`jit_enabled`'s answer inside the block, decided at its first call (the
    environment is read once a block: ~1 µs a lookup, ~70 lookups a solve)."""

    @property
    def name(self) -> str:
        """``"compiled"``, ``"numpy"`` or ``"compiled+numpy"`` (compiled code, e.g. the MVC,
        alongside numpy stepping: ``method="dop853"`` or ``approximate=False``)."""
        compiled = self.compiled_steps + self.compiled_calls > 0
        if compiled and self.numpy_steps:
            return "compiled+numpy"
        return "compiled" if compiled else "numpy"


_STATE: ContextVar[Usage | None] = ContextVar("toptrack_jit_usage", default=None)
"""The innermost :func:`implementation` block's usage (``None`` outside any: compiled)."""


@contextmanager
def implementation(compiled: bool = True, budget: int | None = None) -> Iterator[Usage]:
    """Inside the block the compiled kernel is used only if ``compiled``; with ``budget``,
    the ``budget + 1``-th numpy step raises :class:`BudgetExceeded`.  Yields the step counts.

    ``TOPTRACK_NO_JIT`` is read once a block, at the first :func:`jit_enabled` inside it:
    setting it within a block takes effect at the next block (each ``solve`` opens its own)."""
    usage = Usage(compiled=compiled, budget=budget)
    token = _STATE.set(usage)
    try:
        yield usage
    finally:
        _STATE.reset(token)


def jit_enabled() -> bool:
    """Whether the compiled kernel is used here: allowed by :func:`implementation`,
    ``TOPTRACK_NO_JIT`` unset (or ``0``), and numba importable (imported by this check).
    Inside an :func:`implementation` block the answer is that of its first call."""
    usage = _STATE.get()
    if usage is not None:
        if usage.enabled is None:
            usage.enabled = usage.compiled and _compiled_available()
        return usage.enabled
    return _compiled_available()


def _compiled_available() -> bool:
    """``TOPTRACK_NO_JIT`` unset (or ``0``) and numba importable (imported by this check)."""
    if _disabled_by_environment():
        return False
    have = _HAVE_NUMBA.get("kernel")
    if have is None:  # (imported once: the import statement costs µs a call)
        from . import kernel

        have = _HAVE_NUMBA["kernel"] = bool(kernel.HAVE_NUMBA)
    return have


_HAVE_NUMBA: dict[str, bool] = {}


def kernel_module() -> Any:
    """:mod:`toptrack.solver.kernel`, imported when first needed (it imports numba): the
    solver's modules take its functions from here, not by an import statement in each
    function (~1 µs a call, ~200 a solve)."""
    module = _MODULES.get("kernel")
    if module is None:
        from . import kernel as module

        _MODULES["kernel"] = module
    return module


_MODULES: dict[str, Any] = {}


def could_compile() -> bool:
    """Whether the compiled kernel could be used at all (numba installed, ``TOPTRACK_NO_JIT``
    unset), without importing numba."""
    return not _disabled_by_environment() and importlib.util.find_spec("numba") is not None


def _disabled_by_environment() -> bool:
    return os.environ.get("TOPTRACK_NO_JIT", "") not in ("", "0")


def note_compiled() -> None:
    """Count a use of compiled code other than a step."""
    usage = _STATE.get()
    if usage is not None:
        usage.compiled_calls += 1


def count_step(compiled: bool) -> None:
    """Count one accepted step of an extremal curve; a numpy step is charged against the
    budget, if there is one."""
    usage = _STATE.get()
    if usage is None:
        return
    if compiled:
        usage.compiled_steps += 1
        return
    usage.numpy_steps += 1
    if usage.budget is not None:
        usage.budget -= 1
        if usage.budget < 0:
            raise BudgetExceeded
