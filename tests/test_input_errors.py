"""Bad input on the command line: one line ``pingrasp: error: ...`` (exit 2) before any work.

The battery of issue 14 for synergy files and scenarios, run as a user runs it
(``pingrasp solve``); the library's messages are tested in test_synergies.py and
test_scenario.py.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import scipy.io

from pingrasp.cli.main import main
from pingrasp.model.hand import resolve_hand_path

OBJECT = '[object]\ntype = "sphere"\nradius = 0.03\nposition = [0.0, 0.0, 0.0]\n'


def _error_line(capsys, argv, *fragments) -> str:
    t0 = time.perf_counter()
    code = main(argv)
    elapsed = time.perf_counter() - t0
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("pingrasp: error: "), err
    assert "Traceback" not in err
    for f in fragments:
        assert f in lines[0], err
    assert elapsed < 20, f"{elapsed:.1f} s before the error: it must come before the work"
    return lines[0]


def _garbage_mat_folder(tmp_path):
    folder = tmp_path / "syngrasp"
    folder.mkdir()
    (folder / "S_matrix.mat").write_bytes(b"garbage, not MATLAB")
    scipy.io.savemat(folder / "qm.mat", {"qm": np.zeros(20)})
    return folder


def _file(name: str, content: bytes):
    def make(folder):
        (folder / name).write_bytes(content)
        return folder / name

    return make


@pytest.mark.parametrize(
    "make, fragments",
    [
        (_file("s.mat", b"not matlab"), ["not a readable MATLAB"]),
        (_file("s.npz", b"PK\x03\x04xx"), ["not an .npz"]),
        (_garbage_mat_folder, ["S_matrix.mat", "not a readable MATLAB"]),
        (_file("h.csv", b"joint,pc1,pc2\na,1,0\nb,0,1\n"), ["header label 'pc1' where 'mean_rad'"]),
    ],
    ids=["fake-mat", "fake-npz", "garbage-folder", "csv-without-mean"],
)
def test_bad_synergy_files(capsys, tmp_path, make, fragments):
    path = make(tmp_path)
    _error_line(capsys, ["solve", "tripod", "--synergy-file", str(path)], str(path), *fragments)


def test_a_matrix_without_a_hand_joint(capsys, tmp_path):
    own = resolve_hand_path("hand").with_suffix(".synergies.csv").read_text().splitlines()
    p = tmp_path / "nineteen.csv"
    p.write_text("\n".join(line for line in own if not line.startswith("ring_dip,")) + "\n")
    _error_line(
        capsys, ["solve", "tripod", "--synergy-file", str(p)], "no row for hand joint(s) ring_dip"
    )


def test_duplicate_contacts(capsys, tmp_path):
    p = tmp_path / "dup.toml"
    p.write_text('[scenario]\ncontacts = ["thumb", "index", "index"]\n' + OBJECT)
    _error_line(capsys, ["solve", str(p)], str(p), "'index' is named twice")


def test_too_many_nodes(capsys):
    _error_line(capsys, ["solve", "tripod", "--nodes", "10000"], "nodes = 10000", "at most 200")


@pytest.mark.parametrize(
    "section, fragments",
    [
        ("[hold]\nmu = 0.0\n", ["[hold] mu must be > 0, got 0.0"]),
        ("[hold]\nmu = -0.5\n", ["[hold] mu must be > 0"]),
        ("[hold]\nmass = 0.0\n", ["[hold] mass must be > 0, got 0.0"]),
        ("[hold]\nedges = 2\n", ["[hold] edges must be a whole number in 3 ... 64"]),
        ("[hold]\nmass = 5.0\n", ["weight 50 N", "must be below max_force 10 N"]),
        ("[hold]\nfriction = 0.5\n", ["[hold]", "friction"]),
    ],
    ids=["mu-zero", "mu-negative", "zero-mass", "two-edges", "too-heavy", "unknown-key"],
)
def test_bad_hold_settings(capsys, tmp_path, section, fragments):
    p = tmp_path / "hold.toml"
    p.write_text('[scenario]\ngrasp = "hold"\nmodel = "full"\n' + OBJECT + section)
    _error_line(capsys, ["solve", str(p)], str(p), *fragments)


def test_a_hold_contact_without_a_pad(capsys, tmp_path):
    p = tmp_path / "nopad.toml"
    p.write_text(
        '[scenario]\ngrasp = "hold"\nmodel = "full"\n'
        'contacts = ["thumb", "index", "thumb_metacarpal"]\n' + OBJECT
    )
    _error_line(capsys, ["solve", str(p)], "needs a pad for every contact link: thumb_metacarpal")


def test_hold_with_non_interpenetration_off(capsys, tmp_path):
    p = tmp_path / "off.toml"
    p.write_text('[scenario]\ngrasp = "hold"\nnon_penetration = "off"\n' + OBJECT)
    _error_line(capsys, ["solve", str(p)], "grasp 'hold'", "got 'off'")
