"""Tests of the realistic pallet-scene renderer (formcheck.synth.realistic)."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from formcheck.design import SIDE_NAMES, rectangle_design
from formcheck.synth import Deviations, SceneOptions, default_camera, generate
from formcheck.synth.realistic import Occluder, RealisticOptions

DESIGN = rectangle_design(3000, 1500, 200)
CAM = default_camera(DESIGN, image_size=(1296, 972))
DEV = Deviations(offsets_mm=(2.0, -3.0, 1.0, 4.0), placement_mm=(5.0, -3.0))
#: camera effects off: the image is the exact rendering, quantised
CLEAN = {"blur_px": 0.0, "read_noise_dn": 0.0, "shot_noise_gain_dn": 0.0, "jpeg_quality": None}
#: everything but the formwork off
BARE = dict(CLEAN, table_texture=False, plotter_lines=False, rebar=False, n_embedded=0, n_magnets=0, shadows=False,
            formwork_texture=False, profile_residue=False, light_range=(1.0, 1.0), vignetting=0.0)


def scene(seed=0, dev=DEV, **realistic):
    return generate(DESIGN, CAM, dev, options=SceneOptions(kind="realistic", seed=seed, realistic=realistic))


def outline_px(sc, n=200):
    """The true inner top edge (z = -thickness) projected, a closed polyline (4 n, 2)."""
    c = np.asarray(sc.truth["corners_mm"]["outline"])
    t = np.linspace(0, 1, n, endpoint=False)[:, None]
    pts = np.concatenate([c[i] * (1 - t) + c[(i + 1) % 4] * t for i in range(4)])
    return sc.camera.project(np.column_stack([pts, np.full(len(pts), -sc.design.thickness_mm)]))


def side_points_px(sc, side, s):
    """Points at fractions ``s`` along a side's true inner top edge, projected."""
    c = np.asarray(sc.truth["corners_mm"]["outline"])
    i = SIDE_NAMES.index(side)
    pts = c[i] + np.outer(s, c[(i + 1) % 4] - c[i])
    return sc.camera.project(np.column_stack([pts, np.full(len(pts), -sc.design.thickness_mm)]))


def edge_errors(sc, side, n=60, bias_px=0.0):
    """Edge position measured across the inner top edge minus its true projection, px.

    The default camera looks straight down and the scene has no rotation, so every side is a
    row or a column of the image. Along a line across the edge the top face covers a fraction
    ``alpha`` of each pixel; with the plateaus on either side taken two pixels away, the edge
    position is exact for the renderer's pixel ramp (the integral of the coverage).
    """
    img = sc.image.astype(float)
    t = sc.design.thickness_mm
    c = np.asarray(sc.truth["corners_mm"]["outline"])
    i = SIDE_NAMES.index(side)
    a, b = c[i], c[(i + 1) % 4]
    pa, pb = sc.camera.project(np.array([[*a, -t], [*b, -t]]))
    vertical = abs(pb[0] - pa[0]) < abs(pb[1] - pa[1])
    nrm = np.array([(b - a)[1], -(b - a)[0]]) / np.linalg.norm(b - a)
    mid = 0.5 * (a + b)
    q = sc.camera.project(np.array([[*mid, -t], [*(mid + 20 * nrm), -t]]))
    outward = q[1] - q[0]
    errs = []
    for s in np.linspace(0.1, 0.9, n):
        if vertical:
            row = int(round(pa[1] + s * (pb[1] - pa[1])))
            e_true = pa[0] + (row - pa[1]) * (pb[0] - pa[0]) / (pb[1] - pa[1])
            prof, top_high = img[row, :], outward[0] > 0
        else:
            col = int(round(pa[0] + s * (pb[0] - pa[0])))
            e_true = pa[1] + (col - pa[0]) * (pb[1] - pa[1]) / (pb[0] - pa[0])
            prof, top_high = img[:, col], outward[1] > 0
        e_true += bias_px
        k0 = int(round(e_true))
        k = np.arange(k0 - 1, k0 + 2)
        lo, hi = prof[k0 - 2], prof[k0 + 2]
        if top_high:
            e = k[-1] + 0.5 - np.sum((prof[k] - lo) / (hi - lo))
        else:
            e = k[0] - 0.5 + np.sum((prof[k] - hi) / (lo - hi))
        errs.append(e - e_true)
    return np.array(errs)


# ------------------------------------------------------------------ options
def test_unknown_option_key_raises_naming_it():
    with pytest.raises(ValueError, match="rebar_colour"):
        RealisticOptions.from_overrides({"rebar_colour": 3})
    with pytest.raises(ValueError, match="no_such_option"):
        scene(no_such_option=1)


