"""``pingrasp plan``: many ranked grasps per scenario (a grasp set), resumable."""

from __future__ import annotations

from pathlib import Path

from .common import EXIT_FAILED, EXIT_OK, UserError, library_module, writable_dir


def scenario_files(items: list[str]) -> list[str]:
    """The scenarios named: built-in names and files as given, a folder as its *.toml files
    (sorted); an unknown name or an empty folder is a UserError."""
    from ..study.scenario import resolve_scenario_path

    out: list[str] = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(str(f) for f in p.glob("*.toml") if f.is_file())
            if not found:
                raise UserError(f"{item}: the scenario folder holds no .toml scenario file")
            out += found
        elif resolve_scenario_path(item).is_file():
            out.append(item)
        else:
            raise UserError(f"{item}: no such scenario (a .toml file, a folder of them, or a "
                            "built-in name: tripod, prismatic, box, capsule, power)")  # fmt: skip
    return out


def summary_line(s: dict) -> str:
    """One grasp set's summary, as printed."""
    fc = "n/a" if s["fc_share"] is None else f"{100 * s['fc_share']:.0f} %"
    rate = "" if s["attempts_per_s"] is None else (
        f"; {s['attempts_per_s']:.2f} attempts/s, {s['converged_per_s']:.2f} converged/s"
    )  # fmt: skip
    med = "" if s["median_time_s"] is None else f", median {s['median_time_s']:.3f} s/attempt"
    return (f"{s['name']}: {s['attempts']} attempts ({s['attempts'] - s['solved']} resumed), "
            f"{s['converged']} converged, {s['kept']} kept, {s['distinct']} distinct, "
            f"{s['holding']} holding (force closure), FC share of converged {fc}, "
            f"{s['errors']} raised{rate}{med}")  # fmt: skip


def run(args) -> int:
    out = writable_dir(args.out, "--out")
    files = scenario_files(args.scenarios)
    mod = library_module("study.plan", "pingrasp plan")
    sets = mod.plan_many(
        files, args.grasps, args.seed, out, jobs=args.jobs, simulate=args.simulate or None,
        gallery=args.gallery, progress=True, grasp=args.grasp, nodes=args.nodes,
        scheduler=args.scheduler, compile=args.compile, closing_nlp=args.closing_nlp,
    )  # fmt: skip
    for gs in sets:
        print(summary_line(gs.summary()))
        print(f"  index: {gs.folder / 'index.csv'}")
        if gs.gallery is not None:
            print(f"  gallery: {gs.gallery}")
    if len(sets) > 1:
        total = sum(s.summary()["distinct"] for s in sets)
        print(f"{len(sets)} scenarios, {total} distinct kept grasps in {out}")
    return EXIT_FAILED if any(gs.summary()["errors"] for gs in sets) else EXIT_OK


__all__ = ["run", "scenario_files", "summary_line"]
