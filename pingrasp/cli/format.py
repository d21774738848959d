"""How results and numbers are printed: ``format_summary``, ``result_stem``, number formats."""

from __future__ import annotations

import math
import re

from ..exceptions import listing


def sci(x, unit: str = "", digits: int = 3) -> str:
    """``1.234e-05 m``, or ``n/a`` for None."""
    if x is None:
        return "n/a"
    return f"{float(x):.{digits}e}" + (f" {unit}" if unit else "")


def rad(x: float) -> str:
    """An angle [rad] in 7 characters (``inf`` when unbounded)."""
    return f"{x:7.3f}" if math.isfinite(x) else "    inf"


def deg(x: float) -> str:
    """An angle given in rad, as degrees in 7 characters (``inf`` when unbounded)."""
    return f"{math.degrees(x):7.1f}" if math.isfinite(x) else "    inf"


def result_stem(name: str, result) -> str:
    """``<scenario>_<model>_<n_z>_<objective>`` (n_z 'all' for the full-joint model), with
    ``_hold`` for a hold grasp and ``_residual<r>mrad`` for a posture allowed r mrad off
    the synergies."""
    info = result.info or {}
    nz = "all" if result.n_z is None else str(result.n_z)
    hold = "_hold" if info.get("grasp") == "hold" else ""
    residual = ""
    if "residual" in info:  # in mrad: a file name without a dot
        residual = f"_residual{1e3 * info['residual']['bound_rad']:.0f}mrad"
        if patterns := info["residual"].get("patterns"):  # thumb_* -> thumb
            residual += "_" + "-".join(re.sub(r"[^A-Za-z0-9]+", "_", p).strip("_")
                                       for p in patterns)  # fmt: skip
    return f"{name}_{result.model}_{nz}_{result.objective}{hold}{residual}"


def residual_lines(result) -> list[str]:
    """The line of a posture allowed off the synergies: its largest residual and joint."""
    r = (result.info or {}).get("residual")
    if not r:
        return []
    on = f" on {', '.join(r['patterns'])}" if r.get("patterns") else " per joint"
    return [f"  residual         {r['max_rad']:.3f} rad at {r['max_joint']} "
            f"(bound {r['bound_rad']:g} rad{on} off the synergies)"]  # fmt: skip


def format_summary(result, title: str | None = None) -> str:
    """The few lines ``solve`` and ``show`` print about a result."""
    if result.model == "full":
        model = "full-joint model"
    else:
        model = f"synergy model, n_z = {result.n_z}"
    head = f"{title}: " if title else ""
    lines = [
        f"{head}{model}, objective {result.objective}, N = {result.nodes} nodes, "
        f"hand '{result.hand}'",
        f"  status           {result.status} (IPOPT)",
        f"  converged        {verdict(result)}",
        f"  J1               {sci(result.J1, 'm^2')}",
        f"  J2               {sci(result.J2)}",
        f"  iterations       {result.iterations}",
        f"  solve time       {result.solve_time:.3f} s",
        f"  build time       {result.build_time:.3f} s (NLP, once per structure)",
    ]
    lines += residual_lines(result)
    return "\n".join(lines + coal_lines(result) + hold_lines(result))


def hold_lines(result) -> list[str]:
    """A hold grasp's lines: the analysis's force closure and epsilon, the pad angles."""
    info = result.info or {}
    check, hold = info.get("hold_check"), info.get("hold")
    if not check or not hold:
        return []
    fc = "yes" if check["force_closure"] else "NO"
    if not result.converged:  # the analysis of contacts that are open or inside the object
        fc += " at the contacts where the solve stopped (not a grasp)"
    pads = ", ".join(
        f"{link} {a:.0f}/{h:.0f} deg"
        for link, a, h in zip(
            result.contact_links, hold["pad_angle_deg"], hold["pad_half_angle_deg"], strict=False
        )  # fmt: skip
    )
    worst = max(max(row) for row in hold["normal_N"])
    return [
        f"  force closure    {fc}, epsilon L1 {check['epsilon_l1']:.4f} (construction: >= "
        f"{check['epsilon_l1_bound']:.4f}; mu {check['mu']:g}, {check['edges']} edges)",
        f"  pads             {pads} (contact normal from the pad's centre / half-angle)",
        f"  forces           weight {hold['weight_N']:g} N resisted along +-x, +-y, +-z with "
        f"total normal force <= {hold['max_force_N']:g} N (largest contact: {worst:.2f} N)",
    ]


def verdict(result) -> str:
    """``yes``, ``NO``, or ``NO`` with why when the NLP converged but coal's check failed."""
    if result.converged:
        return "yes"
    info = result.info or {}
    if info.get("nlp_converged") and (info.get("coal_check") or {}).get("passed") is False:
        return "NO (the NLP converged; coal's check failed)"
    return "NO"


def max_contact_distance(v: dict):
    """coal's largest signed distance [m] of a contact link (results saved before it was
    stored: from their signed ``contact_gaps``)."""
    if v.get("max_contact_distance") is not None:
        return v["max_contact_distance"]
    gaps = [d for d in (v.get("contact_gaps") or {}).values() if d is not None and math.isfinite(d)]
    return max(gaps) if gaps else v.get("max_contact_gap")


def coal_lines(result) -> list[str]:
    """coal's distances (signed), its check of a constrained grasp, the unconstrained links."""
    v, info = result.verification or {}, result.info or {}
    lines = []
    if v:
        pen = v.get("penetrating_links") or []
        lines += [
            f"  contact gap      {sci(max_contact_distance(v), 'm')} "
            "(coal, signed: largest over the contact links, < 0 inside the object)",
            f"  max penetration  {sci(v.get('max_penetration'), 'm')} "
            f"(coal, all links; penetrating: {listing(pen, 6)})",
        ]
        if v.get("unmeasured_links"):
            lines.append(f"  not measured     {listing(v['unmeasured_links'], 6)} (coal failed)")
    check = info.get("coal_check") or {}
    if check.get("applied"):
        if check.get("passed"):
            allow = v.get("gap_allowance") or {}
            fitted = (
                f" + up to {max(allow.values()):.2g} m under the {len(allow)} contact surface(s) "
                "fitted to meshes"
            ) if allow else ""  # fmt: skip
            state = (
                f"passed (penetration <= {check['penetration_tol_m']:g} m, "
                f"contact gaps <= {check['gap_tol_m']:g} m{fitted})"
            )
        else:
            state = "FAILED: " + "; ".join(check.get("failures") or ["?"])
        lines.append(f"  coal check       {state}")
    if info.get("unconstrained_links"):
        lines.append(
            f"  unconstrained    {listing(info['unconstrained_links'], 6)} "
            "(no separating plane for their mesh geometry; coal's check sees only its surface)"
        )
    return lines
