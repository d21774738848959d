"""How results and numbers are printed: ``format_summary``, ``result_stem``, number formats."""

from __future__ import annotations

import math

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
    """``<scenario>_<model>_<n_z>_<objective>`` (n_z 'all' for the full-joint model)."""
    nz = "all" if result.n_z is None else str(result.n_z)
    return f"{name}_{result.model}_{nz}_{result.objective}"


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
        f"  converged        {'yes' if result.converged else 'NO'}",
        f"  J1               {sci(result.J1, 'm^2')}",
        f"  J2               {sci(result.J2)}",
        f"  iterations       {result.iterations}",
        f"  solve time       {result.solve_time:.3f} s",
        f"  build time       {result.build_time:.3f} s (NLP, once per structure)",
    ]
    v = result.verification or {}
    if v:
        lines.append(
            f"  contact gap      {sci(v.get('max_contact_gap'), 'm')} "
            "(coal, largest over the contact links)"
        )
        pen = v.get("penetrating_links") or []
        lines.append(
            f"  max penetration  {sci(v.get('max_penetration'), 'm')} "
            f"(coal, all links; penetrating: {listing(pen, 6)})"
        )
    return "\n".join(lines)
