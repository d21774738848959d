"""The sweep (pingrasp.study.sweep): atomic rows and their layout, resuming, invalidation,
failures, jobs, tables, plot, and the grasp analysis of every row (force closure,
epsilon L1 / Linf, GWS volume).

Tiny sweeps of the tripod grasp: the full joint model (needs no synergy matrix) and
n_z in {15, 1} (needs the shared Santello CSV; skipped when it is not there).
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import pytest

from pingrasp.analysis.quality import analyse_grasp
from pingrasp.model.objects import make_object
from pingrasp.nlp.problem import SolverOptions
from pingrasp.result import GraspResult
from pingrasp.study import sweep
from pingrasp.study.provenance import code_digest
from pingrasp.study.solver import Solver
from pingrasp.study.sweep import SweepRow
from pingrasp.study.sweep import run as sweep_run

# Santello's matrix: ../shared/data beside the repository, else $PINGRASP_SYNERGIES
CSV = next(
    (p for p in (Path(__file__).resolve().parents[2] / "shared" / "data" / "santello_synergies.csv",
                 Path(os.environ.get("PINGRASP_SYNERGIES") or "/nonexistent")) if p.is_file()),
    Path("/nonexistent/santello_synergies.csv"),
)  # fmt: skip
needs_csv = pytest.mark.skipif(not CSV.is_file(), reason=f"{CSV} (Santello matrix) not here")
GRASP = "tripod"
FULL_ONLY = dict(n_z_values=(), include_full=True, progress=False)
QUALITY_COLUMNS = ("force closure", "epsilon L1 [-]", "epsilon Linf [-]", "GWS volume L1 [N^6]")


@pytest.fixture
def count_solves(monkeypatch):
    """Count the solves that really run (jobs=1 runs them in this process)."""
    calls = []
    original = Solver.solve

    def counting(self, sc, *args, **kwargs):
        calls.append((sc.model, sc.n_z, sc.objective))
        return original(self, sc, *args, **kwargs)

    monkeypatch.setattr(Solver, "solve", counting)
    return calls


@pytest.fixture(scope="module")
def small_sweep(tmp_path_factory):
    """n_z in {15, 1} x both objectives + the full model: 6 rows, solved once for the module."""
    if not CSV.is_file():
        pytest.skip(f"{CSV} (Santello matrix) not here")
    out = tmp_path_factory.mktemp("sweep")
    rows = sweep.run_sweep((GRASP,), out, n_z_values=(15, 1), synergy_file=CSV, progress=False)
    return out, rows


def _stems(out: Path) -> list[str]:
    return sorted(p.stem for p in (out / "rows").glob("*.json"))


def test_full_rows_written_atomically_and_resumed(tmp_path, monkeypatch, count_solves):
    replaced = []
    real_replace = os.replace

    def recording_replace(src, dst):
        replaced.append((Path(src), Path(dst)))
        return real_replace(src, dst)

    monkeypatch.setattr(os, "replace", recording_replace)
    rows = sweep.run_sweep((GRASP,), tmp_path, save_results=False, **FULL_ONLY)
    assert len(count_solves) == 2
    assert [r.key for r in rows] == ["tripod__full__nzfull__j1+j2", "tripod__full__nzfull__j1"]
    assert _stems(tmp_path) == sorted(r.key for r in rows)
    for r in rows:
        dst = tmp_path / "rows" / f"{r.key}.json"
        srcs = [s for s, d in replaced if d == dst]
        assert srcs and all(s.parent == dst.parent and s != dst for s in srcs)
        on_disk = json.loads(dst.read_text())
        assert on_disk["settings_hash"] == r.settings_hash
        assert on_disk["scenario"]["name"] == GRASP and on_disk["scenario"]["model"] == "full"
        assert "max_contact_gap" in on_disk["verification"]
        assert on_disk["code_sha256"] == code_digest()
        assert on_disk["status"] != "error" and on_disk["iterations"] > 0
        q = on_disk["quality"]
        assert (q["mu"], q["n_edges"], q["normals"]) == (0.5, 8, "finger")
        assert q["char_length"] == pytest.approx(0.03) and "radius" in q["char_length_name"]
        assert isinstance(on_disk["force_closure"], bool)
        assert on_disk["epsilon_l1"] == q["epsilon_l1"] >= 0.0
        assert on_disk["epsilon_linf"] >= on_disk["epsilon_l1"]
        assert on_disk["gws_volume_l1"] > 0.0
        assert on_disk["settings"]["quality"] == sweep.QUALITY
    assert not list((tmp_path / "rows").glob("*.tmp")), "no temporary file left behind"
    again = sweep.run_sweep((GRASP,), tmp_path, save_results=False, **FULL_ONLY)
    assert len(count_solves) == 2, "the second run solves nothing"
    assert all(r.resumed for r in again)
    assert [r.J1_m2 for r in again] == [r.J1_m2 for r in rows]


def test_interrupted_sweep_resumes_where_it_stopped(tmp_path, monkeypatch):
    original = Solver.solve
    calls = []

    def interrupted(self, sc, *args, **kwargs):
        calls.append(sc.objective)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return original(self, sc, *args, **kwargs)

    monkeypatch.setattr(Solver, "solve", interrupted)
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep((GRASP,), tmp_path, save_results=False, **FULL_ONLY)
    assert _stems(tmp_path) == ["tripod__full__nzfull__j1+j2"]
    rows = sweep.run_sweep((GRASP,), tmp_path, save_results=False, **FULL_ONLY)
    assert calls == ["j1+j2", "j1", "j1"], "only the missing row is solved"
    assert [r.resumed for r in rows] == [True, False]


def test_changed_setting_invalidates_row(tmp_path, count_solves):
    kw = dict(save_results=False, objectives=("j1",), **FULL_ONLY)
    first = sweep.run_sweep((GRASP,), tmp_path, **kw)
    assert len(count_solves) == 1
    sweep.run_sweep((GRASP,), tmp_path, **kw)
    assert len(count_solves) == 1
    changed = sweep.run_sweep(
        (GRASP,), tmp_path, overrides={"solver": SolverOptions(max_iter=999)}, **kw
    )
    assert len(count_solves) == 2, "another solver setting is another row"
    assert changed[0].settings_hash != first[0].settings_hash
    assert changed[0].settings["solver"]["max_iter"] == 999
    sweep.run_sweep((GRASP,), tmp_path, overrides={"nodes": 9}, **kw)
    assert len(count_solves) == 3
    # a row file whose hash does not match (or that does not parse) is solved again
    path = tmp_path / "rows" / f"{first[0].key}.json"
    data = json.loads(path.read_text())
    data["settings_hash"] = "stale"
    path.write_text(json.dumps(data))
    sweep.run_sweep((GRASP,), tmp_path, overrides={"nodes": 9}, **kw)
    assert len(count_solves) == 4
    path.write_text("{ half a file")
    sweep.run_sweep((GRASP,), tmp_path, overrides={"nodes": 9}, **kw)
    assert len(count_solves) == 5


def test_a_row_that_raises_is_recorded_and_the_sweep_goes_on(tmp_path, monkeypatch):
    original = Solver.solve

    def flaky(self, sc, *args, **kwargs):
        if sc.objective == "j1+j2":
            raise RuntimeError("boom in this row")
        return original(self, sc, *args, **kwargs)

    monkeypatch.setattr(Solver, "solve", flaky)
    rows = sweep.run_sweep((GRASP,), tmp_path, save_results=False, **FULL_ONLY)
    bad, good = rows
    assert bad.status == "error" and bad.converged is False
    assert "RuntimeError: boom in this row" in bad.error and "Traceback" in bad.traceback
    assert json.loads((tmp_path / "rows" / f"{bad.key}.json").read_text())["status"] == "error"
    assert good.status != "error" and good.iterations > 0
    # the table says so plainly, never blank
    sweep.make_tables(rows, tmp_path)
    md = (tmp_path / f"{GRASP}.md").read_text()
    line = next(ln for ln in md.splitlines() if ln.startswith("| full |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[1:4] == ["error", "error", "error"]
    assert "error: RuntimeError: boom in this row" in cells
    assert all(cells)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["counts"][GRASP]["j1+j2"]["full"] == {"converged": 0, "rows": 1, "errors": 1}
    # a row that raised is retried on the next run
    monkeypatch.setattr(Solver, "solve", original)
    again = sweep.run_sweep((GRASP,), tmp_path, save_results=False, **FULL_ONLY)
    assert again[0].status != "error" and not again[0].resumed
    assert again[1].resumed


@needs_csv
def test_small_sweep_rows_and_results(small_sweep):
    out, rows = small_sweep
    assert [(r.model, r.n_z, r.objective) for r in rows] == [
        ("synergy", 15, "j1+j2"), ("synergy", 1, "j1+j2"), ("synergy", 15, "j1"),
        ("synergy", 1, "j1"), ("full", None, "j1+j2"), ("full", None, "j1"),
    ]  # fmt: skip
    assert _stems(out) == sorted(r.key for r in rows)
    for r in rows:
        assert r.status != "error", r.error
        assert (out / "results" / f"{r.key}.npz").is_file()
        if r.model == "synergy":
            assert r.settings["synergy_sha256"]
    again = sweep.run_sweep((GRASP,), out, n_z_values=(15, 1), synergy_file=CSV, progress=False)
    assert all(r.resumed for r in again)


@needs_csv
def test_tables_have_the_papers_columns(small_sweep, tmp_path):
    _, rows = small_sweep
    summary = sweep.make_tables(rows, tmp_path)
    with open(tmp_path / f"{GRASP}.csv", newline="") as fh:
        table = list(csv.reader(fh))
    assert table[0][:5] == ["n_z", "J1+J2", "J1 [m^2]", "J2 [-]", "only J1 [m^2]"]
    for obj in ("J1+J2", "only J1"):
        for col in ("status", "converged", "iterations", "solve time [s]",
                    "coal contact gap [m]", "max penetration [m]", *QUALITY_COLUMNS):  # fmt: skip
            assert f"{obj}: {col}" in table[0]
    assert [line[0] for line in table[1:]] == ["15", "1", "full"]
    assert all(all(cell for cell in line) for line in table)
    md = (tmp_path / f"{GRASP}.md").read_text().splitlines()
    header = next(ln for ln in md if ln.startswith("| n_z"))
    assert header.startswith("| n_z | J1+J2 | J1 [m^2] | J2 [-] | only J1 [m^2] |")
    body = [ln for ln in md if ln.startswith("| ") and not ln.startswith("| n_z")]
    assert [ln.split("|")[1].strip() for ln in body] == ["15", "1", "full"]
    j1 = body[0].split("|")[3].strip()
    assert "e" in j1 and float(j1) == pytest.approx(rows[0].J1_m2, rel=1e-2)
    assert summary["rows"] == 6 and summary["cpu"] and summary["versions"]["casadi"]
    assert set(summary["counts"][GRASP]) == {"j1+j2", "j1"}
    assert summary["total_solve_time_s"] > 0
    # the grasp analysis: its settings above the table, its columns in it, its counts
    assert any(ln.startswith("Grasp analysis: mu = 0.5, 8 friction-cone edges") for ln in md)
    assert "L = 0.03 m (the sphere's radius)" in "\n".join(md)
    col = table[0].index("J1+J2: force closure")
    assert {line[col] for line in table[1:]} <= {"yes", "no"}
    by_key = {r.key: r for r in rows}
    assert table[1][col] == ("yes" if by_key["tripod__synergy__nz15__j1+j2"].force_closure
                             else "no")  # fmt: skip
    eps = table[0].index("only J1: epsilon L1 [-]")
    assert float(table[1][eps]) == pytest.approx(by_key["tripod__synergy__nz15__j1"].epsilon_l1)
    q = summary["quality"][f"{GRASP}/j1+j2"]
    assert q["rows"] == 3 and 0 <= q["force_closure"] <= 3
    assert summary["quality_settings"] == sweep.QUALITY
    assert summary["non_penetration"] == ["off"]
    assert summary["max_penetration_converged_m"] >= 0


@needs_csv
def test_plot_is_written(small_sweep, tmp_path):
    _, rows = small_sweep
    path = sweep.objectives_plot(rows, tmp_path / "objectives.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*tmp*"))


@needs_csv
def test_parallel_gives_the_same_rows_and_records_errors(small_sweep, tmp_path):
    _, serial = small_sweep
    # n_z = 99 is more synergies than the matrix has: those rows raise in their worker
    rows = sweep.run_sweep(
        (GRASP,), tmp_path, n_z_values=(99, 1), synergy_file=CSV, progress=False, jobs=2,
        save_results=False,
    )  # fmt: skip
    by = {r.key: r for r in rows}
    assert len(rows) == 6 and all(r.pid != os.getpid() for r in rows)
    for obj in ("j1+j2", "j1"):
        bad = by[f"tripod__synergy__nz99__{obj}"]
        assert bad.status == "error" and "n_z" in bad.error
    same = [r for r in serial if r.n_z != 15]
    assert len(same) == 4
    for b in same:
        a = by[b.key]
        assert a.settings_hash == b.settings_hash
        assert (a.status, a.converged, a.iterations) == (
            b.status, b.converged, b.iterations,
        )  # fmt: skip
        for k in ("J1_m2", "J2"):
            assert getattr(a, k) == pytest.approx(getattr(b, k), rel=1e-6, abs=1e-20)


@needs_csv
def test_row_quality_is_the_analysis_of_its_saved_result(small_sweep):
    """One place computes it: analyse_result = quality.analyse_grasp on the result's contacts."""
    out, rows = small_sweep
    for r in rows:
        res = GraspResult.load(out / r.result)
        assert res.quality["epsilon_l1"] == r.epsilon_l1
        obj = make_object(res.object)
        q = analyse_grasp(res.contact_points, res.contact_normals, obj.position,
                          obj.characteristic_length, mu=0.5, m=8)  # fmt: skip
        assert q.force_closure == r.force_closure
        assert q.epsilon_l1 == pytest.approx(r.epsilon_l1, abs=1e-12)
        assert q.epsilon_linf == pytest.approx(r.epsilon_linf, abs=1e-12)
        assert q.gws_volume_l1 == pytest.approx(r.gws_volume_l1, rel=1e-9)


