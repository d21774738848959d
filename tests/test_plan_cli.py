"""``pingrasp plan``: the summary, bad input (exit 2, one line), and a kill -9 midway resumed
with nothing lost and nothing recomputed."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pingrasp.cli.main import main
from pingrasp.study.plan.index import read_index

REPO = Path(__file__).resolve().parents[1]


def _env(santello) -> dict:
    env = dict(os.environ, PINGRASP_SYNERGIES=str(santello))
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH")) if p)
    return env


def test_a_plan_prints_its_summary(tmp_path, with_santello, capsys):
    assert main(["plan", "tripod", "--grasps", "2", "--out", str(tmp_path), "--seed", "3"]) == 0
    out = capsys.readouterr().out
    assert "tripod: 2 attempts (0 resumed)" in out and "converged/s" in out
    assert f"index: {tmp_path / 'index.csv'}" in out


def test_the_closing_nlp_flag_reaches_the_plan(tmp_path, with_santello, monkeypatch):
    """--closing-nlp and --compile are plan_many's closing_nlp and compile."""
    import pingrasp.study.plan as plan_package

    seen = {}

    def fake(files, grasps, seed, out, **kw):
        seen.update(kw)
        return []

    monkeypatch.setattr(plan_package, "plan_many", fake)
    assert main(["plan", "tripod", "--grasps", "2", "--out", str(tmp_path), "--closing-nlp"]) == 0
    assert seen["closing_nlp"] is True and seen["compile"] is False
    assert main(["plan", "tripod", "--grasps", "2", "--out", str(tmp_path), "--compile"]) == 0
    assert seen["closing_nlp"] is False and seen["compile"] is True


@pytest.mark.parametrize(
    "args, message",
    [
        (["tripod", "--grasps", "0"], "--grasps: expected a whole number >= 1, got 0"),
        (["tripod", "--grasps", "-3"], "--grasps: expected a whole number >= 1"),
        (["no_such_thing", "--grasps", "2"], "no_such_thing: no such scenario"),
        (["EMPTY", "--grasps", "2"], "the scenario folder holds no .toml scenario file"),
        (["tripod", "--grasps", "2", "--seed", "-1"], "--seed: expected a whole number >= 0"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, message):
    (tmp_path / "empty").mkdir()
    args = [str(tmp_path / "empty") if a == "EMPTY" else a for a in args]
    assert main(["plan", *args, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.count("\n") == 1


def test_an_output_folder_owned_by_a_running_plan_is_refused(tmp_path, santello_csv, capsys):
    holder = subprocess.Popen([sys.executable, "-c", (
        "import time; from pingrasp.study.sweep.lock import sweep_lock\n"
        f"with sweep_lock({str(tmp_path)!r}):\n    print('held', flush=True); time.sleep(60)"
    )], stdout=subprocess.PIPE, text=True, env=_env(santello_csv))  # fmt: skip
    try:
        assert holder.stdout.readline().strip() == "held"
        assert main(["plan", "tripod", "--grasps", "2", "--out", str(tmp_path)]) == 2
        assert "another plan or sweep is running in this folder" in capsys.readouterr().err
    finally:
        holder.kill()
        holder.wait()


def _rows(out: Path) -> dict:
    return {r["id"]: r for r in read_index(out)}


def test_kill_9_midway_then_resume_loses_nothing_and_recomputes_nothing(tmp_path, santello_csv):
    k, out = 8, tmp_path / "plan"
    cmd = [sys.executable, "-m", "pingrasp", "plan", "tripod", "--grasps", str(k), "--out",
           str(out), "--gallery", "0", "--seed", "4"]  # fmt: skip
    proc = subprocess.Popen(cmd, env=_env(santello_csv), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)  # fmt: skip
    t0 = time.monotonic()
    while len(_rows(out)) < 2 and proc.poll() is None and time.monotonic() - t0 < 120:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = _rows(out)
    assert 2 <= len(before) < k, "the plan ended before it could be killed midway"
    done = subprocess.run(cmd, env=_env(santello_csv), capture_output=True, text=True,
                          timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert f"{len(before)} resumed" in done.stdout
    after = _rows(out)
    assert sorted(after) == [f"tripod-{i:05d}" for i in range(k)]  # nothing lost
    ranking = ("kept", "rank", "duplicate_of")
    for rid, row in before.items():  # nothing recomputed: the same row, its time included
        assert {c: v for c, v in row.items() if c not in ranking} == {
            c: v for c, v in after[rid].items() if c not in ranking
        }
    grasps = sorted(p.stem for p in (out / "grasps").glob("*.json"))
    assert grasps == sorted(after) and not list(out.glob("**/*.tmp*"))


def test_help_names_the_options_and_exit_codes(capsys):
    assert main(["plan", "--help"]) == 0
    out = capsys.readouterr().out
    for text in ("--grasps K", "--seed S", "--jobs J", "--simulate", "--gallery M", "Exit codes"):
        assert text in out
