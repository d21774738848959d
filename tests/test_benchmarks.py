"""The benchmark command runs on a tiny configuration and writes its table and CSV.

No timed assertions: the numbers of ``--quick`` mean nothing, only the machinery is checked.
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SECTIONS = (
    "Machine and versions",
    "Targets",
    "Where the time goes",
    "Build and solve, N = 10",
    "Growth with N",
    "Price of the full model",
    "Kinematics",
    "Peer: SciPy SLSQP",
    "Sweep of Tables 1 and 2",
    "Optimisations",
    "Ablations",
)


def test_quick_benchmark_writes_its_table_and_csv(tmp_path):
    out = tmp_path / "bench" / "benchmarks.md"
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")])
    proc = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "run.py"), "--quick", "--out", str(out)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    text = out.read_text()
    headings = [line[3:] for line in text.splitlines() if line.startswith("## ")]
    assert headings == list(SECTIONS)
    assert "CPU: " in text and "pingrasp commit " in text and "casadi " in text
    assert "--quick" in text
    # the targets table states a verdict for every target; the full/synergy price is reported
    targets = text.split("## Targets")[1].split("\n## ")[0]
    rows = [r for r in targets.splitlines() if r.startswith("| ") and "---" not in r][1:]
    assert len(rows) >= 6
    verdicts = [r.split(" | ")[2] for r in rows]
    assert all(v in ("PASS", "FAIL", "n/a", "reported") for v in verdicts), rows
    assert [r for r in rows if "price of the full model" in r][0].split(" | ")[2] == "reported"

    with (out.with_suffix(".csv")).open() as f:
        records = list(csv.DictReader(f))
    assert records and set(records[0]) == {
        "section", "case", "metric", "unit", "median", "min", "q1", "q3", "iqr", "n", "note",
    }  # fmt: skip
    sections = {r["section"] for r in records}
    for s in SECTIONS[1:]:
        if s != "Sweep of Tables 1 and 2":  # not run with --quick
            assert s in sections, s
    timed = [r for r in records if r["unit"] == "s" and r["n"] not in ("", "1")]
    assert timed and all(float(r["min"]) <= float(r["median"]) for r in timed)
