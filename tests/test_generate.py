"""The committed URDFs are the output of urdf/generate.py (no hand edits, no stale files)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

URDF_DIR = Path(__file__).resolve().parents[1] / "urdf"


@pytest.fixture(scope="module")
def generate():
    spec = importlib.util.spec_from_file_location(
        "pingrasp_urdf_generate", URDF_DIR / "generate.py"
    )
    module = importlib.util.module_from_spec(spec)
    # dataclasses resolve their module through sys.modules while the class is built
    sys.modules[spec.name] = module
    try:
        spec.loader.exec_module(module)
    finally:
        del sys.modules[spec.name]
    return module


def test_outputs_are_the_two_hands(generate):
    assert sorted(generate.generate()) == ["hand.urdf", "paradigmatic.urdf"]


@pytest.mark.parametrize("name", ["hand.urdf", "paradigmatic.urdf"])
def test_committed_urdf_is_generated(generate, name):
    committed = (URDF_DIR / name).read_text()
    assert committed == generate.generate()[name], (
        f"urdf/{name} differs from the output of urdf/generate.py; run python urdf/generate.py"
    )


def test_generation_is_deterministic(generate):
    assert generate.generate() == generate.generate()


def test_check_mode_passes(generate, capsys):
    assert generate.main(["--check"]) == 0
    assert "out of date" not in capsys.readouterr().out
