"""ruff (lint + format) and mypy must pass: part of the test suite so CI enforces them."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from conftest import ROOT


def _tool(name: str) -> list[str]:
    exe = shutil.which(name, path=f"{sys.prefix}/bin") or shutil.which(name)
    if exe is None:
        pytest.fail(f"{name} is not installed (pip install -e '.[test]')")
    return [exe]


@pytest.mark.slow
def test_ruff_check() -> None:
    res = subprocess.run(
        [*_tool("ruff"), "check", "src", "tests", "benchmarks"],
        cwd=ROOT,
        check=False,
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stdout + res.stderr


@pytest.mark.slow
def test_ruff_format() -> None:
    res = subprocess.run(
        [*_tool("ruff"), "format", "--check", "src", "tests", "benchmarks"],
        cwd=ROOT,
        check=False,
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stdout + res.stderr


@pytest.mark.slow
def test_mypy() -> None:
    res = subprocess.run([*_tool("mypy")], cwd=ROOT, check=False, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
