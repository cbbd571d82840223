"""The renderer's geometry must be exact: edges within 0.05 px of their projection."""

import numpy as np
import pytest

from formcheck.design import rectangle_design
from formcheck.synth import Deviations, SceneOptions, default_camera, generate

D = rectangle_design(3000, 1500, 200)


def _crossing(profile, lo, hi):
    """Sub-pixel position (index) where a monotone profile crosses (lo+hi)/2."""
    half = 0.5 * (lo + hi)
    s = np.sign(profile - half)
    k = int(np.nonzero(np.diff(s) != 0)[0][0])
    a, b = profile[k], profile[k + 1]
    return k + (half - a) / (b - a)


@pytest.mark.parametrize("dist, tilt", [((0, 0, 0, 0, 0), (0, 0)), ((-0.15, 0.06, 0, 0, 0), (5.0, -3.0))])
def test_top_edge_lies_on_its_projection(dist, tilt):
    cam = default_camera(D, image_size=(1296, 972), dist=dist, tilt_deg=tilt)
    # blur 0 → box ramp; use a big blur-free check along image columns of the top side
    sc = generate(D, cam, Deviations(rotations_deg=(0.7, 0, 0, 0)), options=SceneOptions(blur_px=0.8))
    img = sc.image.astype(float)
    top = np.array(sc.truth["corners_mm"]["outline"])[:2]
    errs = []
    for t in np.linspace(0.2, 0.8, 9):
        p = top[0] + t * (top[1] - top[0])
        q = cam.project([[p[0], p[1], -200.0]])[0]
        col = int(round(q[0]))
        # the edge at this column: find where the projected edge crosses x = col
        pa = cam.project([[top[0][0], top[0][1], -200.0]])[0]
        pb = cam.project([[top[1][0], top[1][1], -200.0]])[0]
        # refine: points along the true edge, interpolate y at x = col
        ts = np.linspace(0, 1, 4001)
        edge = cam.project(np.column_stack([top[0] + ts[:, None] * (top[1] - top[0]), np.full(len(ts), -200.0)]))
        y_true = np.interp(col, edge[:, 0], edge[:, 1]) if edge[0, 0] < edge[-1, 0] else None
        y0 = int(np.floor(y_true)) - 5
        prof = img[y0:y0 + 11, col]
        y_meas = y0 + _crossing(prof, prof[0], prof[-1])
        errs.append(y_meas - y_true)
        del pa, pb
    # 8-bit quantisation of a blurred edge limits the linear-interpolation crossing to ~0.03 px
    assert np.max(np.abs(errs)) < 0.05, errs


def test_seeded_and_deterministic():
    cam = default_camera(D, image_size=(640, 480))
    a = generate(D, cam, Deviations(), options=SceneOptions(noise=2.0, seed=3)).image
    b = generate(D, cam, Deviations(), options=SceneOptions(noise=2.0, seed=3)).image
    c = generate(D, cam, Deviations(), options=SceneOptions(noise=2.0, seed=4)).image
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_truth_follows_the_definitions():
    cam = default_camera(D, image_size=(640, 480))
    sc = generate(D, cam, Deviations(offsets_mm=(1, 2, 3, 4), placement_mm=(40, -30)))
    assert np.isclose(sc.truth["width_deviation_mm"], 6.0) and np.isclose(sc.truth["height_deviation_mm"], 4.0)
