"""The `pingrasp` command line: every subcommand, its exit codes and its one-line errors."""

from __future__ import annotations

import importlib
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pingrasp.cli.main import main
from pingrasp.cli.parser import build_parser

REPO = Path(__file__).resolve().parents[1]
SUBCOMMANDS = ["solve", "sweep", "show", "check-hand", "analyse", "synergies", "simulate"]


def hand_without_default(folder: Path) -> Path:
    """A copy of the human hand's spec that names no default synergy basis."""
    text = (REPO / "urdf" / "hand.toml").read_text()
    text = text.replace('urdf = "hand.urdf"', f'urdf = "{REPO / "urdf" / "hand.urdf"}"')
    text = text.replace('[synergies]\ndefault = "hand.synergies.csv"\n', "")
    assert "[synergies]" not in text
    path = folder / "bare_hand.toml"
    path.write_text(text)
    return path


def one_line_error(capsys, *fragments: str) -> str:
    """stderr is exactly one line ``pingrasp: error: ...`` holding ``fragments``, no traceback."""
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("pingrasp: error: "), err
    assert "Traceback" not in err
    for f in fragments:
        assert f in lines[0], err
    return lines[0]


def has_module(name: str) -> bool:
    return importlib.util.find_spec(name) is not None


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> Path:
    """A saved result (tripod, full-joint model: no synergy matrix needed); returns its stem."""
    from pingrasp import Scenario, Solver

    result = Solver().solve(Scenario.load("tripod").replace(model="full"))
    stem = tmp_path_factory.mktemp("result") / "tripod_full_all_j1+j2"
    result.save(stem)
    return stem


# -- help and version --------------------------------------------------------------------------


