"""The on-disk cache of loaded problem files (toptrack.io.cache, used by ``toptrack solve``).

What must hold: a cached problem is the parsed one (bitwise the same solution), loading it
needs no sympy, any change of the file is a miss, a bad entry or an unwritable directory only
means no caching, and files that fail to load or use a robot model are never stored.
"""

from __future__ import annotations

import os
import pickle
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import toptrack
from conftest import EXAMPLES
from toptrack.errors import SchemaError
from toptrack.io import cache, problem_file
from toptrack.io.problem_file import load

CASE_A = os.path.join(EXAMPLES, "paper_case_a.yaml")
DRIVES = os.path.join(EXAMPLES, "paper_dc_drives_current.yaml")


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):  # type: ignore[no-untyped-def]
    folder = tmp_path / "cache"
    monkeypatch.setenv("TOPTRACK_CACHE_DIR", str(folder))
    return folder


def _copy(example: str, folder) -> str:  # type: ignore[no-untyped-def]
    target = folder / os.path.basename(example)
    shutil.copy(example, target)
    return str(target)


def _entries(folder) -> list[str]:  # type: ignore[no-untyped-def]
    problems = folder / "problems"
    return sorted(os.listdir(problems)) if problems.is_dir() else []


@pytest.mark.parametrize("example", [CASE_A, DRIVES])
def test_a_cached_problem_solves_bitwise_like_the_parsed_one(  # type: ignore[no-untyped-def]
    example, cache_dir, monkeypatch
) -> None:
    """The second load comes from the entry (parsing is made to fail), and its solution is
    bitwise the solution of a fresh parse: same t1, same samples, same verification."""
    fresh = load(example)
    first = load(example, cache=True)
    assert len(_entries(cache_dir)) == 1

    def no_parsing(*args, **kwargs):  # type: ignore[no-untyped-def]
        raise AssertionError("parsed although cached")

    monkeypatch.setattr(problem_file, "problem_from_dict", no_parsing)
    again = load(example, cache=True)
    assert again is not first and type(again.system) is type(fresh.system)
    a, b = toptrack.solve(fresh, jit="off"), toptrack.solve(again, jit="off")
    assert a.status == b.status == "optimal"
    assert a.trajectory.duration == b.trajectory.duration
    t = np.linspace(0.0, a.trajectory.duration, 301)
    sa, sb = a.trajectory.evaluate(t), b.trajectory.evaluate(t)
    for name in ("q", "qd", "qdd", "force", "voltage", "current"):
        assert np.array_equal(getattr(sa, name), getattr(sb, name)), name
    da, db = a.to_dict(), b.to_dict()
    for key in ("duration", "events", "switch_points", "verification"):
        assert da.get(key) == db.get(key), key


def test_loading_an_entry_does_not_import_sympy(cache_dir) -> None:  # type: ignore[no-untyped-def]
    """In a new process, a warm load (and the solve) runs without sympy; the first one parses
    with it.  This is what takes ``toptrack solve`` on the paper's example from ~1 s to ~0.35 s."""
    script = textwrap.dedent(
        f"""
        import sys
        from toptrack.io.problem_file import load
        import toptrack
        problem = load({CASE_A!r}, cache=True)
        status = toptrack.solve(problem, jit="off").status
        print(status, "sympy" in sys.modules)
        """
    )
    env = {**os.environ, "TOPTRACK_CACHE_DIR": str(cache_dir)}
    runs = [
        subprocess.run(
            [sys.executable, "-c", script],
            check=False,
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )
        for _ in range(2)
    ]
    assert [r.stdout.split() for r in runs] == [["optimal", "True"], ["optimal", "False"]], [
        r.stderr for r in runs
    ]