def test_results_dir_keeps_full_results_elsewhere(tmp_path):
    rows = sweep.run_sweep(
        (GRASP,), tmp_path / "rows_here", objectives=("j1",), results_dir=tmp_path / "bulky",
        **FULL_ONLY,
    )  # fmt: skip
    assert (tmp_path / "bulky" / f"{rows[0].key}.npz").is_file()
    assert not (tmp_path / "rows_here" / "results").exists()
    assert GraspResult.load(tmp_path / "rows_here" / rows[0].result).J1 == rows[0].J1_m2
    again = sweep.run_sweep(
        (GRASP,), tmp_path / "rows_here", objectives=("j1",), results_dir=tmp_path / "bulky",
        **FULL_ONLY,
    )  # fmt: skip
    assert again[0].resumed


def test_changed_analysis_setting_invalidates_row(tmp_path, monkeypatch, count_solves):
    kw = dict(save_results=False, objectives=("j1",), **FULL_ONLY)
    first = sweep.run_sweep((GRASP,), tmp_path, **kw)
    monkeypatch.setitem(sweep.QUALITY, "mu", 0.3)
    second = sweep.run_sweep((GRASP,), tmp_path, **kw)
    assert len(count_solves) == 2 and second[0].settings_hash != first[0].settings_hash
    assert second[0].quality["mu"] == 0.3