@pytest.mark.parametrize("sub", [[]] + [[s] for s in SUBCOMMANDS])
def test_help_exits_0(capsys, sub):
    assert main([*sub, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: pingrasp {sub[0] if sub else ''}".rstrip())


def test_help_says_units_and_exit_codes(capsys):
    main(["solve", "--help"])
    out = capsys.readouterr().out
    for text in ("m^2", "--synergies", "--full", "Exit codes", "j1+j2", "[s]"):
        assert text in out


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == "pingrasp 0.1.0"


def test_no_subcommand_is_a_one_line_error(capsys):
    assert main([]) == 2
    one_line_error(capsys, "SUBCOMMAND")


def test_python_m_pingrasp_help(tmp_path):
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])
    )
    proc = subprocess.run(
        [sys.executable, "-m", "pingrasp", "--help"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage: pingrasp")
    for sub in SUBCOMMANDS:
        assert sub in proc.stdout


def test_the_console_script_entry_point_is_main():
    """pyproject's [project.scripts] pingrasp names pingrasp.cli.main:main."""
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    target = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]["pingrasp"]
    module, _, name = target.partition(":")
    assert getattr(importlib.import_module(module), name) is main


def test_option_choices_are_the_modes(capsys):
    from pingrasp.modes import Objective, Planes

    main(["solve", "--help"])
    out = capsys.readouterr().out
    assert "{" + ",".join(Objective.values()) + "}" in out
    assert "{" + ",".join(Planes.values()) + "}" in out
    for value in Objective.values():  # every objective parses (case and spaces ignored)
        args = build_parser().parse_args(["solve", "tripod", "--objective", value.upper()])
        assert args.objective is Objective.parse(value)


def test_result_stem_and_summary(saved):
    from pingrasp.cli.format import format_summary, result_stem
    from pingrasp.result import GraspResult

    result = GraspResult.load(saved)
    assert result_stem("tripod", result) == "tripod_full_all_j1+j2"
    text = format_summary(result, "tripod")
    assert text.splitlines()[0].startswith("tripod: full-joint model, objective j1+j2, N = 10")
    assert "  converged        yes" in text and "  J1               " in text


# -- solve ---------------------------------------------------------------------------------------


def test_solve_synergies(capsys, tmp_path, with_santello):
    assert main(["solve", "tripod", "--synergies", "5", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "tripod: synergy model, n_z = 5, objective j1+j2" in out
    assert "converged        yes" in out
    for label in ("status", "J1", "J2", "iterations", "solve time", "build time"):
        assert f"  {label}" in out
    assert "m^2" in out and "contact gap" in out and "max penetration" in out
    assert (tmp_path / "tripod_synergy_5_j1+j2.json").is_file()
    assert (tmp_path / "tripod_synergy_5_j1+j2.npz").is_file()


def test_solve_full_with_options(capsys, tmp_path, monkeypatch):
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    argv = ["solve", "prismatic", "--full", "--objective", "j1", "--nodes", "5"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "prismatic: full-joint model, objective j1, N = 5 nodes" in out
    assert (tmp_path / "prismatic_full_all_j1.json").is_file()


def test_solve_not_converged_exits_1(capsys, tmp_path):
    text = (REPO / "scenarios" / "tripod.toml").read_text()
    text = text.replace('model = "synergy"', 'model = "full"') + "\n[solver]\nmax_iter = 2\n"
    (tmp_path / "short.toml").write_text(text)
    assert main(["solve", str(tmp_path / "short.toml"), "--out", str(tmp_path)]) == 1
    cap = capsys.readouterr()
    assert "converged        NO" in cap.out
    assert "did not converge" in cap.err
    assert (tmp_path / "tripod_full_all_j1+j2.json").is_file()  # the result is still saved


def test_solve_missing_scenario(capsys, tmp_path):
    assert main(["solve", str(tmp_path / "nope.toml")]) == 2
    one_line_error(capsys, "nope.toml", "not found")


@pytest.mark.parametrize("n_z", ["0", "-3", "two"])
def test_solve_bad_n_z_rejected_before_solving(capsys, n_z):
    assert main(["solve", "tripod", "--synergies", n_z]) == 2
    one_line_error(capsys, "--synergies", "whole number >= 1")


def test_solve_n_z_beyond_the_matrix(capsys, tmp_path, with_santello):
    assert main(["solve", "tripod", "--synergies", "16", "--out", str(tmp_path)]) == 2
    one_line_error(capsys, "n_z", "16", "15")


def test_solve_bad_objective(capsys):
    assert main(["solve", "tripod", "--objective", "j3"]) == 2
    one_line_error(capsys, "--objective", "j3")


def test_solve_synergies_and_full_exclusive(capsys):
    assert main(["solve", "tripod", "--synergies", "5", "--full"]) == 2
    one_line_error(capsys, "--full")


def test_solve_missing_synergy_file(capsys, tmp_path):
    assert main(["solve", "tripod", "--synergy-file", str(tmp_path / "s.csv")]) == 2
    one_line_error(capsys, "--synergy-file", "s.csv", "not found")


def test_solve_missing_hand(capsys, tmp_path):
    assert main(["solve", "tripod", "--full", "--hand", str(tmp_path / "h.urdf")]) == 2
    one_line_error(capsys, "h.urdf", "URDF file not found")


def test_solve_without_a_synergy_matrix(capsys, monkeypatch, tmp_path):
    # a hand whose spec names no default basis (the built-in hands ship one)
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    bare = hand_without_default(tmp_path)
    out = tmp_path / "out"
    assert main(["solve", "tripod", "--hand", str(bare), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pingrasp: error: no synergy matrix given")
    assert "SGsantelloSynergies" in err and "PINGRASP_SYNERGIES" in err
    assert "pingrasp: hint:" in err and "--full" in err
    assert "Traceback" not in err
    assert not out.exists()  # nothing solved, nothing written


def test_solve_missing_export_module_fails_before_solving(capsys, monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "pingrasp.viz.figures", None)  # import fails
    argv = ["solve", "tripod", "--full", "--out", str(tmp_path), "--png", str(tmp_path / "f.png")]
    assert main(argv) == 2
    one_line_error(capsys, "--png", "pingrasp.viz.figures")
    assert not list(tmp_path.iterdir())


def test_unexpected_exceptions_keep_their_traceback(monkeypatch, saved):
    from pingrasp.result import GraspResult

    def boom(*args, **kwargs):
        raise RuntimeError("a bug")

    monkeypatch.setattr(GraspResult, "load", boom)
    with pytest.raises(RuntimeError, match="a bug"):
        main(["show", str(saved)])


# -- show ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", ["", ".json", ".npz"])
def test_show_summary(capsys, saved, suffix):
    assert main(["show", str(saved) + suffix]) == 0
    out = capsys.readouterr().out
    assert out.startswith("tripod: full-joint model, objective j1+j2")
    assert "converged        yes" in out


def test_show_html(capsys, saved, tmp_path):
    html = tmp_path / "scene.html"
    if not has_module("pingrasp.viz.html"):
        assert main(["show", str(saved), "--html", str(html)]) == 2
        one_line_error(capsys, "pingrasp.viz.html")
        return
    assert main(["show", str(saved), "--html", str(html)]) == 0
    assert html.is_file() and html.stat().st_size > 1000
    assert f"wrote {html}" in capsys.readouterr().out


def test_show_png(capsys, saved, tmp_path):
    png = tmp_path / "grasp.png"
    if not has_module("pingrasp.viz.figures"):
        assert main(["show", str(saved), "--png", str(png)]) == 2
        one_line_error(capsys, "pingrasp.viz.figures")
        return
    assert main(["show", str(saved), "--png", str(png)]) == 0
    assert png.is_file()


def test_show_missing_result(capsys, tmp_path):
    assert main(["show", str(tmp_path / "none")]) == 2
    one_line_error(capsys, "none.json", "not found")


@pytest.mark.parametrize(
    "json_text, npz_bytes",
    [
        ("{not json", None),  # malformed JSON
        ("[1, 2, 3]", None),  # JSON, but not a result
        ('{"hand": "x"}', None),  # a result with fields missing
        (None, b"not a zip archive"),  # malformed NPZ
    ],
)
@pytest.mark.parametrize("command", ["show", "analyse"])
def test_malformed_result(capsys, saved, tmp_path, command, json_text, npz_bytes):
    stem = tmp_path / "bad"
    json_path, npz_path = Path(str(saved) + ".json"), Path(str(saved) + ".npz")
    (tmp_path / "bad.json").write_text(json_text or json_path.read_text())
    (tmp_path / "bad.npz").write_bytes(npz_bytes or npz_path.read_bytes())
    assert main([command, str(stem)]) == 2
    one_line_error(capsys, "bad")


# -- analyse -------------------------------------------------------------------------------------


def test_analyse(capsys, saved):
    assert main(["analyse", str(saved), "--mu", "0.8", "--edges", "6"]) == 0
    out = capsys.readouterr().out
    assert "3 contacts (thumb, index, middle) on a sphere (radius 0.03 m)" in out
    assert "mu = 0.8, 6 cone edges" in out
    for label in ("force closure", "epsilon L1", "epsilon Linf", "GWS volume L1", "N^6"):
        assert label in out


def test_analyse_uses_the_result_normals_as_inward_normals(saved):
    """The stored finger normals point into the object: quality.py's convention as they are."""
    import numpy as np

    from pingrasp.model.objects import make_object
    from pingrasp.result import GraspResult
    from pingrasp.study.sweep import object_normals  # the library's (the CLI has none)

    r = GraspResult.load(saved)
    centre = np.asarray(r.object["position"])
    inward = centre - r.contact_points
    inward /= np.linalg.norm(inward, axis=1, keepdims=True)
    n = r.contact_normals / np.linalg.norm(r.contact_normals, axis=1, keepdims=True)
    assert np.all(np.sum(inward * n, axis=1) > 0.99)  # a J1 + J2 grasp: J2 = 0
    surface = object_normals(make_object(r.object), r.contact_points)
    np.testing.assert_allclose(surface, inward, atol=1e-9)


def test_analyse_object_normals(capsys, saved):
    assert main(["analyse", str(saved), "--normals", "object"]) == 0
    out = capsys.readouterr().out
    assert "normals          the object's normals; finger vs object normals differ by up to" in out


def test_analyse_no_linf(capsys, saved):
    assert main(["analyse", str(saved), "--no-linf"]) == 0
    assert "epsilon Linf     not computed (--no-linf)" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [["--mu", "-1"], ["--edges", "2"], ["--mu", "x"]])
def test_analyse_bad_options(capsys, saved, argv):
    assert main(["analyse", str(saved), *argv]) == 2
    one_line_error(capsys, argv[0])


# -- check-hand ----------------------------------------------------------------------------------


def test_check_hand_builtin(capsys, with_santello):
    assert main(["check-hand", "hand"]) == 0
    out = capsys.readouterr().out
    assert "nq = 27" in out and "nv = 26" in out
    assert "index_pip" in out and "(deg)" in out
    assert "thumb           link thumb_distal     cylinder  radius 0.0090 m" in out
    assert "pad [0, 0, -1] within 60.0 deg" in out
    assert "20 of 20 matrix rows read by the hand" in out
    assert "index_dip = 0.6667 * index_pip" in out
    assert out.rstrip().endswith("no problems found")


def test_check_hand_from_spec_without_matrix(capsys, monkeypatch, tmp_path):
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    # without a matrix the hand's own default basis is checked (one to one)
    assert main(["check-hand", str(REPO / "urdf" / "paradigmatic.toml")]) == 0
    out = capsys.readouterr().out
    assert "SynGrasp paradigmatic hand" in out
    assert "the hand's default basis" in out and "20 of 20 matrix rows" in out
    assert "<- the same joint (own basis)" in out
    # a hand with no default basis: nothing to check
    assert main(["check-hand", str(hand_without_default(tmp_path))]) == 0
    assert "mapping not checked" in capsys.readouterr().out


def test_check_hand_missing_urdf(capsys, tmp_path):
    assert main(["check-hand", str(tmp_path / "hand.urdf")]) == 2
    one_line_error(capsys, "hand.urdf", "not found")


def test_check_hand_malformed_urdf(capsys, tmp_path):
    (tmp_path / "h.urdf").write_text("<robot><link")
    assert main(["check-hand", str(tmp_path / "h.urdf")]) == 2
    one_line_error(capsys, "h.urdf", "malformed XML")


def test_check_hand_lists_problems(capsys, tmp_path, with_santello):
    """The broken hand of docs/cli.md (docs/make_cli_examples.py writes it): six problems."""
    import importlib.util

    path = REPO / "docs" / "make_cli_examples.py"
    spec = importlib.util.spec_from_file_location("make_cli_examples", path)
    examples = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(examples)
    examples.setup(tmp_path)
    assert main(["check-hand", str(tmp_path / "broken.urdf")]) == 1
    out = capsys.readouterr().out
    problems = out[out.index("problems (6):") :]
    assert "contact role 'ghost' names link 'no_such_link'" in problems
    assert "contact role 'knuckle'" in problems and "no collision geometry" in problems
    assert "not in the spec's [synergy_map]" in problems and "index_pip" in problems
    assert "mean posture of index_dip" in problems and "outside its limits" in problems
    assert "'ring_pip_flex', which the matrix does not have" in problems
    assert "[posture] ring_mcp_abd = 3.0000 rad is outside its limits" in problems
    assert "index_dip          <- index_dip_flexion" in out and "OUTSIDE" in out


# -- sweep ---------------------------------------------------------------------------------------


def test_sweep_tiny(capsys, tmp_path, with_santello):
    pytest.importorskip("pingrasp.study.sweep")
    argv = ["sweep", "--grasps", "tripod", "--n-z", "3", "--objectives", "j1", "--no-full"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "1 rows" in out and "1 converged" in out
    assert f"table tripod: {tmp_path / 'tripod.md'}" in out
    assert (tmp_path / "tripod.md").is_file() and (tmp_path / "tripod.csv").is_file()
    assert (tmp_path / "objectives.png").is_file()


def test_sweep_without_a_matrix(capsys, monkeypatch, tmp_path):
    # grasps of a hand whose spec names no default basis (the built-in hands ship one)
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    bare = hand_without_default(tmp_path)
    text = (
        (REPO / "scenarios" / "tripod.toml")
        .read_text()
        .replace('hand = "hand"', f'hand = "{bare}"')
    )
    (tmp_path / "bare_tripod.toml").write_text(text)
    argv = ["sweep", "--grasps", str(tmp_path / "bare_tripod.toml"), "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("pingrasp: error: no synergy matrix given")
    assert "--n-z" in err and "Traceback" not in err


def test_sweep_bad_grasp(capsys, tmp_path):
    assert main(["sweep", "--grasps", "pinch", "--out", str(tmp_path)]) == 2
    one_line_error(capsys, "--grasps", "pinch")


@pytest.mark.parametrize("argv", [["--n-z", "0"], ["--jobs", "0"], ["--objectives", "j2"]])
def test_sweep_bad_options(capsys, argv):
    assert main(["sweep", *argv]) == 2
    one_line_error(capsys, argv[0])


# -- outputs checked before the work starts (issue 14, item 2) -----------------------------------


@pytest.fixture
def no_solve(monkeypatch):
    """Any solve or sweep row fails the test: the outputs must be refused before."""
    from pingrasp.study.solver import Solver

    def solve(*args, **kwargs):
        raise AssertionError("solved before the outputs were checked")

    monkeypatch.setattr(Solver, "solve", solve)


@pytest.fixture
def read_only(monkeypatch, tmp_path):
    """A folder in which no file can be created (a real chmod 555 when not root; as root,
    which may write anywhere, creating a file in it fails as it would for a user)."""
    import tempfile

    folder = tmp_path / "ro"
    folder.mkdir()
    if os.geteuid() != 0:
        folder.chmod(0o555)
        yield folder
        folder.chmod(0o755)
        return
    real = tempfile.mkstemp

    def mkstemp(*args, dir=None, **kwargs):
        if dir is not None and Path(dir).resolve().is_relative_to(folder.resolve()):
            raise PermissionError(13, "Permission denied", str(dir))
        return real(*args, dir=dir, **kwargs)

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp)
    yield folder


def test_solve_out_is_a_file(capsys, tmp_path, no_solve):
    (tmp_path / "results.txt").write_text("")
    assert main(["solve", "tripod", "--full", "--out", str(tmp_path / "results.txt")]) == 2
    one_line_error(capsys, "--out", "results.txt", "exists and is not a folder")


def test_solve_out_below_dev_null(capsys, no_solve):
    assert main(["solve", "tripod", "--full", "--out", "/dev/null/results"]) == 2
    one_line_error(capsys, "--out /dev/null/results", "/dev/null exists and is not a folder")


def test_solve_out_read_only(capsys, read_only, no_solve):
    assert main(["solve", "tripod", "--full", "--out", str(read_only / "sub")]) == 2
    line = one_line_error(capsys, "--out", str(read_only / "sub"), "cannot write in")
    assert "Permission denied" in line
    assert not (read_only / "sub").exists()


@pytest.mark.parametrize("option", ["--html", "--png"])
def test_solve_exports_that_cannot_be_written(capsys, tmp_path, read_only, no_solve, option):
    module = "pingrasp.viz.html" if option == "--html" else "pingrasp.viz.figures"
    if not has_module(module):
        pytest.skip(f"{module} is not installed")
    out = ["--out", str(tmp_path / "out")]
    cases = [
        (read_only / "scene", "cannot write in"),  # a read-only folder
        (tmp_path, "is a folder, not a file"),  # a folder
        (Path("/dev/null/scene"), "/dev/null exists and is not a folder"),
    ]
    for path, why in cases:
        assert main(["solve", "tripod", "--full", *out, option, str(path)]) == 2
        one_line_error(capsys, option, str(path), why)
    assert not (tmp_path / "out").exists()


def test_show_export_that_cannot_be_written(capsys, saved, read_only):
    if not has_module("pingrasp.viz.html"):
        pytest.skip("pingrasp.viz.html is not installed")
    assert main(["show", str(saved), "--html", str(read_only / "scene.html")]) == 2
    one_line_error(capsys, "--html", "scene.html", "cannot write in")


def test_a_file_that_fails_after_the_checks_is_one_line(capsys, saved, monkeypatch, tmp_path):
    """An OSError naming a file, found only when writing (the disk filled, a folder removed
    meanwhile): one line, exit 2, not a traceback."""
    viz = pytest.importorskip("pingrasp.viz.html")
    target = tmp_path / "scene.html"

    def export_html(*args, **kwargs):
        raise PermissionError(13, "Permission denied", str(target))

    monkeypatch.setattr(viz, "export_html", export_html)
    assert main(["show", str(saved), "--html", str(target)]) == 2
    one_line_error(capsys, str(target), "Permission denied")


@pytest.mark.parametrize("where", ["file", "dev_null", "read_only", "rows_a_file"])
def test_sweep_out_that_cannot_be_written(capsys, tmp_path, read_only, no_solve, where):
    pytest.importorskip("pingrasp.study.sweep")
    (tmp_path / "f").write_text("")
    (tmp_path / "old" / "rows").parent.mkdir()
    (tmp_path / "old" / "rows").write_text("")
    out, why = {
        "file": (tmp_path / "f", "exists and is not a folder"),
        "dev_null": (Path("/dev/null/sweep"), "/dev/null exists and is not a folder"),
        "read_only": (read_only, "cannot write in"),
        "rows_a_file": (tmp_path / "old", "rows exists and is not a folder"),
    }[where]
    argv = ["sweep", "--grasps", "tripod", "--n-z", "--objectives", "j1", "--out", str(out)]
    assert main(argv) == 2
    one_line_error(capsys, "--out", str(out), why)


def test_derive_out_that_cannot_be_written(capsys, read_only, monkeypatch):
    import pingrasp.study.derive as derive

    def never(*args, **kwargs):
        raise AssertionError("derived before the output was checked")

    monkeypatch.setattr(derive, "derive_synergies", never)
    argv = ["synergies", "derive", "--hand", "hand", "--out", str(read_only / "b.csv")]
    assert main(argv) == 2
    one_line_error(capsys, "--out", "b.csv", "cannot write in")


# -- verdicts and the summary (issue 14, item 6) -------------------------------------------------


def with_coal(result, **changes):
    import dataclasses

    return dataclasses.replace(result, **changes)


def test_the_summary_shows_a_negative_gap(saved):
    """A J1-only grasp whose fingertips are 12 mm inside: its gap reads -1.2e-02, not 0."""
    from pingrasp.cli.format import format_summary
    from pingrasp.result import GraspResult

    r = GraspResult.load(saved)
    gaps = {"thumb_distal": -0.012, "index_distal": -0.0125, "middle_distal": -0.013}
    v = {**r.verification, "contact_gaps": gaps, "max_contact_distance": -0.012,
         "max_contact_gap": 0.0, "max_penetration": 0.013}  # fmt: skip
    text = format_summary(with_coal(r, verification=v))
    assert "  contact gap      -1.200e-02 m (coal, signed" in text
    # a result saved before max_contact_distance was stored: from its signed contact_gaps
    del v["max_contact_distance"]
    assert "  contact gap      -1.200e-02 m" in format_summary(with_coal(r, verification=v))


def test_the_summary_says_why_a_converged_nlp_is_not_a_grasp(saved):
    from pingrasp.cli.format import format_summary
    from pingrasp.result import GraspResult

    r = GraspResult.load(saved)
    check = {"applied": True, "passed": False, "penetration_tol_m": 1e-5, "gap_tol_m": 1e-5,
             "failures": ["penetration 1.600e-03 m > 1e-05 m (deepest: palm)"]}  # fmt: skip
    info = {**r.info, "nlp_converged": True, "coal_check": check, "unconstrained_links": ["palm"]}
    text = format_summary(with_coal(r, converged=False, info=info))
    assert "  converged        NO (the NLP converged; coal's check failed)" in text
    assert "  coal check       FAILED: penetration 1.600e-03 m > 1e-05 m (deepest: palm)" in text
    assert "  unconstrained    palm (no separating plane" in text
    passed = {**check, "passed": True, "failures": []}
    info = {**info, "coal_check": passed, "unconstrained_links": []}
    text = format_summary(with_coal(r, info=info))
    assert "  converged        yes" in text
    assert "  coal check       passed (penetration <= 1e-05 m, contact gaps <= 1e-05 m)" in text
    assert "unconstrained" not in text


def test_solve_failing_coal_check_exits_1(capsys, monkeypatch, tmp_path):
    import pingrasp.study.solver as solver_module

    real = solver_module.verify_grasp

    def deeper(*args):
        v = real(*args)
        return {**v, "max_penetration": 1.6e-3, "min_distance_link": "palm"}

    monkeypatch.setattr(solver_module, "verify_grasp", deeper)
    argv = ["solve", "tripod", "--full", "--nodes", "3", "--non-penetration", "final"]
    assert main([*argv, "--out", str(tmp_path)]) == 1
    cap = capsys.readouterr()
    assert "converged        NO (the NLP converged; coal's check failed)" in cap.out
    assert "coal check       FAILED: penetration 1.600e-03 m" in cap.out
    assert "the solve converged, but coal's check of the grasp failed: penetration" in cap.err
    assert (tmp_path / "tripod_full_all_j1+j2.json").is_file()  # the result is still saved


# -- exit codes of every command (docs/cli.md: 0, 1, 2, 130) -------------------------------------


def interrupt(*args, **kwargs):
    raise KeyboardInterrupt


@pytest.mark.parametrize(
    "command, module, name",
    [
        (["solve", "tripod", "--full"], "pingrasp.study.solver", "Solver.solve"),
        (["sweep", "--grasps", "tripod", "--n-z"], "pingrasp.study.sweep", "run_sweep"),
        (["show", "SAVED"], "pingrasp.result", "GraspResult.load"),
        (["analyse", "SAVED"], "pingrasp.analysis.grasp", "analyse_result"),
        (["check-hand", "hand"], "pingrasp.model.diagnose", "check_hand"),
        (
            ["synergies", "derive", "--hand", "hand", "--out", "OUT"],
            "pingrasp.study.derive",
            "derive_synergies",
        ),
    ],  # fmt: skip
)
def test_every_command_exits_130_when_interrupted(
    capsys, monkeypatch, tmp_path, saved, command, module, name
):
    target = importlib.import_module(module)
    *owner, attr = name.split(".")
    for part in owner:
        target = getattr(target, part)
    monkeypatch.setattr(target, attr, interrupt)
    monkeypatch.chdir(tmp_path)
    argv = [str(saved) if a == "SAVED" else str(tmp_path / "b.csv") if a == "OUT" else a
            for a in command]  # fmt: skip
    assert main(argv) == 130
    assert capsys.readouterr().err.strip() == "pingrasp: interrupted"


def test_analyse_that_cannot_answer_exits_1(capsys, monkeypatch, saved):
    import pingrasp.analysis.grasp as grasp
    from pingrasp.analysis.quality import AnalysisError

    def fails(*args, **kwargs):
        raise AnalysisError("the hull and the linear program disagree on force closure\nmore")

    monkeypatch.setattr(grasp, "analyse_result", fails)
    assert main(["analyse", str(saved)]) == 1
    cap = capsys.readouterr()
    assert cap.out == ""  # no numbers that could be read as an answer
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0] == (
        f"pingrasp: error: {saved}: the grasp analysis cannot answer: the hull and the "
        "linear program disagree on force closure"
    )


def test_sweep_with_a_row_that_raises_exits_1(capsys, monkeypatch, tmp_path):
    pytest.importorskip("pingrasp.study.sweep")
    from pingrasp.study.solver import Solver

    def bug(*args, **kwargs):
        raise RuntimeError("a row's bug")

    monkeypatch.setattr(Solver, "solve", bug)
    argv = ["sweep", "--grasps", "tripod", "--n-z", "--objectives", "j1", "--out", str(tmp_path)]
    assert main(argv) == 1
    out = capsys.readouterr().out
    assert "1 raised an error" in out and "error in tripod" in out


def test_solve_hold(capsys, tmp_path):
    assert main(["solve", "tripod", "--hold", "--full", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "converged        yes" in out
    assert "force closure    yes, epsilon L1" in out and "(construction: >= 0.0408" in out
    assert "pads             thumb_distal" in out
    assert (tmp_path / "tripod_full_all_j1+j2_hold.json").is_file()


def test_a_failed_hold_solve_says_which_inequality_stops_it(capsys, tmp_path, with_santello):
    from pingrasp.result import GraspResult

    # tripod n_z = 5 fails in hold mode (docs/results/hold/probe.md): the pads close, with
    # the little finger inside the sphere, and not with the planes
    argv = ["solve", "tripod", "--hold", "--synergies", "5", "--out", str(tmp_path)]
    assert main(argv) == 1
    captured = capsys.readouterr()
    err = captured.err
    # the analysis of where the solve stopped is not called a grasp's force closure
    assert "at the contacts where the solve stopped (not a grasp)" in captured.out
    assert "pingrasp: the solve did not converge" in err
    assert "pingrasp: why: the contacts close on their pads, but not with the hand kept out" in err
    assert "little_distal" in err
    assert "pingrasp: hint: a posture a few degrees off the synergies may hold: --residual" in err
    saved = GraspResult.load(tmp_path / "tripod_synergy_5_j1+j2_hold.json")
    assert saved.info["binding"]["kind"] == "non-interpenetration"
    # a converged hold grasp is not taken apart
    assert main(["solve", "tripod", "--hold", "--full", "--out", str(tmp_path)]) == 0
    assert "why:" not in capsys.readouterr().err
    assert "binding" not in GraspResult.load(tmp_path / "tripod_full_all_j1+j2_hold.json").info


def test_solve_hold_with_a_residual_off_the_synergies(capsys, tmp_path, with_santello):
    from pingrasp.result import GraspResult

    argv = ["solve", "tripod", "--hold", "--synergies", "5", "--nodes", "1", "--residual",
            "0.1", "--out", str(tmp_path)]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "converged        yes" in out
    assert "  residual         0.1" in out and "(bound 0.1 rad per joint off the synergies)" in out
    saved = GraspResult.load(tmp_path / "tripod_synergy_5_j1+j2_hold_residual100mrad.json")
    assert saved.info["residual"]["bound_rad"] == 0.1
    assert main(["solve", "tripod", "--residual", "-0.1"]) == 2
    assert "--residual: expected a number >= 0, got '-0.1'" in capsys.readouterr().err


def test_solve_with_a_residual_on_named_joints_only(capsys, tmp_path, with_santello):
    from pingrasp.result import GraspResult

    argv = ["solve", "tripod", "--hold", "--synergies", "5", "--nodes", "1", "--residual",
            "0.1", "--residual-joints", "index_*,middle_*", "--out", str(tmp_path)]  # fmt: skip
    main(argv)
    out = capsys.readouterr().out
    assert "(bound 0.1 rad on index_*, middle_* off the synergies)" in out
    stem = "tripod_synergy_5_j1+j2_hold_residual100mrad_index-middle"
    res = GraspResult.load(tmp_path / f"{stem}.json").info["residual"]
    assert res["patterns"] == ["index_*", "middle_*"] and len(res["joints"]) == 8
    assert all(n.startswith(("index_", "middle_")) for n in res["joints"])
    # the residual is on those 8 joints only (the others' fixed at 0)
    assert 0 < sum(abs(v) > 0 for v in res["rad"]) <= 8 and res["max_joint"] in res["joints"]
    for bad, message in (
        (["--residual", "0.1", "--residual-joints", "wrist_*"], "'wrist_*' matches no joint"),
        (["--residual-joints", "thumb_*,"], "expected joint names separated by commas"),
        (["--residual-joints", "thumb_*"], "but residual is 0.0"),
    ):
        assert main(["solve", "tripod", "--synergies", "5", "--nodes", "1", *bad]) == 2
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err


def test_solve_hold_simulate(capsys, tmp_path):
    from pingrasp.result import GraspResult

    code = main(["solve", "tripod", "--hold", "--full", "--simulate", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert "(MuJoCo hold test)" in out and "direction  moved [mm]" in out
    saved = GraspResult.load(tmp_path / "tripod_full_all_j1+j2_hold.json")
    assert saved.simulation["directions"] and "trajectory" in saved.simulation
    assert code == (0 if saved.simulation["success"] else 1)
