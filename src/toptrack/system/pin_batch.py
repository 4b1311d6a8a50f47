"""Pinocchio's recursive Newton–Euler algorithm for a batch of states in one call.

``pinocchio.rneaInParallel`` runs RNEA over the columns of ``(nq, N)`` matrices in C++: the
same algorithm on each column as ``pinocchio.rnea`` (bitwise the same torques,
``tests/test_urdf.py``), without a Python call and copy per state — ~1.1 µs a UR5 state
instead of ~2.7 µs (measured on the benchmark machine, 18,000 states).  Toptrack runs it on
one thread: results do not depend on the thread count, and a solver inside a planner should
not take every core.

Pinocchio sets OpenMP's thread count and its dynamic adjustment for the calling thread
(``omp_set_num_threads``, ``omp_set_dynamic(0)``) on each such call, which would leave every
later OpenMP region of that thread on the same runtime (other libraries linked to it)
single-threaded.  The batch is therefore used only where both settings can be read and put
back: an OpenMP runtime *already loaded* in the process (never a second copy, which LLVM's
runtime refuses) that has the four functions and is shown to be the one Pinocchio reports
through its own ``omp_get_max_threads``; both are restored after every call.  Elsewhere
:func:`rnea_columns` declines and the caller loops over the states.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["MIN_BATCH", "rnea_columns"]

FloatArray = NDArray[np.float64]

MIN_BATCH = 32
"""Fewest states worth a batch (a model pool is built per call: ~35 µs for the Panda)."""

_RUNTIME: dict[str, Any] = {}

_FUNCTIONS = ("omp_get_max_threads", "omp_set_num_threads", "omp_get_dynamic", "omp_set_dynamic")


def _names() -> Iterator[str]:
    """Names the OpenMP runtime may be loaded under (GNU's, then LLVM's and Intel's)."""
    yield "libgomp.so.1"
    found = ctypes.util.find_library("gomp")  # (runs ldconfig: only if the name above fails)
    if found:
        yield found
    yield from ("libomp.so", "libomp.dylib", "libiomp5.so", "libgomp.1.dylib")


def _openmp(pin: Any) -> Any:
    """The OpenMP runtime library Pinocchio uses (``None`` if it cannot be shown to be it)."""
    if "lib" in _RUNTIME:
        return _RUNTIME["lib"]
    lib = None
    noload = getattr(os, "RTLD_NOLOAD", None)  # (only a library already in the process)
    if hasattr(pin, "rneaInParallel") and hasattr(pin, "omp_get_max_threads") and noload:
        for name in _names():
            try:
                candidate = ctypes.CDLL(name, mode=noload | os.RTLD_LOCAL)
                if not all(hasattr(candidate, f) for f in _FUNCTIONS):
                    continue
                old = int(candidate.omp_get_max_threads())
                if old != int(pin.omp_get_max_threads()):
                    continue
                try:
                    candidate.omp_set_num_threads(old + 1)  # Pinocchio must see this change
                    seen = int(pin.omp_get_max_threads())
                finally:
                    candidate.omp_set_num_threads(old)
                if seen == old + 1 and int(pin.omp_get_max_threads()) == old:
                    lib = candidate
                    break
            except OSError:  # (not loaded under that name)
                continue
    _RUNTIME["lib"] = lib
    return lib


def rnea_columns(
    pin: Any,
    model: Any,
    q: FloatArray,
    motions: Sequence[tuple[FloatArray, FloatArray, FloatArray]],
) -> bool:
    """For each ``(v, a, out)`` of ``motions``: ``out[:, i] = RNEA(q[:, i], v[:, i], a[:, i])``
    for every column (``q``: ``(nq, N)``; ``v, a, out``: ``(nv, N)``; N·m or N), in one call
    each on one thread; ``False`` (``out`` untouched) where the batch is not available or not
    worth it (fewer than :data:`MIN_BATCH` columns)."""
    if q.shape[1] < MIN_BATCH:
        return False
    lib = _openmp(pin)
    if lib is None:
        return False
    threads, dynamic = int(lib.omp_get_max_threads()), int(lib.omp_get_dynamic())
    pool = pin.ModelPool(model, 1)
    try:
        for v, a, out in motions:
            pin.rneaInParallel(1, pool, q, v, a, out)
    finally:
        lib.omp_set_num_threads(threads)
        lib.omp_set_dynamic(dynamic)
    return True