def test_paper_tables_transcribed():
    for table in sweep.PAPER_TABLES.values():
        assert sorted(table) == list(range(1, 16))
    assert sweep.PAPER_TABLES["prismatic"][2][:3] == (None, None, None)
    assert sweep.PAPER_TABLES["tripod"][3][3] == 2.78e-22
    assert sweep.paper_converged("prismatic", 14, "j1+j2") is False  # J1 1.04e-12 > 1e-12
    assert sweep.paper_converged("prismatic", 2, "j1+j2") is None
    assert sweep.paper_converged("tripod", 13, "j1+j2") is True


def test_overrides_may_not_set_the_swept_settings(tmp_path):
    with pytest.raises(ValueError, match="n_z"):
        sweep.run_sweep((GRASP,), tmp_path, overrides={"n_z": 3}, **FULL_ONLY)


def _row(**values) -> SweepRow:
    """A row with made-up identity, for the functions that only read rows."""
    ident = dict(key="k", grasp="tripod", model="synergy", n_z=1, objective="j1",
                 settings_hash="h", scenario={}, settings={})  # fmt: skip
    return SweepRow(**{**ident, **values})


def test_build_time_is_counted_once_per_structure_and_process():
    rows = [
        _row(model="synergy", pid=1, build_time_s=0.3),
        _row(model="synergy", pid=1, build_time_s=0.3),
        _row(model="synergy", pid=2, build_time_s=0.4),
        _row(model="full", n_z=None, pid=1, build_time_s=0.2),
    ]
    assert sweep.total_build_time(rows) == pytest.approx(0.9)