def test_bad_option_values_raise():
    with pytest.raises(ValueError):
        RealisticOptions.from_overrides({"missing_profile": "middle"})
    with pytest.raises(ValueError):
        RealisticOptions.from_overrides({"occluders": [{"side": "front", "fraction": 0.3}]})
    with pytest.raises(ValueError):
        RealisticOptions.from_overrides({"jpeg_quality": 0})


def test_overrides_build_frozen_options():
    ro = RealisticOptions.from_overrides({"occluders": [{"side": "top", "fraction": 0.2}], "rebar_spacing_mm": [120, 130]})
    assert ro.occluders == (Occluder("top", 0.2),)
    assert ro.rebar_spacing_mm == (120, 130)
    with pytest.raises(Exception):
        ro.rebar = False  # frozen


# -------------------------------------------------------------- determinism
def test_same_seed_same_image_different_seed_different():
    a, b, c = scene(seed=5), scene(seed=5), scene(seed=6)
    assert a.image.dtype == np.uint8 and a.image.shape == (972, 1296)
    assert np.array_equal(a.image, b.image)
    assert a.truth["scene"] == b.truth["scene"]
    assert np.mean(a.image != c.image) > 0.3
    assert a.jpeg_quality == 85
    json.dumps(a.truth)  # the truth (with the scene description) is JSON-serialisable


def test_jpeg_off_and_features_are_independent():
    a = scene(seed=2, **CLEAN)
    assert a.jpeg_quality is None
    # switching one feature off leaves the others' random draws alone
    b = scene(seed=2, **dict(CLEAN, rebar=False))
    assert a.truth["scene"]["magnets"] == b.truth["scene"]["magnets"]
    assert a.truth["scene"]["shadows"] == b.truth["scene"]["shadows"]


# ------------------------------------------------------------------ geometry
@pytest.mark.parametrize("seed", [0, 1])
def test_inner_top_edge_stays_exact_with_all_clutter(seed):
    sc = scene(seed=seed, **CLEAN)
    for side in SIDE_NAMES:
        err = np.abs(edge_errors(sc, side))
        # a few positions lie in the penumbra of a shadow crossing the edge obliquely
        assert np.median(err) < 0.03, (side, np.median(err))
        assert np.mean(err < 0.05) >= 0.8, (side, np.mean(err < 0.05))


def test_edge_check_detects_a_tenth_of_a_pixel():
    sc = scene(seed=0, **CLEAN)
    for side in SIDE_NAMES:
        assert np.median(np.abs(edge_errors(sc, side, n=20, bias_px=0.1))) > 0.07


def test_clutter_is_there_near_the_edges():
    info = scene(seed=0, **CLEAN).truth["scene"]
    near = [p for p in info["plotter_lines"] if p["kind"] == "near_side"]
    assert len(near) == 2 and all(10 <= p["inset_mm"] <= 40 and 2 <= p["width_mm"] <= 5 for p in near)
    kinds = [s["kind"] for s in info["shadows"]]
    assert kinds.count("crossing") == 2 and "profiles" in kinds
    prof = next(s for s in info["shadows"] if s["kind"] == "profiles")
    assert all(3 <= w <= 20 for w in prof["inset_mm"].values())
    assert len(info["rebar"]) > 10 and len(info["magnets"]) > 3 and len(info["embedded"]) > 0


# --------------------------------------------------------------------- rebar
def test_rebar_bookkeeping_inside_the_projected_edge():
    sc = scene(seed=3, **CLEAN)
    poly = outline_px(sc).astype(np.float32).reshape(-1, 1, 2)
    bars = sc.truth["scene"]["rebar"]
    assert bars
    for bar in bars:
        p = np.asarray(bar["poly_mm"])
        t = np.linspace(0, 1, 40, endpoint=False)[:, None]
        pts = np.concatenate([p[i] * (1 - t) + p[(i + 1) % 4] * t for i in range(4)])
        px = sc.camera.project(np.column_stack([pts, np.full(len(pts), bar["z_mm"])]))
        d = [cv2.pointPolygonTest(poly, (float(x), float(y)), True) for x, y in px]
        assert min(d) > 2.0
        assert 8 <= bar["diameter_mm"] <= 12 and -(50 + 2 * 12) <= bar["z_mm"] <= -30


def test_rebar_pixels_never_reach_the_edge():
    with_bars = scene(seed=4, **CLEAN)
    without = scene(seed=4, **dict(CLEAN, rebar=False))
    diff = np.abs(with_bars.image.astype(int) - without.image.astype(int)) > 0
    assert diff.sum() > 1000
    ys, xs = np.nonzero(diff)
    poly = outline_px(with_bars).astype(np.float32).reshape(-1, 1, 2)
    sel = np.random.default_rng(0).choice(len(xs), min(len(xs), 3000), replace=False)
    d = [cv2.pointPolygonTest(poly, (float(xs[k]), float(ys[k])), True) for k in sel]
    assert min(d) > 1.0


