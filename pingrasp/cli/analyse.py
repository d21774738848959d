"""``pingrasp analyse RESULT``: force closure and epsilon quality of a saved grasp."""

from __future__ import annotations

import sys

from .common import EXIT_FAILED, EXIT_OK, UserError, load_result


def run(args) -> int:
    """Exit 0 when the analysis answers (in force closure or not), 1 when it cannot
    (:class:`~pingrasp.analysis.quality.AnalysisError`: one line, no numbers printed)."""
    from ..analysis.grasp import analyse_result
    from ..analysis.quality import AnalysisError

    result = load_result(args.result)
    if result.contact_points is None or result.contact_normals is None:
        raise UserError(f"{args.result}: the result holds no contact points or normals")
    # quality.py wants normals INTO the object (the direction a finger pushes).  The result
    # stores each finger surface's OUTWARD normal at its contact point: pointing away from
    # the finger, that is into the object (J2 = 0 when it points at the centre), so it is
    # used as it is (pingrasp.analysis.grasp.analyse_result, shared with the sweep's tables).
    try:
        a = analyse_result(
            result, mu=args.mu, m=args.edges, normals=args.normals, compute_linf=not args.no_linf
        )
    except AnalysisError as exc:
        first = (str(exc) or type(exc).__name__).splitlines()[0]
        print(f"pingrasp: error: {args.result}: the grasp analysis cannot answer: {first}",
              file=sys.stderr)  # fmt: skip
        return EXIT_FAILED
    print_analysis(args, result, a)
    return EXIT_OK


def print_analysis(args, result, a: dict) -> None:
    """The analysis as ``analyse`` prints it."""
    names = ", ".join(result.contacts)
    print(f"{args.result}: {a['n_contacts']} contacts ({names}) on a {a['object']}")
    print(
        f"  friction mu = {a['mu']:g}, {a['n_edges']} cone edges; torques about the object "
        f"centre divided by L = {a['char_length']:g} m ({a['char_length_name']})"
    )
    which = "the fingers' normals" if args.normals == "finger" else "the object's normals"
    worst = a["normal_angle_max_deg"]
    print(f"  normals          {which}; finger vs object normals differ by up to {worst:.1f} deg")
    print(f"  force closure    {'yes' if a['force_closure'] else 'no'}")
    print(f"  epsilon L1       {a['epsilon_l1']:.4g} (signed margin {a['epsilon_l1_signed']:.3g})")
    linf = a["linf_computed"]
    if linf:
        print(
            f"  epsilon Linf     {a['epsilon_linf']:.4g} "
            f"(signed margin {a['epsilon_linf_signed']:.3g})"
        )
    else:
        why = "--no-linf" if args.no_linf else a["linf_skipped"]
        print(f"  epsilon Linf     not computed ({why})")
    print(f"  GWS volume L1    {a['gws_volume_l1']:.4g} N^6")
    if linf:
        print(f"  GWS volume Linf  {a['gws_volume_linf']:.4g} N^6")
