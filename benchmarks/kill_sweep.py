"""Kill a sweep at random moments, resume it, and check that nothing is lost, doubled or left.

    python benchmarks/kill_sweep.py [--kills 10] [--jobs 1 2] [--seed 0] [--nodes 10]
                                    [--non-penetration final] [--n-z 15 14 ... 1]
                                    [--startup 3] [--out FOLDER]

The sweep is ``pingrasp sweep`` of the tripod grasp (a copy of scenarios/tripod.toml with
``--nodes`` nodes and ``--non-penetration``, by default "final", whose rows take about a
second), ``--n-z`` and the full model, both objectives (32 rows by default). First one
uninterrupted run (``--jobs 1``), the reference; then, per ``--jobs`` value, a fresh folder
in which the sweep is started ``--kills`` times and killed with SIGKILL (the sweep's own
process only) after a random time between 0.3 s and the start-up time plus 80 % of the time
the rows still to do took in the reference (so that most kills land while rows are solved),
then resumed to the end. After every kill: no process of the sweep's session may be left
after 10 s (the workers and multiprocessing's resource tracker die with their parent). At
the end: every row exactly once (one file per row, no other file), each identical to the
reference's but for times, pids and the finishing date; no temporary file left in the
sweep's folders and no pool folder of a killed sweep left in the temporary directory. Prints
one line per kill and a verdict; exit 1 when a check fails. Linux only (it reads /proc).

The helpers (:func:`session_processes`, :func:`wait_gone`, :func:`comparable`, ...) are
used by tests/test_sweep_interrupt.py as well.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: the names of atomic_write's temporary files (and of the older mkstemp ones)
TEMPORARY = re.compile(r"(^\..+\.\d+\.[0-9a-f]{12}\.tmp$)|(\.tmp$)|(\.tmp\.)")
#: row keys that differ between two runs of the same row: times, pids, dates
VOLATILE = ("time", "pid", "finished", "date")


def scenario_file(folder: Path, nodes: int, non_penetration: str = "off") -> Path:
    """scenarios/tripod.toml with ``nodes`` nodes and ``non_penetration``, into ``folder``."""
    text = (REPO / "scenarios" / "tripod.toml").read_text(encoding="utf-8")
    text, n = re.subn(r"(?m)^nodes = \d+$", f"nodes = {int(nodes)}", text)
    text, m = re.subn(r'(?m)^non_penetration = "\w+"$', f'non_penetration = "{non_penetration}"',
                      text)  # fmt: skip
    assert n == m == 1, "scenarios/tripod.toml has no 'nodes = N' or 'non_penetration' line"
    path = folder / f"tripod_{nodes}_nodes_{non_penetration}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def sweep_command(scenario: Path, out: Path, jobs: int, n_z) -> list[str]:
    """``python -m pingrasp sweep`` of ``scenario`` into ``out``."""
    return [sys.executable, "-m", "pingrasp", "sweep", "--grasps", str(scenario), "--out",
            str(out), "--jobs", str(jobs), "--n-z", *[str(k) for k in n_z]]  # fmt: skip


def environment() -> dict:
    """This environment, with the repository first on PYTHONPATH (for ``-m pingrasp``)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH")) if p)
    return env


def start(cmd: list[str], log: Path) -> subprocess.Popen:
    """Start ``cmd`` in a session of its own (its pid is the session's id), output to ``log``."""
    with open(log, "ab") as fh:
        return subprocess.Popen(cmd, cwd=REPO, env=environment(), stdout=fh,
                                stderr=subprocess.STDOUT, start_new_session=True)  # fmt: skip


def session_processes(sid: int) -> list[int]:
    """The live processes (not zombies) of session ``sid``."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()  # state, ppid, pgrp, session, ...
        if int(fields[3]) == sid and fields[0] not in ("Z", "X"):
            out.append(int(d.name))
    return out


def wait_gone(sid: int, timeout: float = 10.0) -> float | None:
    """Seconds until no process of session ``sid`` is left, or None after ``timeout``."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if not session_processes(sid):
            return time.monotonic() - t0
        time.sleep(0.05)
    return None


def kill_session(sid: int) -> None:
    """SIGKILL whatever is left of a session (clean-up after a failed check)."""
    for pid in session_processes(sid):
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass


def temporaries(out: Path) -> list[Path]:
    """Temporary files in a sweep's folders (out, out/rows, out/results)."""
    found = []
    for folder in (out, out / "rows", out / "results"):
        if folder.is_dir():
            found += [p for p in folder.iterdir() if TEMPORARY.search(p.name)]
    return sorted(found)


def pool_folders(pids) -> list[Path]:
    """The pool marker folders in the temporary directory of these (killed) processes."""
    tmp = Path(tempfile.gettempdir())
    return sorted(d for pid in pids for d in tmp.glob(f"pingrasp-pool-{pid}-*"))


def comparable(value):
    """A row's content without what differs between runs (times, pids, dates)."""
    if isinstance(value, dict):
        return {k: comparable(v) for k, v in value.items()
                if not any(w in k.lower() for w in VOLATILE)}  # fmt: skip
    if isinstance(value, list):
        return [comparable(v) for v in value]
    return value


