"""plan() end to end on the tripod (hold mode, N = 1, small K): reproducible, resumable,
one plan per folder, datasets of several scenarios."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from pingrasp.study.plan import PlanBusy, plan, plan_many
from pingrasp.study.plan.index import read_index
from pingrasp.study.scenario import BUILTIN_DIR

K = 4
#: what may differ between two runs of the same attempt: wall times
VOLATILE = ("time_s",)


def same(a: dict, b: dict) -> bool:
    return {k: v for k, v in a.items() if k not in VOLATILE} == {
        k: v for k, v in b.items() if k not in VOLATILE
    }


@pytest.fixture(scope="module")
def first(tmp_path_factory, santello_csv):
    mp = pytest.MonkeyPatch()
    mp.setenv("PINGRASP_SYNERGIES", str(santello_csv))
    out = tmp_path_factory.mktemp("plan") / "a"
    yield plan("tripod", K, seed=5, out=out, gallery=2)
    mp.undo()


def test_a_plan_writes_every_attempt_and_ranks_them(first):
    s = first.summary()
    assert s["attempts"] == K and s["solved"] == K and s["errors"] == 0
    assert s["converged"] >= K - 1  # measured: 100 of 100 at this setting (docs/plan.md)
    rows = read_index(first.folder)
    assert [r["id"] for r in rows] == [f"tripod-{i:05d}" for i in range(K)]
    for r in rows:
        assert (first.folder / "grasps" / f"{r['id']}.json").is_file()
        assert (first.folder / "grasps" / f"{r['id']}.npz").is_file()
        if r["kept"]:  # hold mode: converged means force closure and pads, checked
            assert r["converged"] and r["force_closure"] and r["max_penetration_m"] <= 1e-5
    ranks = sorted(r["rank"] for r in rows if r["rank"] is not None)
    assert ranks == list(range(1, s["distinct"] + 1))
    best = first.best(1)[0]
    assert best.info["plan"]["id"] == first.distinct()[0]["id"] and best.nodes == 1
    assert (first.folder / "gallery.html").is_file()


def test_the_same_seed_gives_the_same_set(first, tmp_path, with_santello):
    again = plan("tripod", K, seed=5, out=tmp_path / "b", gallery=0)
    for a, b in zip(first.rows, again.rows, strict=True):
        assert same(a, b), a["id"]
    other = plan("tripod", 1, seed=6, out=tmp_path / "c", gallery=0)
    assert other.rows[0]["approach_x"] != first.rows[0]["approach_x"]


def test_a_rerun_solves_nothing_again_and_a_larger_plan_only_the_new(first, with_santello):
    before = read_index(first.folder)
    again = plan("tripod", K, seed=5, out=first.folder, gallery=2)
    assert again.solved == 0
    assert read_index(first.folder) == before  # times included: nothing recomputed
    more = plan("tripod", K + 1, seed=5, out=first.folder, gallery=2)
    assert more.solved == 1
    # the old attempts as they were (times included); only their ranks may move
    ranking = ("rank", "duplicate_of")
    for a, b in zip(read_index(first.folder)[:K], before, strict=True):
        assert {k: v for k, v in a.items() if k not in ranking} == {
            k: v for k, v in b.items() if k not in ranking
        }

    # a smaller K afterwards keeps every finished attempt in the index and the set
    fewer = plan("tripod", 2, seed=5, out=first.folder, gallery=0)
    assert fewer.solved == 0
    assert [r["id"] for r in fewer.rows] == [f"tripod-{i:05d}" for i in range(K + 1)]
    assert [r["id"] for r in read_index(first.folder)] == [r["id"] for r in fewer.rows]


def test_a_busy_folder_is_refused_at_once(tmp_path, with_santello):
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time; from pingrasp.study.sweep.lock import sweep_lock\n"
        f"with sweep_lock({str(tmp_path)!r}):\n    print('held', flush=True); time.sleep(60)"
    )], stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        assert holder.stdout.readline().strip() == "held"
        t0 = time.monotonic()
        with pytest.raises(PlanBusy, match=f"pid {holder.pid}"):
            plan("tripod", 2, out=tmp_path)
        assert time.monotonic() - t0 < 10
    finally:
        holder.kill()
        holder.wait()


def test_a_dataset_of_scenarios_gets_a_folder_each(tmp_path, with_santello):
    files = []
    for name, radius in (("small", 0.025), ("large", 0.035)):
        text = (BUILTIN_DIR / "tripod.toml").read_text()
        text = text.replace("radius = 0.03", f"radius = {radius}")
        (tmp_path / f"{name}.toml").write_text(text)
        files.append(tmp_path / f"{name}.toml")
    sets = plan_many(files, 2, seed=1, out=tmp_path / "data", gallery=0)
    assert [s.name for s in sets] == ["small", "large"]
    for s in sets:
        assert [r["id"] for r in read_index(s.folder)] == [f"{s.name}-00000", f"{s.name}-00001"]
        assert s.folder == tmp_path / "data" / s.name


def test_a_compiled_plan_resumes_the_uncompiled_one(tmp_path, with_santello, monkeypatch):
    """plan(compile=True) builds its NLPs with SolverOptions.compile (here the compiler is
    replaced by the VM's own functions: tests/test_compiled.py compiles for real) and
    shares the settings hashes of the plan without it: nothing is solved again."""
    from pingrasp.nlp import problem

    calls = []
    monkeypatch.setattr(problem, "compiled_derivatives", lambda f: calls.append(f) or f)
    first = plan("tripod", 2, out=tmp_path / "p", gallery=0)
    assert not calls
    again = plan("tripod", 2, out=tmp_path / "p", gallery=0, compile=True)
    assert again.summary()["solved"] == 0 and not calls  # resumed: no NLP built
    fresh = plan("tripod", 2, out=tmp_path / "q", gallery=0, compile=True)
    assert calls  # the NLPs of a compiled plan ask for compiled derivatives
    key = ("id", "converged", "J1_m2", "iterations", "contact_points_m")
    assert [[r[k] for k in key] for r in read_index(fresh.folder)] == [
        [r[k] for k in key] for r in read_index(first.folder)]  # fmt: skip


def test_a_closing_nlp_plan_is_another_plan(tmp_path, with_santello):
    """plan(closing_nlp=True) (SolverOptions.closing_nlp) follows another IPOPT path: its
    attempts carry another settings hash, so it solves the attempts of a plan without it
    again instead of resuming them, and its grasps are still checked grasps."""
    old = read_index(plan("tripod", 2, out=tmp_path / "p", gallery=0).folder)
    again = plan("tripod", 2, out=tmp_path / "p", gallery=0, closing_nlp=True)
    assert again.summary()["solved"] == 2
    new = read_index(again.folder)
    assert {r["settings_hash"] for r in old}.isdisjoint(r["settings_hash"] for r in new)
    assert all(r["converged"] is True for r in new)
    grasp = again.best(1)[0]
    assert grasp.info["hold_check"]["force_closure"]
    assert any(st["stage"] == "without planes" for st in grasp.info["stages"])
