"""Pinocchio's recursive Newton–Euler algorithm for a batch of states in one call.

``pinocchio.rneaInParallel`` runs RNEA over the columns of ``(nq, N)`` matrices in C++: the
same algorithm on each column as ``pinocchio.rnea`` (bitwise the same torques,
``tests/test_urdf.py``), without a Python call and copy per state — ~1.1 µs a UR5 state
instead of ~2.7 µs (measured on the benchmark machine, 18,000 states).  Toptrack runs it on
one thread: results do not depend on the thread count, and a solver inside a planner should
not take every core.

Pinocchio sets OpenMP's thread count of the calling thread (``omp_set_num_threads``) on each
such call, which would leave every later OpenMP region of the process's thread on the same
runtime (other libraries linked to it) single-threaded.  The batch is therefore used only
where that setting can be read and put back — the OpenMP runtime Pinocchio reports through
its own ``omp_get_max_threads`` is found and shown to be the one set — and is restored after
every call; elsewhere :func:`rnea_columns` declines and the caller loops over the states.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["MIN_BATCH", "rnea_columns"]

FloatArray = NDArray[np.float64]

MIN_BATCH = 32
"""Fewest states worth a batch (a model pool is built per call: ~35 µs for the Panda)."""

_RUNTIME: dict[str, Any] = {}


def _openmp(pin: Any) -> Any:
    """The OpenMP runtime library Pinocchio uses (``None`` if it cannot be shown to be it)."""
    if "lib" in _RUNTIME:
        return _RUNTIME["lib"]
    lib = None
    if hasattr(pin, "rneaInParallel") and hasattr(pin, "omp_get_max_threads"):
        for name in ("libgomp.so.1", ctypes.util.find_library("gomp"), "libomp.dylib"):
            if not name:
                continue
            try:
                candidate = ctypes.CDLL(name)
                old = int(candidate.omp_get_max_threads())
                if old != int(pin.omp_get_max_threads()):
                    continue
                candidate.omp_set_num_threads(old + 1)  # Pinocchio must see this change
                seen = int(pin.omp_get_max_threads())
                candidate.omp_set_num_threads(old)
                if seen == old + 1 and int(pin.omp_get_max_threads()) == old:
                    lib = candidate
                    break
            except (OSError, AttributeError):
                continue
    _RUNTIME["lib"] = lib
    return lib


def rnea_columns(
    pin: Any, model: Any, q: FloatArray, v: FloatArray, a: FloatArray, out: FloatArray
) -> bool:
    """``out[:, i] = RNEA(q[:, i], v[:, i], a[:, i])`` for every column (``q``: ``(nq, N)``;
    ``v, a, out``: ``(nv, N)``, N·m or N), in one call on one thread; ``False`` (``out``
    untouched) where the batch is not available or not worth it (fewer than
    :data:`MIN_BATCH` columns)."""
    count = q.shape[1]
    if count < MIN_BATCH:
        return False
    lib = _openmp(pin)
    if lib is None:
        return False
    threads, dynamic = int(lib.omp_get_max_threads()), int(lib.omp_get_dynamic())
    try:
        pin.rneaInParallel(1, pin.ModelPool(model, 1), q, v, a, out)
    finally:
        lib.omp_set_num_threads(threads)
        lib.omp_set_dynamic(dynamic)
    return True