# ----------------------------------------------------------------- occluders
def test_hidden_fraction_matches_what_was_drawn():
    occ = {"occluders": [{"side": "right", "fraction": 0.3, "position": "middle", "kind": "person"}]}
    sc = scene(seed=1, **dict(BARE, **occ))
    hf = sc.truth["scene"]["hidden_fraction"]
    assert hf["right"] == pytest.approx(0.3, abs=0.02)
    assert hf["top"] == hf["bottom"] == hf["left"] == 0.0
    # what is drawn: where the edge is hidden the step across it is gone
    s = (np.arange(400) + 0.5) / 400
    p = side_points_px(sc, "right", s)
    img = sc.image.astype(float)
    x = np.rint(p[:, 0]).astype(int)
    y = np.rint(p[:, 1]).astype(int)
    step = np.abs(img[y, x + 4] - img[y, x - 4])
    hidden_drawn = np.mean(step < 30)
    assert hidden_drawn == pytest.approx(hf["right"], abs=0.02)
    hidden = step < 30
    assert not hidden[:100].any() and not hidden[-100:].any() and hidden[180:220].all()


def test_occluder_including_a_corner():
    occ = {"occluders": [{"side": "top", "fraction": 0.25, "position": "start", "kind": "tool"}]}
    sc = scene(seed=2, **dict(BARE, **occ))
    hf = sc.truth["scene"]["hidden_fraction"]
    assert hf["top"] == pytest.approx(0.25, abs=0.03)
    assert sc.truth["scene"]["visible_fraction"]["top"] == pytest.approx(1 - hf["top"])
    # the side's first corner is under the tool (no step across the edge), its middle is not
    base = scene(seed=2, **BARE)
    p = side_points_px(sc, "top", np.array([0.0, 0.5]))
    x, y = np.rint(p[:, 0]).astype(int), np.rint(p[:, 1]).astype(int)
    img = sc.image.astype(int)
    assert abs(img[y[0] - 4, x[0]] - img[y[0] + 4, x[0]]) < 30
    assert abs(img[y[1] - 4, x[1]] - img[y[1] + 4, x[1]]) > 80
    assert sc.image[y[1] - 4, x[1]] == base.image[y[1] - 4, x[1]]


# ------------------------------------------------------- missing / empty table
def _profile_top_mid_px(sc, side):
    c = np.asarray(sc.truth["corners_mm"]["outline"])
    i = SIDE_NAMES.index(side)
    a, b = c[i], c[(i + 1) % 4]
    nrm = np.array([(b - a)[1], -(b - a)[0]]) / np.linalg.norm(b - a)
    p = 0.5 * (a + b) + 30.0 * nrm  # middle of the 60 mm top face
    q = sc.camera.project(np.array([[*p, -sc.design.thickness_mm]]))[0]
    return int(round(q[1])), int(round(q[0]))


def test_missing_profile_is_not_drawn():
    full = scene(seed=0, **BARE)
    miss = scene(seed=0, **dict(BARE, missing_profile="left"))
    info = miss.truth["scene"]
    assert info["missing_profile"] == "left" and info["visible_fraction"]["left"] == 0.0
    for side in SIDE_NAMES:
        r, c = _profile_top_mid_px(full, side)
        assert full.image[r, c] > 190  # profile tops are bright
        if side == "left":
            assert abs(int(miss.image[r, c]) - 120) < 5  # bare table
        else:
            assert miss.image[r, c] > 190
    # and the left side's inner top edge step is gone all along
    assert np.all(np.abs(edge_errors(full, "left")) < 0.05)
    p = side_points_px(miss, "left", np.linspace(0.1, 0.9, 50))
    x, y = np.rint(p[:, 0]).astype(int), np.rint(p[:, 1]).astype(int)
    assert np.all(np.abs(miss.image[y, x - 4].astype(int) - miss.image[y, x + 4].astype(int)) < 5)


def test_empty_table_has_no_formwork_but_clutter():
    sc = scene(seed=0, empty_table=True)
    info = sc.truth["scene"]
    assert info["empty_table"] is True and info["rebar"] == [] and info["embedded"] == []
    assert all(v == 0.0 for v in info["visible_fraction"].values())
    assert info["magnets"] and info["stains"]
    bare = scene(seed=0, **dict(BARE, empty_table=True))
    assert np.all(np.abs(bare.image.astype(int) - 120) <= 1)  # nothing but a flat table
    full = scene(seed=0, **BARE)
    for side in SIDE_NAMES:
        r, c = _profile_top_mid_px(full, side)
        assert full.image[r, c] > 190 and sc.image[r, c] < 190
