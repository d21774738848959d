"""What the figures and HTML scenes are given: results, the hands to draw them with, labels."""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path

from ..exceptions import HandFileError, PingraspError
from ..result import GraspResult


def result_list(results) -> list[GraspResult]:
    """One result or a sequence of them as a non-empty list; a clear error otherwise."""
    if isinstance(results, GraspResult):
        return [results]
    if isinstance(results, (str, bytes, Path)) or not isinstance(results, Sequence):
        raise PingraspError(
            f"expected a GraspResult or a list of them, got {type(results).__name__}"
        )
    results = list(results)
    if not results:
        raise PingraspError("no results to show: the list of grasp results is empty")
    for i, r in enumerate(results):
        if not isinstance(r, GraspResult):
            raise PingraspError(f"results[{i}] is a {type(r).__name__}, not a GraspResult")
    return results


def hands_for(results: list[GraspResult], hand) -> list:
    """The hand to draw each result with: ``hand``, else each result's URDF (loaded once)."""
    if hand is not None:
        return [hand] * len(results)
    from ..model.hand import Hand

    cache: dict[str, object] = {}
    out = []
    for r in results:
        urdf = Path(str(r.urdf))
        if not urdf.is_file():
            raise HandFileError(
                urdf,
                f"the URDF of result {result_label(r)!r} is not there; pass hand=... to draw it",
            )
        key = str(urdf.resolve())
        if key not in cache:
            cache[key] = Hand(urdf)
        out.append(cache[key])
    return out


def drawable_object(spec: dict, label: str):
    """The result's object, or None with a warning when its description cannot be drawn."""
    from ..model.objects import make_object

    try:
        return make_object(dict(spec))
    except PingraspError as exc:
        warnings.warn(f"result {label!r}: object not drawn ({exc})", stacklevel=4)
        return None


def result_label(r: GraspResult) -> str:
    """``<scenario>_<nzK|model>_<objective>``: how a result is named in scenes and figures."""
    name = (r.info or {}).get("scenario", {}).get("name") or str(r.object.get("type", "grasp"))
    model = f"nz{r.n_z}" if r.n_z is not None else str(r.model)
    return f"{name}_{model}_{r.objective}"
