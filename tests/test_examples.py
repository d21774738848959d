"""Every script in examples/ runs (with the synergy matrix when it is here, and without it)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples"
SANTELLO = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "santello_synergies.csv"

# script -> (extra arguments, a line its output must hold); the sweep stays tiny
CASES = {
    "tripod_sphere.py": (["{tmp}/tripod.html"], r"^converged: True  J1 = \S+ m\^2  J2 = \S+$"),
    "prismatic_cylinder.py": ([], r"^converged: True \("),
    "synergy_sweep.py": (["2"], r"^\s+(2|full) \|\s+\S+ \|.*\| yes$"),
    "paradigmatic_hand.py": ([], r"^converged: True \("),
    "custom_object.py": ([], r"^NLPs built for 4 objects: 1 "),
}


def run(script: str, args: list[str], tmp_path: Path, matrix: bool) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")])
    env.pop("PINGRASP_SYNERGIES", None)
    if matrix and SANTELLO.is_file():
        env["PINGRASP_SYNERGIES"] = str(SANTELLO)
    return subprocess.run(
        [sys.executable, str(EXAMPLES / script), *(a.format(tmp=tmp_path) for a in args)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_every_example_is_tested():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(CASES)


@pytest.mark.parametrize("script", sorted(CASES))
def test_example_runs(script, tmp_path):
    args, expected = CASES[script]
    proc = run(script, args, tmp_path, matrix=True)
    assert proc.returncode == 0, proc.stderr
    assert re.search(expected, proc.stdout, re.M), proc.stdout
    if script != "synergy_sweep.py":
        # with Santello's matrix or, without it, the hand's shipped default basis
        assert "model: synergy" in proc.stdout, proc.stdout


def test_example_without_the_matrix_runs_on_the_default_basis(tmp_path):
    proc = run("tripod_sphere.py", ["{tmp}/tripod.html"], tmp_path, matrix=False)
    assert proc.returncode == 0, proc.stderr
    assert "model: synergy" in proc.stdout
    assert re.search(CASES["tripod_sphere.py"][1], proc.stdout, re.M), proc.stdout
