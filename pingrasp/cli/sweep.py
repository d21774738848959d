"""``pingrasp sweep``: the n_z sweep behind the paper's Tables 1 and 2."""

from __future__ import annotations

import time
from pathlib import Path

from .common import EXIT_FAILED, EXIT_OK, UserError, library_module, missing_matrix, synergy_path


def scenarios_of(grasps: list[str]) -> list:
    """The grasps' scenarios, loaded now so a malformed one fails before the sweep starts."""
    from ..study.scenario import Scenario, resolve_scenario_path

    scenarios = []
    for g in grasps:
        if not resolve_scenario_path(g).is_file():
            raise UserError(f"--grasps: no scenario {g!r} (a .toml file or tripod, prismatic)")
        scenarios.append(Scenario.load(g))
    return scenarios


def sweep_synergy_file(scenarios: list, n_z: int, given: Path | None) -> Path | None:
    """The synergy file to give the sweep: --synergy-file, else the grasps' hands' default
    basis when no grasp names a file (and none is in $PINGRASP_SYNERGIES), else None (the
    sweep finds the scenarios' and the environment's matrices itself)."""
    from ..synergies.basis import find_synergies

    if given is not None:
        return given
    variants = [sc.replace(n_z=n_z) for sc in scenarios]  # the sweep's synergy rows
    if any(sc.synergy_source() is None for sc in variants):
        raise missing_matrix(
            "or sweep the full-joint model only: pingrasp sweep --n-z (with no values)"
        )
    named = [find_synergies(None, sc.synergy_file) for sc in scenarios]  # file or environment
    if all(g is None for g in named):
        found = {sc.synergy_source() for sc in variants}  # the hands' default bases
        if len(found) > 1:
            raise UserError(
                "the grasps' hands have different default synergy bases "
                f"({', '.join(sorted(map(str, found)))}): sweep them one hand at a time, "
                "or give --synergy-file"
            )
        return found.pop()
    if any(g is None for g in named):
        raise UserError(
            "some grasps name a synergy file and others rely on their hand's default "
            "basis: give --synergy-file"
        )
    return None


def run(args) -> int:
    scenarios = scenarios_of(args.grasps)
    n_z_values = list(range(15, 0, -1)) if args.n_z is None else list(args.n_z)
    if not n_z_values and args.no_full:
        raise UserError("nothing to sweep: --n-z without values and --no-full")
    synergy_file = synergy_path(args.synergy_file)
    if n_z_values:
        synergy_file = sweep_synergy_file(scenarios, n_z_values[0], synergy_file)
    mod = library_module("study.sweep", "pingrasp sweep")
    out = Path(args.out)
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
    )
    wall = time.perf_counter() - t0
    done = sum(bool(r.get("converged")) for r in rows)
    failed = [r.get("key", "?") for r in rows if r.get("error")]
    resumed = sum(bool(r.get("resumed")) for r in rows)
    print(
        f"{len(rows)} rows ({resumed} resumed from {out / 'rows'}), {done} converged, "
        f"{len(failed)} raised an error; {wall:.1f} s"
    )
    for key in failed:
        print(f"  error in {key} (see its row file)")
    mod.make_tables(rows, out, meta={"jobs": args.jobs, "wall_time_s": wall})
    plot = mod.objectives_plot(rows, out / "objectives.png")
    for grasp in dict.fromkeys(r.get("grasp") for r in rows if r.get("grasp")):
        print(f"table {grasp}: {out / (grasp + '.md')}  (and {grasp}.csv)")
    print(f"summary: {out / 'summary.json'}")
    print(f"plot: {plot}")
    return EXIT_FAILED if failed else EXIT_OK
