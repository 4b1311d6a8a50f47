"""Every kind of bad input gets a typed error naming the field and the value.

API: a subclass of ValueError (toptrack.InputError) with ``field``; CLI: one line on stderr,
exit code 2, no traceback, and no output file written.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Callable
from typing import Any

import pytest
import yaml

import toptrack
from toptrack.cli import main

BASE: dict[str, Any] = {
    "system": {
        "coordinates": ["q1", "q2"],
        "parameters": {"m": 1.0, "l": 1.0},
        "mass_matrix": [
            ["m*l**2*(3 + 2*cos(q2))", "m*l**2*(1 + cos(q2))"],
            ["m*l**2*(1 + cos(q2))", "m*l**2"],
        ],
        "potential": "0",
    },
    "path": {
        "constraints": ["l*(cos(q1) + cos(q1 + q2) + sin(q1) + sin(q1 + q2)) - 2*l"],
        "progress": "q1",
        "start": {"q": ["15.8279*pi/180", "86.4167*pi/180"]},
        "end": {"q": ["33.8038*pi/180", "75.5225*pi/180"]},
    },
    "limits": {"force": [3.0, 2.0]},
}


def edit(fn: Callable[[dict[str, Any]], None]) -> dict[str, Any]:
    data = copy.deepcopy(BASE)
    fn(data)
    return data


def _set(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    keys = path.split(".")

    def fn(d: dict[str, Any]) -> None:
        for k in keys[:-1]:
            d = d[k]
        d[keys[-1]] = value

    return fn


def _del(path: str) -> Callable[[dict[str, Any]], None]:
    keys = path.split(".")

    def fn(d: dict[str, Any]) -> None:
        for k in keys[:-1]:
            d = d[k]
        del d[keys[-1]]

    return fn


# σ(u) = 4u³ − 6u² + 2.5u, u = (q1 − q1⁰)/(q1¹ − q1⁰): rises to 0.318 at u = 0.296, falls,
# then rises to 0.5 at the end — it turns before reaching the end's value
_U = "((q1 - 0.27625)/0.31375)"
NON_MONOTONE = f"4*{_U}**3 - 6*{_U}**2 + 2.5*{_U}"

CASES: list[tuple[str, dict[str, Any], str, str]] = [
    # (id, data, field, message fragment)
    ("missing system", edit(_del("system")), "system", "missing required field"),
    ("missing start", edit(_del("path.start")), "path.start", "missing required field"),
    ("missing limits", edit(_del("limits")), "limits", "missing required field"),
    (
        "missing mass matrix",
        edit(_del("system.mass_matrix")),
        "system.mass_matrix",
        "missing required field",
    ),
    ("unknown key", edit(_set("path.strat", {"q": [0, 0]})), "path.strat", "unknown field"),
    ("unknown top key", edit(_set("limit", {})), "limit", "unknown field"),
    (
        "coordinates not a list",
        edit(_set("system.coordinates", "q1 q2")),
        "system.coordinates",
        "must be a list",
    ),
    (
        "bad coordinate name",
        edit(_set("system.coordinates", ["q1", "q 2"])),
        "system.coordinates[1]",
        "identifier",
    ),
    (
        "short matrix row",
        edit(_set("system.mass_matrix", [["1", "0"], ["0"]])),
        "system.mass_matrix",
        "2×2",
    ),
    (
        "malformed expression",
        edit(_set("system.mass_matrix", [["1 +", "0"], ["0", "1"]])),
        "system.mass_matrix[0][0]",
        "not a valid expression",
    ),
    (
        "unknown name",
        edit(_set("path.constraints", ["q1 + q3"])),
        "path.constraints[0]",
        "unknown name 'q3'",
    ),
    (
        "constraint count",
        edit(_set("path.constraints", ["q1 - 0.3", "q2 - 1"])),
        "path.constraints",
        "needs exactly n−1 = 1",
    ),
    (
        "singular metric",
        edit(_set("system.mass_matrix", [["1", "1"], ["1", "1"]])),
        "system.mass_matrix",
        "singular or not positive definite",
    ),
    (
        "indefinite metric",
        edit(_set("system.mass_matrix", [["cos(q2) - 0.5", "0"], ["0", "1"]])),
        "system.mass_matrix",
        "not positive definite",
    ),
    (
        "non-symmetric metric",
        edit(_set("system.mass_matrix", [["1", "0.5"], ["0", "1"]])),
        "system.mass_matrix[0][1]",
        "symmetric",
    ),
    ("zero limit", edit(_set("limits.force", [3.0, 0.0])), "limits.force[1]", "must be > 0"),
    ("negative limit", edit(_set("limits.force", [-3.0, 2.0])), "limits.force[0]", "must be > 0"),
    ("limit count", edit(_set("limits.force", [3.0])), "limits.force", "needs 2 values"),
    ("limit not a list", edit(_set("limits.force", "3, 2")), "limits.force", "list of numbers"),
    (
        "limit not a number",
        edit(_set("limits.force", [3.0, "two"])),
        "limits.force[1]",
        "unknown name 'two'",
    ),
    ("bool limit", edit(_set("limits.force", [3.0, True])), "limits.force[1]", "expected a number"),
    (
        "start off the path",
        edit(_set("path.start.q", ["15.8279*pi/180", "80*pi/180"])),
        "path.start.q",
        "is not on the path",
    ),
    ("end off the path", edit(_set("path.end.q", [0.5, 0.5])), "path.end.q", "is not on the path"),
    (
        "wrong q length",
        edit(_set("path.start.q", [0.1, 0.2, 0.3])),
        "path.start.q",
        "must have 2 values",
    ),
    (
        "IK out of reach",
        edit(_set("path.end", {"progress": 2.5, "guess": [1.4, 0.5]})),
        "path.end",
        "inverse kinematics",
    ),
    (
        "IK without guess",
        edit(_set("path.end", {"progress": 0.5})),
        "path.end.guess",
        "needs a starting guess",
    ),
    (
        "both q and progress",
        edit(_set("path.end", {"q": [0.5, 1.3], "progress": 0.5})),
        "path.end",
        "either q",
    ),
    (
        "non-monotone progress",
        edit(_set("path.progress", NON_MONOTONE)),
        "path.progress",
        "monotone",
    ),
    (
        "constant progress",
        edit(_set("path.progress", "l")),
        "path.progress",
        "does not depend on the coordinates",
    ),
    (
        "same end as start",
        edit(_set("path.end", copy.deepcopy(BASE["path"]["start"]))),
        "path.end",
        "coincides with the start",
    ),
]


@pytest.mark.parametrize(
    ("data", "field", "fragment"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_api_raises_a_typed_error_naming_the_field(
    data: dict[str, Any], field: str, fragment: str
) -> None:
    with pytest.raises(toptrack.InputError) as info:
        toptrack.loads(yaml.safe_dump(data))
    err = info.value
    assert isinstance(err, ValueError)
    assert err.field == field, str(err)
    assert fragment in str(err)
    assert "\n" not in str(err)
    assert str(err).startswith(field)


@pytest.mark.parametrize(
    ("data", "field", "fragment"), [c[1:] for c in CASES[::3]], ids=[c[0] for c in CASES[::3]]
)
def test_cli_prints_one_line_and_exits_2(tmp_path, capsys, data, field, fragment) -> None:  # type: ignore[no-untyped-def]
    problem = tmp_path / "p.yaml"
    problem.write_text(yaml.safe_dump(data))
    out_csv = tmp_path / "out.csv"
    code = main(["solve", str(problem), "--csv", str(out_csv)])
    captured = capsys.readouterr()
    assert code == 2
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(f"toptrack: error: {field}")
    assert fragment in lines[0]
    assert not out_csv.exists()
    assert os.listdir(tmp_path) == ["p.yaml"]


def test_duplicate_keys_are_rejected() -> None:
    text = yaml.safe_dump(BASE) + "limits: {force: [1.0, 1.0]}\n"
    with pytest.raises(toptrack.SchemaError, match="duplicate key 'limits'"):
        toptrack.loads(text)


def test_yaml_syntax_error_names_the_line(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    problem = tmp_path / "bad.yaml"
    problem.write_text("system:\n  coordinates: [q1, q2\nlimits: {}\n")
    assert main(["solve", str(problem)]) == 2
    err = capsys.readouterr().err
    assert "not valid YAML at line" in err and len(err.strip().splitlines()) == 1


def test_missing_file_and_bad_options(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["solve", str(tmp_path / "nope.yaml")]) == 2
    assert "no such problem file" in capsys.readouterr().err
    good = tmp_path / "good.yaml"
    good.write_text(yaml.safe_dump(BASE))
    assert main(["solve", str(good), "--csv", str(tmp_path / "x.csv"), "--rate", "-5"]) == 2
    assert "--rate: must be a positive number" in capsys.readouterr().err
    assert main(["solve", str(good), "--csv", str(tmp_path / "missing" / "x.csv")]) == 2
    assert "directory does not exist" in capsys.readouterr().err
    assert main(["solve", str(good), "--rtol", "0.5"]) == 2
    assert "rtol: must be a number in" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main(["solve", str(good), "--method", "euler"])
    assert info.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_api_arguments_are_validated(paper_problems) -> None:  # type: ignore[no-untyped-def]
    problem = paper_problems["a"]
    with pytest.raises(toptrack.InputError, match="rtol"):
        toptrack.solve(problem, rtol=0)
    with pytest.raises(toptrack.InputError, match="method"):
        toptrack.solve(problem, method="rk4")
    with pytest.raises(toptrack.InputError, match="problem"):
        toptrack.solve("examples/paper_case_a.yaml")  # type: ignore[arg-type]
    sol = toptrack.solve(problem, verify=False)
    for rate in (0, -1.0, float("nan"), "100"):
        with pytest.raises(toptrack.InputError, match="rate"):
            sol.sample(rate)  # type: ignore[arg-type]