# the row files' layouts, key by key, as the sweep has always written them
SOLVED_LAYOUT = [
    "format", "key", "grasp", "model", "n_z", "objective", "settings_hash", "scenario",
    "settings", "code_sha256", "hand", "nodes", "status", "converged", "iterations",
    "solve_time_s", "J", "J1_m2", "J2", "contact_gap_m", "max_penetration_m", "quality",
    "force_closure", "epsilon_l1", "epsilon_linf", "gws_volume_l1", "pad_angle_max_deg", "pads",
    "sim_success", "simulation", "error", "solver_success", "constraint_violation",
    "build_time_s", "row_time_s", "stages", "start", "restarts", "verification", "versions",
    "finished", "pid",
]  # fmt: skip
FAILED_LAYOUT = [
    "format", "key", "grasp", "model", "n_z", "objective", "settings_hash", "scenario",
    "settings", "code_sha256", "status", "converged", "error", "traceback", "iterations",
    "solve_time_s", "build_time_s", "J", "J1_m2", "J2", "contact_gap_m", "max_penetration_m",
    "quality", "force_closure", "epsilon_l1", "epsilon_linf", "gws_volume_l1", "pad_angle_max_deg",
    "pads", "sim_success", "simulation", "verification", "versions", "finished", "pid",
]  # fmt: skip


