"""``pingrasp sweep``: the n_z sweep behind the paper's Tables 1 and 2."""

from __future__ import annotations

import time
from pathlib import Path

from .common import (
    EXIT_FAILED,
    EXIT_OK,
    UserError,
    check_folder,
    library_module,
    missing_matrix,
    synergy_path,
    writable_dir,
)

#: the folders a sweep writes below --out (its rows and its results)
SUBFOLDERS = ("rows", "results")


def scenarios_of(grasps: list[str]) -> list:
    """The grasps' scenarios, loaded now so a malformed one fails before the sweep starts."""
    from ..study.scenario import Scenario, resolve_scenario_path

    scenarios = []
    for g in grasps:
        if not resolve_scenario_path(g).is_file():
            raise UserError(f"--grasps: no scenario {g!r} (a .toml file or tripod, prismatic)")
        scenarios.append(Scenario.load(g))
    return scenarios


def check_synergies(scenarios: list, n_z: int) -> None:
    """Every grasp's synergy rows find a matrix (each resolves its own: the scenario's
    file, $PINGRASP_SYNERGIES, its hand's default basis); else the missing-matrix error."""
    if any(sc.replace(n_z=n_z).synergy_source() is None for sc in scenarios):
        raise missing_matrix(
            "or sweep the full-joint model only: pingrasp sweep --n-z (with no values)"
        )


def output_folder(value: str) -> Path:
    """--out, and the folders the sweep writes below it, checked before any row runs."""
    out = writable_dir(value, "--out")
    for sub in SUBFOLDERS:
        if (out / sub).exists() or (out / sub).is_symlink():
            check_folder(out / sub, f"--out {value}")
    return out


def run(args) -> int:
    out = output_folder(args.out)
    scenarios = scenarios_of(args.grasps)
    n_z_values = list(range(15, 0, -1)) if args.n_z is None else list(args.n_z)
    if not n_z_values and args.no_full:
        raise UserError("nothing to sweep: --n-z without values and --no-full")
    synergy_file = synergy_path(args.synergy_file)
    if n_z_values and synergy_file is None:
        check_synergies(scenarios, n_z_values[0])
    mod = library_module("study.sweep", "pingrasp sweep")
    with mod.sweep_lock(out):  # rows, tables and plot: no other sweep in between
        t0 = time.perf_counter()
        rows = mod.run_sweep(
            grasps=tuple(args.grasps),
            out_dir=out,
            n_z_values=n_z_values,
            objectives=tuple(args.objectives),
            include_full=not args.no_full,
            synergy_file=None if synergy_file is None else str(synergy_file),
            jobs=args.jobs,
            progress=True,
            scheduler=args.scheduler,
            restarts=args.restarts or 0,
        )
        wall = time.perf_counter() - t0
        done = sum(bool(r.converged) for r in rows)
        failed = [r.key for r in rows if r.error]
        resumed = sum(bool(r.resumed) for r in rows)
        print(
            f"{len(rows)} rows ({resumed} resumed from {out / 'rows'}), {done} converged, "
            f"{len(failed)} raised an error; {wall:.1f} s"
        )
        for key in failed:
            print(f"  error in {key} (see its row file)")
        mod.make_tables(rows, out, meta={"jobs": args.jobs, "wall_time_s": wall})
        plot = mod.objectives_plot(rows, out / "objectives.png")
    for grasp in dict.fromkeys(r.grasp for r in rows):
        print(f"table {grasp}: {out / (grasp + '.md')}  (and {grasp}.csv)")
    print(f"summary: {out / 'summary.json'}")
    print(f"plot: {plot}")
    return EXIT_FAILED if failed else EXIT_OK