def rows_of(out: Path) -> dict[str, dict]:
    """The row files of a sweep folder, by file name."""
    files = sorted((out / "rows").glob("*.json")) if (out / "rows").is_dir() else []
    return {p.name: json.loads(p.read_text()) for p in files if not p.name.startswith(".")}


def differences(reference: dict[str, dict], rows: dict[str, dict]) -> list[str]:
    """What differs between two sweeps' rows (empty: the same rows, each once, equal)."""
    out = []
    if sorted(rows) != sorted(reference):
        out.append(f"row files differ: {sorted(set(rows) ^ set(reference))}")
    for name in sorted(set(rows) & set(reference)):
        a, b = comparable(reference[name]), comparable(rows[name])
        if a != b:
            keys = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
            out.append(f"{name}: differs in {keys}")
        if rows[name].get("key") + ".json" != name or rows[name].get("status") == "error":
            out.append(f"{name}: key {rows[name].get('key')}, status {rows[name].get('status')}")
    return out


def run_to_end(cmd: list[str], log: Path, timeout: float = 900) -> tuple[int, float]:
    """Run ``cmd`` to its end: (exit code, wall time [s])."""
    t0 = time.monotonic()
    proc = start(cmd, log)
    try:
        rc = proc.wait(timeout=timeout)
    finally:
        kill_session(proc.pid)
    return rc, time.monotonic() - t0


def killed_runs(cmd, out: Path, log: Path, kills: int, timing: tuple[float, float, int], rng):
    """Start and SIGKILL the sweep ``kills`` times; one dict per attempt.  ``timing``: the
    reference's wall time, start-up time [s] and rows."""
    wall, startup, total = timing
    report = []
    for k in range(kills):
        before = len(list((out / "rows").glob("*.json"))) if (out / "rows").is_dir() else 0
        proc = start(cmd, log)
        delay = rng.uniform(0.3, startup + 0.8 * (wall - startup) * (total - before) / total)
        try:
            rc = proc.wait(timeout=delay)  # finished before the kill
        except subprocess.TimeoutExpired:
            rc = None
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
        gone = wait_gone(proc.pid)
        after = len(list((out / "rows").glob("*.json")))
        if gone is None:
            kill_session(proc.pid)
        report.append(dict(kill=k + 1, pid=proc.pid, after_s=round(delay, 2), exit=rc,
                           rows_before=before, rows_after=after,
                           gone_s=None if gone is None else round(gone, 2),
                           temporaries=len(temporaries(out))))  # fmt: skip
    return report


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--kills", type=int, default=10)
    p.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--nodes", type=int, default=10)
    p.add_argument("--non-penetration", default="final", help="off, final or all")
    p.add_argument("--n-z", type=int, nargs="+", default=list(range(15, 0, -1)))
    p.add_argument("--startup", type=float, default=3.0, help="start-up time of a sweep [s]")
    p.add_argument("--out", type=Path, default=None, help="work folder (default: a temporary one)")
    return p.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    rng = random.Random(args.seed)
    work = args.out or Path(tempfile.mkdtemp(prefix="pingrasp-kill-"))
    work.mkdir(parents=True, exist_ok=True)
    scenario, log = scenario_file(work, args.nodes, args.non_penetration), work / "sweeps.log"
    rc, wall = run_to_end(sweep_command(scenario, work / "reference", 1, args.n_z), log)
    reference = rows_of(work / "reference")
    print(f"reference: {len(reference)} rows in {wall:.1f} s (exit {rc}); work folder {work}")
    failures = 0 if rc == 0 else 1
    for jobs in args.jobs:
        out = work / f"killed_jobs{jobs}"
        cmd = sweep_command(scenario, out, jobs, args.n_z)
        timing = (wall, args.startup, len(reference))
        report = killed_runs(cmd, out, log, args.kills, timing, rng)
        for r in report:
            print(f"  jobs {jobs} kill {r['kill']:2d} after {r['after_s']:5.2f} s: rows "
                  f"{r['rows_before']:2d} -> {r['rows_after']:2d}, "
                  + ("finished before the kill" if r["exit"] is not None else
                     f"no process left after {r['gone_s']} s" if r["gone_s"] is not None else
                     "PROCESSES LEFT after 10 s")
                  + f", {r['temporaries']} temporary file(s)")  # fmt: skip
        rc, _ = run_to_end(cmd, log)
        diff = differences(reference, rows_of(out))
        left = [r for r in report if r["gone_s"] is None and r["exit"] is None]
        temps, pools = temporaries(out), pool_folders(r["pid"] for r in report)
        ok = rc == 0 and not diff and not left and not temps and not pools
        failures += not ok
        killed = sum(r["exit"] is None for r in report)
        print(f"jobs {jobs}: {killed} of {len(report)} runs killed (the others ended first); "
              f"resumed to the end (exit {rc}); {len(rows_of(out))} rows, "
              f"{len(diff)} differences from the reference, {len(left)} kills left processes, "
              f"{len(temps)} temporary files and {len(pools)} pool folders left: "
              + ("OK" if ok else "FAILED"))  # fmt: skip
        for d in diff[:10]:
            print(f"    {d}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
