"""Output files, written atomically: a failed run never leaves a partial file behind."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from typing import IO, Any

import numpy as np

from ..errors import InputError
from ..trajectory import Samples

__all__ = ["check_writable", "write_atomic", "write_csv"]


def check_writable(path: str, field: str) -> str:
    """Fail early (before solving) if ``path`` cannot be created."""
    if not path:
        raise InputError(field, "needs a file name", path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InputError(field, "its directory does not exist", path)
    if os.path.isdir(path):
        raise InputError(field, "is a directory", path)
    if not os.access(folder, os.W_OK):
        raise InputError(field, "its directory is not writable", path)
    return path


def write_atomic(path: str, write: Callable[[IO[Any]], None], *, binary: bool = False) -> None:
    """Write through a temporary file in the same directory, then rename it into place."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".toptrack-", suffix=".tmp", dir=folder)
    try:
        with (
            os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", newline="", encoding="utf-8")
        ) as fh:
            write(fh)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_csv(path: str, samples: Samples) -> None:
    """``t, q…, q̇…, q̈…, Q…`` with a header row, full double precision."""
    header, table = samples.columns()

    def write(fh: IO[Any]) -> None:
        fh.write(",".join(header) + "\n")
        np.savetxt(fh, table, delimiter=",", fmt="%.17g")

    write_atomic(path, write)
