"""The committed sweep tables are what this code computes (docs/results/, every column but times).

Each sweep of docs/make_results.py is run again into a temporary folder with the same
settings and its CSV tables compared cell by cell with the committed ones: a change of
the code that changes a result and was committed without regenerating fails here.
Solve times are left out (they are the machine's, not the code's), and numbers are
equal when they agree to 1e-5 relative or are both below 1e-15 (the noise of a
converged J1 [m^2], J2 (machine epsilon: -2.2e-16, -4.4e-16) or penetration [m];
no column has a meaningful value below it): the same code on another CPU gives
J1 = 5.074341e-21 m^2 for 5.074342e-21 (the objects sweep's box, measured on an AMD
and an Intel CPU: BLAS and rounding), which is no result of the code.  The constrained
sweeps' rows converge through hundreds of IPOPT iterations, and on another machine
two of them were seen to take other iterations with the same code: regenerate the
results there (python docs/make_results.py --jobs 2 --force) and commit them.
"""

from __future__ import annotations

import csv
import importlib.util
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _make_results():
    spec = importlib.util.spec_from_file_location("make_results", REPO / "docs" / "make_results.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


#: numbers equal to this relative tolerance, or both below NOISE, are the same result
RELATIVE, NOISE = 1e-5, 1e-15


def same_cell(a: str, b: str) -> bool:
    """Whether two cells of a table hold the same result (module docstring)."""
    if a == b:
        return True
    try:
        x, y = float(a), float(b)
    except ValueError:
        return False
    big = max(abs(x), abs(y))
    return big <= NOISE or abs(x - y) <= RELATIVE * big


def test_cells_compare_numbers_to_their_noise_and_everything_else_exactly():
    assert same_cell("5.074342e-21", "5.074341e-21")
    assert same_cell("7.5e-24", "3.1e-25") and same_cell("-2.22e-16", "-4.44e-16")
    assert not same_cell("1.0e-12", "1.1e-12") and not same_cell("12", "13")
    assert not same_cell("yes", "no") and not same_cell("0.141", "0.142")


def _table(path: Path) -> tuple[list[str], list[list[str]]]:
    rows = list(csv.reader(path.open()))
    keep = [i for i, h in enumerate(rows[0]) if "time" not in h.lower()]
    return [rows[0][i] for i in keep], [[r[i] for i in keep] for r in rows[1:]]


@pytest.mark.parametrize("name", ["paper", "non_penetration", "objects"])
def test_the_committed_tables_are_what_the_code_computes(name, santello_csv, tmp_path):
    mr = _make_results()
    from pingrasp.study.sweep import make_tables

    rows = mr.sweep(name, tmp_path / "sweep", santello_csv, progress=False, save_results=False)
    make_tables(rows, tmp_path / "tables")
    committed = sorted((REPO / "docs" / "results" / name).glob("*.csv"))
    assert committed, f"no committed tables in docs/results/{name}"
    for path in committed:
        head, old = _table(path)
        new_head, new = _table(tmp_path / "tables" / path.name)
        assert new_head == head, path.name
        for line, (a, b) in enumerate(zip(old, new, strict=True), start=2):
            diff = [(h, x, y) for h, x, y in zip(head, a, b, strict=True) if not same_cell(x, y)]
            assert not diff, f"docs/results/{name}/{path.name} line {line}: {diff[:3]}"


def test_the_committed_hold_rows_are_what_the_code_computes(santello_csv, tmp_path):
    """The hold sweep (64 rows, minutes) on a subset: the tripod with n_z = 15 and the full
    model (converged from the scenario's start), and the power grasp with n_z = 15 (which
    does not converge from its scenario's start and converges from the sweep's first
    sampled start: the restarts), each line compared with the committed table's line of
    the same n_z."""
    mr = _make_results()
    from pingrasp.study.sweep import make_tables

    cfg = mr.SWEEPS["hold"]
    subsets = [(cfg["grasps"][:1], True, "tripod", ["15", "full"]),
               (cfg["grasps"][1:2], False, "power", ["15"])]  # fmt: skip
    for grasps, full, name, lines in subsets:
        rows = mr.sweep("hold", tmp_path / name, santello_csv, grasps=grasps, n_z_values=(15,),
                        include_full=full, progress=False, save_results=False)  # fmt: skip
        make_tables(rows, tmp_path / name / "tables")
        head, old = _table(REPO / "docs" / "results" / "hold" / f"{name}.csv")
        new_head, new = _table(tmp_path / name / "tables" / f"{name}.csv")
        assert new_head == head
        committed = {line[0]: line for line in old}
        assert [line[0] for line in new] == lines
        for line in new:
            diff = [
                (h, x, y)
                for h, x, y in zip(head, committed[line[0]], line, strict=True)
                if not same_cell(x, y)
            ]
            assert not diff, f"docs/results/hold/{name}.csv n_z {line[0]}: {diff[:3]}"
        if name == "power":  # the row is the restart's: the scenario's start does not converge
            assert rows[0].converged and rows[0].start == 0