def test_row_files_keep_their_layout_and_read_back(tmp_path):
    solved = _row(status="Solve_Succeeded", converged=True, J1_m2=1e-20, pid=3)
    assert list(solved.to_json()) == SOLVED_LAYOUT
    solved.result = "results/k"
    assert list(solved.to_json()) == [*SOLVED_LAYOUT, "result"]
    failed = _row(status="error", error="RuntimeError: boom", traceback="Traceback ...")
    assert list(failed.to_json()) == FAILED_LAYOUT
    for row in (solved, failed):
        path = tmp_path / f"{row.status}.json"
        sweep.write_row(path, row)
        text = path.read_text()
        back = sweep.read_row(path)
        assert back is not None and back.to_json() == row.to_json() and not back.resumed
        sweep.write_row(path, back)
        assert path.read_text() == text, "read and written again: the same bytes"
    assert json.loads(text)["format"] == sweep.ROW_FORMAT
    path.write_text(json.dumps({**json.loads(text), "format": "pingrasp-sweep-row/1"}))
    assert sweep.read_row(path) is None, "another format is not a row of this one"
    path.write_text(json.dumps({**json.loads(text), "surprise": 1}))
    assert sweep.read_row(path) is None
    assert solved.converged is True


def test_run_sweep_and_solve_agree_on_the_hands_default_basis(tmp_path, monkeypatch):
    """No matrix named anywhere: the sweep finds the hand's own basis, as solve() does."""
    from pingrasp.study.solver import solve
    from pingrasp.synergies import ENV_VAR, default_synergy_path

    monkeypatch.delenv(ENV_VAR, raising=False)
    rows = sweep.run_sweep(
        (GRASP,), tmp_path, n_z_values=(15,), objectives=("j1+j2",), include_full=False,
        save_results=False, progress=False,
    )  # fmt: skip
    (row,) = rows
    assert row.status != "error", row.error
    assert Path(row.settings["synergy_file"]) == default_synergy_path("hand")
    r = solve(GRASP, n_z=15)
    assert (row.status, row.converged, row.iterations) == (r.status, r.converged, r.iterations)
    assert row.J1_m2 == r.J1 and row.J2 == r.J2