def test_any_change_of_the_file_is_a_new_entry(tmp_path, cache_dir) -> None:  # type: ignore[no-untyped-def]
    """Editing a limit gives a second entry and the edited problem (not the stored one)."""
    path = _copy(CASE_A, tmp_path)
    t_old = toptrack.solve(load(path, cache=True), jit="off").trajectory.duration
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    assert "force: [3.0, 2.0]" in text
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text.replace("force: [3.0, 2.0]", "force: [6.0, 4.0]"))
    problem = load(path, cache=True)
    assert len(_entries(cache_dir)) == 2
    assert np.array_equal(problem.limits[0].values, [6.0, 4.0])
    # doubling every torque of a system without potential divides the time by sqrt 2
    t_new = toptrack.solve(problem, jit="off").trajectory.duration
    assert t_new == pytest.approx(t_old / np.sqrt(2.0), rel=1e-9)


def test_a_corrupt_entry_is_ignored_and_replaced(tmp_path, cache_dir) -> None:  # type: ignore[no-untyped-def]
    path = _copy(CASE_A, tmp_path)
    load(path, cache=True)
    (name,) = _entries(cache_dir)
    entry = cache_dir / "problems" / name
    entry.write_bytes(b"not a pickle")
    problem = load(path, cache=True)
    assert problem.name == "paper_case_a"
    assert pickle.loads(entry.read_bytes()).name == "paper_case_a"  # rewritten


def test_an_unwritable_cache_only_means_no_caching(tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setenv("TOPTRACK_CACHE_DIR", str(blocker / "below"))  # cannot be created
    problem = load(CASE_A, cache=True)
    assert problem.name == "paper_case_a" and not (blocker / "below").exists()


def test_bad_files_and_robot_models_are_not_stored(tmp_path, cache_dir) -> None:  # type: ignore[no-untyped-def]
    bad = tmp_path / "bad.yaml"
    bad.write_text("system: {coordinates: [q]}\npath: {}\nlimits: {}\nextra: 1\n")
    for _ in range(2):  # the error each time, nothing stored
        with pytest.raises(SchemaError, match="extra"):
            load(str(bad), cache=True)
    assert _entries(cache_dir) == []
    robot = load(os.path.join(EXAMPLES, "ur5_line.yaml"), cache=True)
    assert robot.system.n == 6 and _entries(cache_dir) == []


def test_symbolic_parts_are_rebuilt_after_unpickling(arm) -> None:  # type: ignore[no-untyped-def]
    """A pickled TensorSystem / path drops its sympy expressions and parses them again on
    first use: the same expressions, the same derived Christoffel symbols."""
    copy = pickle.loads(pickle.dumps(arm))
    assert "_symbolic" not in copy.__dict__
    assert copy.metric_expr == arm.metric_expr
    assert copy.christoffel_first_kind == arm.christoffel_first_kind
    assert copy.symbols == arm.symbols
    path = load(CASE_A).path
    equations = pickle.loads(pickle.dumps(path)).equations
    assert "_parsed" not in equations.__dict__
    assert equations.constraint_exprs == path.equations.constraint_exprs
    assert equations.progress_expr == path.equations.progress_expr


def test_the_cli_uses_the_cache_unless_told_not_to(tmp_path, cache_dir, capsys) -> None:  # type: ignore[no-untyped-def]
    from toptrack.cli import main

    path = _copy(CASE_A, tmp_path)
    assert main(["solve", path, "--no-simulate", "--no-cache"]) == 0
    assert _entries(cache_dir) == []
    assert main(["solve", path, "--no-simulate"]) == 0
    assert len(_entries(cache_dir)) == 1
    out = capsys.readouterr().out
    assert out.count("status: optimal") == 2


def test_the_key_covers_the_code(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Another fingerprint of toptrack's source gives another entry for the same file."""
    content = b"name: x\n"
    one = cache.entry_path(content, "/p.yaml")
    monkeypatch.setattr(cache, "_code_fingerprint", lambda: b"other code")
    assert cache.entry_path(content, "/p.yaml") != one
    monkeypatch.undo()
    assert cache.entry_path(content, "/p.yaml") == one
    assert cache.entry_path(content, "/q.yaml") != one
    assert cache.entry_path(content + b" ", "/p.yaml") != one
