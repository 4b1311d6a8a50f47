"""An on-disk cache of loaded problem files (used by ``toptrack solve``).

Loading a problem file whose system and path are given by equations parses them and derives
the dynamics and the path's derivatives symbolically (sympy), then generates numpy code: about
0.4 s with sympy's import, half the start-up of ``toptrack solve`` on the seed paper's example.
The CLI stores the loaded :class:`~toptrack.problem.Problem` pickled — the generated functions
as their source, no sympy objects (:class:`~toptrack.generated.GeneratedFunction`,
:class:`~toptrack.system.tensor.TensorSystem`) — under a key made of

* the file's bytes and absolute path (relative names in it are resolved against it),
* the source of the installed toptrack package, Python's and numpy's versions,

so any edit of the file or of toptrack is a new key.  A later run on the same file loads the
entry in about a millisecond without importing sympy; the problem is bitwise the one parsed.

Problems with a robot model (``urdf:`` / ``robot:``) are not cached: their model file is not
part of the key, and they do not use sympy.

The directory is ``$TOPTRACK_CACHE_DIR``, else ``$XDG_CACHE_HOME/toptrack``, else
``~/.cache/toptrack``; delete it at any time.  Entries are written atomically; one that cannot
be read (corrupt, or written by another build) is ignored and replaced, and a directory that
cannot be written only means no caching.  The entries are pickles, which run code when loaded:
like Python's own ``__pycache__``, the directory must be writable only by you.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import pickle
import sys
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["cache_directory", "entry_path", "read_entry", "write_entry"]

_FORMAT = b"toptrack problem cache 1"


def cache_directory() -> Path:
    """Where the entries go (see the module docstring)."""
    explicit = os.environ.get("TOPTRACK_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "toptrack"


@functools.cache
def _code_fingerprint() -> bytes:
    """A digest of toptrack's own source files (any change of the code is a new key)."""
    import numpy as np

    root = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256()
    digest.update(sys.version.encode())
    digest.update(np.__version__.encode())
    for file in sorted(root.rglob("*.py")):
        digest.update(str(file.relative_to(root)).encode())
        digest.update(file.read_bytes())
    return digest.digest()


def entry_path(content: bytes, source: str) -> Path:
    """The cache file for a problem file with these bytes at this (absolute) path."""
    digest = hashlib.sha256(_FORMAT)
    digest.update(_code_fingerprint())
    digest.update(os.path.abspath(source).encode())
    digest.update(b"\0")
    digest.update(content)
    return cache_directory() / "problems" / f"{digest.hexdigest()}.pickle"


def read_entry(entry: Path) -> Any | None:
    """The cached object, or ``None`` when there is no usable entry."""
    try:
        data = entry.read_bytes()
    except OSError:
        return None
    try:
        return pickle.loads(data)
    except Exception:  # a corrupt or foreign entry (any error of unpickling): not a hit
        return None


def write_entry(entry: Path, value: Any) -> bool:
    """Store ``value`` atomically; ``False`` (and nothing written) if it cannot be pickled or
    the directory cannot be written."""
    try:
        data = pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError):
        return False
    try:
        entry.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=entry.parent, prefix=".tmp-", suffix=".pickle")
    except OSError:
        return False
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, entry)
    except OSError:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        return False
    return True