def test_a_smaller_sweep_removes_the_tables_of_the_grasps_it_did_not_run(tmp_path):
    rows = [_row(key="a", grasp="tripod"), _row(key="b", grasp="prismatic"),
            _row(key="c", grasp="box")]  # fmt: skip
    first = sweep.make_tables(rows, tmp_path)
    assert first["tables"][:2] == ["tripod.md", "tripod.csv"] and len(first["tables"]) == 6
    assert first["removed_stale_tables"] == []
    (tmp_path / "box.csv").write_text("my own,numbers\n")  # not a table any more: kept
    (tmp_path / "notes.md").write_text("# notes\n")  # never a table: kept
    summary = sweep.make_tables(rows[:1], tmp_path)
    assert summary["tables"] == ["tripod.md", "tripod.csv"]
    assert summary["removed_stale_tables"] == ["box.md", "prismatic.md", "prismatic.csv"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "box.csv", "notes.md", "summary.json", "tripod.csv", "tripod.md"]  # fmt: skip
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["removed_stale_tables"] == summary["removed_stale_tables"]
    assert list(on_disk["counts"]) == ["tripod"]
    assert sweep.make_tables(rows[:1], tmp_path)["removed_stale_tables"] == []


def test_a_mesh_objects_rows_hash_its_content_not_where_it_lies(tmp_path):
    """The same scenario and mesh in two folders: the same settings hash (a moved
    checkout, a cluster mounting it elsewhere, resumes); another mesh: another hash."""
    import shutil

    from pingrasp.study.scenario import Scenario, resolve_scenario_path
    from pingrasp.study.sweep.settings import scenario_settings, settings_hash

    source = resolve_scenario_path("bottle")
    hashes, files = [], []
    for name in ("a", "b"):
        folder = tmp_path / name
        (folder / "meshes").mkdir(parents=True)
        shutil.copy(source, folder / "bottle.toml")
        shutil.copy(source.parent / "meshes" / "bottle.ply", folder / "meshes" / "bottle.ply")
        settings = scenario_settings(Scenario.load(folder / "bottle.toml"))
        hashes.append(settings_hash(settings))
        files.append(settings["object_file"])
        assert settings["scenario"]["object"]["file"] == "bottle.ply"
    assert hashes[0] == hashes[1] and files[0] != files[1]
    other = source.parent / "meshes" / "jar.ply"  # another mesh under the same name
    shutil.copy(other, tmp_path / "b" / "meshes" / "bottle.ply")
    moved = Scenario.load(tmp_path / "b" / "bottle.toml")
    assert settings_hash(scenario_settings(moved)) != hashes[0]


class _Solved:
    """A stand-in result: converged or not, with the numbers a restart summary reads."""

    def __init__(self, converged: bool, tag):
        self.converged, self.tag = converged, tag
        self.status, self.J1, self.iterations, self.solve_time = "Solved", 1e-3, 7, 0.5


class _RestartSolver:
    """solve_from converges from the sampled starts in ``good`` only; records every start."""

    def __init__(self, good):
        from pingrasp.model.hand import Hand

        self.good, self.starts = set(good), []
        self.prob = type("P", (), {"hand": Hand("hand"), "synergies": None})()

    def problem(self, sc):
        return self.prob

    def solve_from(self, sc, start, restart):
        self.starts.append((start, restart))
        return _Solved(restart["index"] in self.good, restart["index"])


def _restart_task(tmp_path, restarts: int):
    overrides = {"grasp": "hold"}
    (task,) = sweep_run.plan_tasks((GRASP,), tmp_path, tmp_path / "results", n_z_values=(),
                               objectives=("j1+j2",), include_full=True, overrides=overrides,
                               save_results=False, restarts=restarts)  # fmt: skip
    return task


