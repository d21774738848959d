"""pingrasp.viz.figures: PNG figures of grasp postures (matplotlib Agg, no display)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.colors as mcolors
import matplotlib.image as mimage
import numpy as np
import pytest

from pingrasp.exceptions import HandFileError, PingraspError
from pingrasp.result import GraspResult
from pingrasp.viz import figures
from pingrasp.viz import html as viz

SANTELLO = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "santello_synergies.csv"


@pytest.fixture(scope="module")
def grasps() -> list[GraspResult]:
    """Real solves: tripod (n_z = 15, or the full model without the Santello matrix)
    and prismatic (n_z = 5, or the full model)."""
    from pingrasp.study.scenario import Scenario
    from pingrasp.study.solver import Solver

    solver = Solver()
    out = []
    for name, n_z in (("tripod", 15), ("prismatic", 5)):
        sc = Scenario.load(name)
        if SANTELLO.is_file():
            sc = sc.replace(n_z=n_z, synergy_file=str(SANTELLO))
        else:
            sc = sc.replace(model="full")
        out.append(solver.solve(sc))
    return out


def hsv_of(img: np.ndarray) -> np.ndarray:
    return mcolors.rgb_to_hsv(np.clip(img[..., :3], 0.0, 1.0))


def hue_mask(hsv: np.ndarray, rgb, hue_tol: float, min_sat: float) -> np.ndarray:
    """Pixels (of an HSV image) of the hue of ``rgb``: shading changes brightness, not hue."""
    h0 = mcolors.rgb_to_hsv(np.asarray(rgb[:3], dtype=float))[0]
    d = np.abs(hsv[..., 0] - h0)
    d = np.minimum(d, 1.0 - d)
    return (d < hue_tol) & (hsv[..., 1] > min_sat) & (hsv[..., 2] > 0.15)


def hand_mask(hsv):
    return hue_mask(hsv, viz.HAND_COLOR, 0.04, 0.15)


def object_mask(hsv):
    return hue_mask(hsv, viz.OBJECT_COLOR, 0.06, 0.25)


def test_png_shows_hand_object_and_contacts(grasps, tmp_path):
    r = grasps[0]
    path = figures.grasp_figure(r, tmp_path / "fig" / "tripod.png")
    assert path == tmp_path / "fig" / "tripod.png"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert path.stat().st_size > 30_000
    img = mimage.imread(path)
    h, w = img.shape[:2]
    assert w > h > 300  # two views side by side
    n = h * w
    hsv = hsv_of(img)
    hand, obj = hand_mask(hsv), object_mask(hsv)
    black = (img[..., :3].max(axis=2) < 0.12).sum()
    assert hand.sum() > 0.05 * n, hand.mean()
    assert obj.sum() > 0.01 * n, obj.mean()
    assert black > 3 * 20  # the three contact dots, in each view (and the title text)
    # each view has both: the left and right halves
    for half in (slice(0, w // 2), slice(w // 2, w)):
        assert hand[:, half].sum() > 0.03 * n
        assert obj[:, half].sum() > 0.004 * n


def test_cylinder_object_and_rows_of_results(grasps, tmp_path):
    one = mimage.imread(figures.grasp_figure(grasps[1], tmp_path / "one.png"))
    assert object_mask(hsv_of(one)).mean() > 0.02
    two = mimage.imread(figures.grasp_figure(grasps, tmp_path / "two.png"))
    assert two.shape[0] > 1.8 * one.shape[0] and two.shape[1] == one.shape[1]
    three = mimage.imread(
        figures.grasp_figure(grasps[0], tmp_path / "v.png", views=[("a", 0, 0), ("b", 30, 90),
                                                                    ("c", 60, -90)])
    )  # fmt: skip
    assert three.shape[1] > 1.4 * one.shape[1]


def test_same_input_same_file(grasps, tmp_path):
    a = figures.grasp_figure(grasps[0], tmp_path / "a.png").read_bytes()
    b = figures.grasp_figure(grasps[0], tmp_path / "b.png").read_bytes()
    assert a == b


def test_title_names_the_grasp_and_objectives(grasps):
    t = figures.figure_title(grasps[0])
    assert t.startswith("tripod: ")
    assert ("n_z = 15" in t) if grasps[0].n_z else ("full model" in t)
    assert "J1+J2" in t and "J1 = " in t and "J2 = " in t


def test_bad_input(grasps, tmp_path):
    with pytest.raises(PingraspError, match="empty"):
        figures.grasp_figure([], tmp_path / "x.png")
    with pytest.raises(PingraspError, match="views"):
        figures.grasp_figure(grasps[0], tmp_path / "x.png", views=[("front", "high")])
    with pytest.raises(PingraspError, match="views"):
        figures.grasp_figure(grasps[0], tmp_path / "x.png", views=[])
    import dataclasses

    r = dataclasses.replace(grasps[0], urdf=str(tmp_path / "nowhere.urdf"))
    with pytest.raises(HandFileError, match="nowhere.urdf"):
        figures.grasp_figure(r, tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


def test_every_polygon_is_a_quad(grasps):
    """matplotlib pads polygons of mixed vertex counts with uninitialised values, which
    made its autoscaling fail now and then (the regression behind this test)."""
    from pingrasp.model.hand import Hand

    for r in grasps:  # a sphere and a cylinder, the palm box and the finger tubes
        faces = figures.posture_faces(r, Hand(r.urdf))
        assert {p.shape for p in faces.polys} == {(4, 3)}
        assert np.isfinite(faces.points()).all()
