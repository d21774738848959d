"""A real browser opens an exported scene: headless Chromium, from a file:// URL.

The screenshot must show the hand (the URDF's skin tones, HAND_COLOR) and the
object (OBJECT_COLOR) in the middle of the view, on a neutral background.
Colours are compared by hue, since lighting changes brightness but not hue.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
from pathlib import Path

import matplotlib.colors as mcolors
import matplotlib.image as mimage
import numpy as np
import pytest

from pingrasp.result import GraspResult
from pingrasp.viz import html as viz

CHROMIUM = shutil.which("chromium")
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason="no `chromium` on PATH (Debian: apt-get install chromium) for the browser test",
)

WINDOW = (1200, 900)
TIMEOUT_S = 120

# hue windows (fractions of the colour circle) and least saturation of each body
HAND_HUE_TOL, HAND_MIN_SAT = 0.04, 0.15
OBJECT_HUE_TOL, OBJECT_MIN_SAT = 0.06, 0.25


@pytest.fixture(scope="module")
def grasps(tripod_grasps) -> list[GraspResult]:
    return tripod_grasps


def screenshot(html: Path, png: Path, profile: Path) -> np.ndarray:
    """Chromium's screenshot of a page (RGB in [0, 1]), taken with a fresh profile."""
    profile.mkdir(parents=True, exist_ok=True)
    cmd = [
        CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--use-gl=swiftshader",
        "--enable-unsafe-swiftshader", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run",
        f"--user-data-dir={profile}", "--virtual-time-budget=5000",
        f"--window-size={WINDOW[0]},{WINDOW[1]}", f"--screenshot={png}",
        html.resolve().as_uri(),
    ]  # fmt: skip
    # a session of its own, so that a hung browser is ended with all its helpers
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True
    )
    try:
        out, _ = proc.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail(f"chromium took more than {TIMEOUT_S} s on {html}")
    assert proc.returncode == 0, out.decode(errors="replace")[-2000:]
    assert png.is_file(), out.decode(errors="replace")[-2000:]
    img = mimage.imread(png)
    assert img.shape[:2] == (WINDOW[1], WINDOW[0])
    return img[..., :3]


def hsv_of(img: np.ndarray) -> np.ndarray:
    return mcolors.rgb_to_hsv(np.clip(img, 0.0, 1.0))


def hue_mask(hsv: np.ndarray, rgb, hue_tol: float, min_sat: float) -> np.ndarray:
    """Pixels (of an HSV image) of the hue of ``rgb``, saturated and not too dark."""
    h0 = mcolors.rgb_to_hsv(np.asarray(rgb[:3], dtype=float))[0]
    d = np.abs(hsv[..., 0] - h0)
    d = np.minimum(d, 1.0 - d)
    return (d < hue_tol) & (hsv[..., 1] > min_sat) & (hsv[..., 2] > 0.15)


def masks(hsv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where the hand and where the object are, in an HSV image."""
    hand = hue_mask(hsv, viz.HAND_COLOR, HAND_HUE_TOL, HAND_MIN_SAT)
    obj = hue_mask(hsv, viz.OBJECT_COLOR, OBJECT_HUE_TOL, OBJECT_MIN_SAT)
    return hand, obj


def central(a: np.ndarray) -> np.ndarray:
    h, w = a.shape[:2]
    return a[h // 6 : 5 * h // 6, w // 6 : 5 * w // 6]


def border(a: np.ndarray) -> np.ndarray:
    """Strips along the left, right and bottom edges (the legend and controls are on top)."""
    h, w = a.shape[:2]
    return np.concatenate(
        [a[:, : w // 20].ravel(), a[:, -w // 20 :].ravel(), a[-h // 20 :, :].ravel()]
    )


def test_colours_are_told_apart():
    """The constants the test relies on: far apart in hue, and saturated enough."""
    hsv = mcolors.rgb_to_hsv(np.array([viz.HAND_COLOR, viz.OBJECT_COLOR]))
    dh = abs(hsv[0, 0] - hsv[1, 0])
    assert min(dh, 1 - dh) > 0.3
    assert hsv[0, 1] > 2 * HAND_MIN_SAT and hsv[1, 1] > 2 * OBJECT_MIN_SAT
    # the background is grey, so it counts as neither
    bg = np.array(viz.BACKGROUND_COLORS)[None]
    hand, obj = masks(hsv_of(bg))
    assert not hand.any() and not obj.any()


@pytest.fixture(scope="module")
def final_shot(grasps, tmp_path_factory) -> tuple[Path, np.ndarray, np.ndarray]:
    """The exported tripod grasp, the browser's screenshot of it and its HSV."""
    d = tmp_path_factory.mktemp("browser")
    html = viz.export_html(grasps[0], d / "tripod.html")
    img = screenshot(html, d / "tripod.png", d / "profile")
    return html, img, hsv_of(img)


@needs_chromium
def test_browser_draws_hand_and_object(final_shot):
    _, img, hsv = final_shot
    hand, obj = masks(hsv)
    c_hand, c_obj = central(hand), central(obj)
    print(f"central region: hand {c_hand.mean():.3f}, object {c_obj.mean():.3f} "
          f"({c_hand.sum()} and {c_obj.sum()} of {c_hand.size} pixels)")  # fmt: skip
    assert c_hand.mean() > 0.08
    assert c_obj.mean() > 0.03
    # the background is neutral: what was counted is the scene
    assert border(hand).mean() < 0.01 and border(obj).mean() < 0.01
    # the contact markers (CONTACT_COLOR, drawn over everything): small dark discs
    dark = central(img.max(axis=2) < 0.2)
    # the arrows: finger normals and object directions, in their colours
    normals = central(hue_mask(hsv, viz.NORMAL_COLOR, 0.03, 0.5))
    directions = central(hue_mask(hsv, viz.DIRECTION_COLOR, 0.05, 0.5))
    print(f"markers {dark.sum()}, normal arrows {normals.sum()}, "
          f"direction arrows {directions.sum()} pixels")  # fmt: skip
    assert dark.sum() > 3 * 50
    assert normals.sum() > 3 * 50 and directions.sum() > 3 * 20


@needs_chromium
def test_browser_plays_the_animation(final_shot, tmp_path):
    """Seeking the animation to t = 0 shows the hand where the reach starts."""
    html, _, final = final_shot
    start = tmp_path / "start.html"
    start.write_text(
        html.read_text().replace("</body>", "<script>viewer.animator.seek(0);</script>\n</body>")
    )
    final_hand, final_obj = masks(final)
    start_img = screenshot(start, tmp_path / "start.png", tmp_path / "profile")
    start_hand, start_obj = masks(hsv_of(start_img))
    assert start_hand.mean() > 0.02  # the hand is still in view
    overlap = (start_hand & final_hand).sum() / (start_hand | final_hand).sum()
    print(f"hand at t = 0 vs final: overlap {overlap:.2f}")
    assert overlap < 0.75  # it moved
    # the object does not move: it is drawn where it was (the hand occludes a little)
    obj_overlap = (start_obj & final_obj).sum() / (start_obj | final_obj).sum()
    assert obj_overlap > 0.4


@needs_chromium
def test_browser_shows_two_results_side_by_side(grasps, tmp_path):
    html = viz.export_html(grasps, tmp_path / "two.html")
    img = screenshot(html, tmp_path / "two.png", tmp_path / "profile")
    hand, obj = masks(hsv_of(img))
    w = img.shape[1]
    for side in (slice(0, w // 2), slice(w // 2, w)):
        assert hand[:, side].mean() > 0.04
        assert obj[:, side].mean() > 0.01