def test_restarts_stop_at_the_first_converged_sampled_start(tmp_path):
    from pingrasp.study.plan.sampling import StartSpace, sample_start

    task = _restart_task(tmp_path, restarts=5)
    solver = _RestartSolver(good={2, 4})
    result, start, tried = sweep_run.restarted(task, solver, _Solved(False, "scenario"))
    assert (result.tag, start) == (2, 2)  # the first converged start, not a later one
    assert [t["index"] for t in tried] == [0, 1, 2]
    assert [t["converged"] for t in tried] == [False, False, True]
    # start i is the plan's attempt i of seed RESTART_SEED (the default start space)
    hand = solver.prob.hand
    length = task.scenario.make_object().characteristic_length
    for i, (s, info) in enumerate(solver.starts):
        plan = sample_start(StartSpace(), sweep_run.RESTART_SEED, i, length=length, hand=hand)
        assert info["index"] == i and info["seed"] == sweep_run.RESTART_SEED
        assert s.approach == pytest.approx(plan.approach) and s.roll == plan.roll
        assert s.posture == pytest.approx(plan.posture)


def test_restart_starts_are_the_plans_attempts_of_the_restart_seed(tmp_path):
    """What the hold probe and the residual probe also solve from."""
    from pingrasp.study.plan.sampling import StartSpace, sample_start

    task = _restart_task(tmp_path, restarts=3)
    solver = _RestartSolver(good=())
    starts = sweep_run.restart_starts(solver, task.scenario, 3)
    length = task.scenario.make_object().characteristic_length
    assert len(starts) == 3
    for i, s in enumerate(starts):
        plan = sample_start(StartSpace(), sweep_run.RESTART_SEED, i, length=length,
                            hand=solver.prob.hand)  # fmt: skip
        assert s.approach == pytest.approx(plan.approach)
        assert s.posture == pytest.approx(plan.posture)


def test_restarts_keep_the_scenario_start_unless_a_start_converges(tmp_path):
    task = _restart_task(tmp_path, restarts=3)
    first = _Solved(False, "scenario")
    result, start, tried = sweep_run.restarted(task, _RestartSolver(good=()), first)
    assert (result, start, len(tried)) == (first, None, 3)
    done = _Solved(True, "scenario")  # a row that converged tries nothing
    solver = _RestartSolver(good={0})
    assert sweep_run.restarted(task, solver, done) == (done, None, []) and not solver.starts
    none = _restart_task(tmp_path, restarts=0)  # no restarts: the paper's sweeps
    assert sweep_run.restarted(none, solver, first) == (first, None, [])
    # restarts are part of a row's settings: a sweep with them does not resume one without
    assert "restarts" not in none.settings and none.hash != task.hash
    assert task.settings["restarts"]["starts"] == 3


def test_a_row_stem_parses_back_into_its_parts():
    from pingrasp.study.sweep import parse_row_stem, row_stem

    for parts in [("tripod", "synergy", 5, "j1+j2"), ("power", "full", None, "j1")]:
        assert parse_row_stem(row_stem(*parts)) == parts
    for bad in ["tripod__synergy__5__j1", "tripod__synergy__nz5", "notes"]:
        with pytest.raises(ValueError, match="not a sweep row's name"):
            parse_row_stem(bad)


def test_a_rows_settings_leave_a_zero_residual_out_and_hash_another_one():
    """The rows made before ``[bounds] residual`` existed keep their hashes; a residual
    off the synergies is another row."""
    from dataclasses import asdict, replace

    from pingrasp.study.scenario import Scenario
    from pingrasp.study.sweep.settings import bounds_settings, scenario_settings, settings_hash

    sc = Scenario.load("tripod")
    new = ("residual", "residual_joints")
    before = {k: v for k, v in asdict(sc.bounds).items() if k not in new}
    assert bounds_settings(sc.bounds) == before
    off = sc.replace(bounds=replace(sc.bounds, residual=0.1))
    assert bounds_settings(off.bounds) == {**before, "residual": 0.1}
    assert settings_hash(scenario_settings(off)) != settings_hash(scenario_settings(sc))
    thumb = off.replace(bounds=replace(off.bounds, residual_joints=("thumb_*",)))
    assert bounds_settings(thumb.bounds) == {**before, "residual": 0.1,
                                             "residual_joints": ("thumb_*",)}  # fmt: skip
    assert settings_hash(scenario_settings(thumb)) != settings_hash(scenario_settings(off))
