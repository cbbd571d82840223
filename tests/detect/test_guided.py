"""Accuracy of the default detector on generated scenes, against ground truth."""

import numpy as np
import pytest

import formcheck
from formcheck.detect import get_detector
from formcheck.measure import Tolerances, deviation_vector
from formcheck.report import build_report
from formcheck.synth import Deviations, SceneOptions, default_camera, generate


def _errors(scene, detector="guided", **params):
    det = get_detector(detector)(scene.image, scene.camera, scene.design, **params)
    m = det.contours["outline"]
    assert m.ok, m.reason
    truth = np.array(scene.truth["corners_mm"]["outline"])
    return deviation_vector(m.corners_mm, scene.design.outline.corners_mm) - deviation_vector(
        truth, scene.design.outline.corners_mm
    ), det


def test_ideal_scene_sub_tenth_mm(ideal_scene):
    err, det = _errors(ideal_scene)
    assert np.all(np.abs(err[[8, 9]]) < 0.1), err  # width, height
    assert np.all(np.abs(err[:4]) < 0.1), err  # offsets
    assert np.all(np.abs(err[4:8]) < 0.005), err  # orientation, degrees
    assert det.diagnostics["polarity"] == "rising"


@pytest.mark.parametrize(
    "dist, tilt", [((-0.12, 0.04, 0.0005, -0.0003, 0.0), (0.0, 0.0)), ((0, 0, 0, 0, 0), (8.0, 4.0))]
)
def test_distortion_and_off_nadir(design, dist, tilt):
    cam = default_camera(design, image_size=(1296, 972), dist=dist, tilt_deg=tilt)
    sc = generate(
        design, cam, Deviations(offsets_mm=(0, 4, 0, 0), rotations_deg=(0, 0, 0, -1.2), placement_mm=(-35, 25))
    )
    err, det = _errors(sc)
    assert np.all(np.abs(err[4:8]) < 0.01), err
    # where a profile's inner face is seen edge-on (camera above that side) the detector says so
    # and widens U; elsewhere the error stays under 0.1 mm
    rep = build_report(design, cam, det, Tolerances()).to_dict()
    for k, name in enumerate(("top", "right", "bottom", "left")):
        U = rep["sides"][name]["uncertainty"]["offset_mm"]
        assert abs(err[k]) < max(0.1, U), (name, err[k], U)
    for key, k in (("width", 8), ("height", 9)):
        assert abs(err[k]) < max(0.1, rep[key]["uncertainty"]["U_mm"]), (key, err[k])


def test_noise_keeps_accuracy(design, camera):
    sc = generate(
        design, camera, Deviations(rotations_deg=(0.5, -0.8, 0.2, 1.5)), options=SceneOptions(noise=4.0, seed=2)
    )
    err, det = _errors(sc)
    assert np.all(np.abs(err[[8, 9]]) < 0.3), err
    assert np.all(np.abs(err[4:8]) < 0.02), err


def test_wrong_polarity_forced_fails_loudly_or_differs(design, camera, ideal_scene):
    # forcing the wrong polarity locks onto other edges: sizes are tens of mm off, never silently right
    det = get_detector("guided")(ideal_scene.image, camera, design, polarity="falling")
    m = det.contours.get("outline")
    assert m is not None or "not found" in det.reason
    if m is not None and m.ok:
        v = deviation_vector(m.corners_mm, design.outline.corners_mm)
        assert abs(v[8]) > 10 or abs(v[9]) > 10


def test_empty_table_is_not_found(design, camera):
    img = np.full((camera.image_size[1], camera.image_size[0]), 120, np.uint8)
    img = (img + np.random.default_rng(0).normal(0, 3, img.shape)).clip(0, 255).astype(np.uint8)
    det = get_detector("guided")(img, camera, design)
    assert det.reason is not None or not det.contours["outline"].ok


def test_openings_are_measured():
    from formcheck.design import Contour, rectangle_design
    from formcheck.synth import OpeningDeviation

    op = Contour("W1", np.array([[800, 400], [1400, 400], [1400, 1000], [800, 1000]], float), True)
    d = rectangle_design(3000, 1500, 200, openings=[op])
    cam = default_camera(d, image_size=(1296, 972))
    sc = generate(
        d, cam, Deviations(offsets_mm=(0, 1, 0, 0)), openings={"W1": OpeningDeviation((3.0, -2.0), (1, 0, 0, 0.5))}
    )
    det = get_detector("guided")(sc.image, cam, d)
    m = det.contours["W1"]
    assert m.ok, m.reason
    truth = np.array(sc.truth["corners_mm"]["W1"])
    rep = build_report(d, cam, det, Tolerances()).to_dict()
    o = rep["openings"][0]
    t = sc.truth["openings"]["W1"]
    # the camera is 100 mm beside the opening's right side: that face is seen edge-on, U covers it
    assert abs(o["width"]["deviation_mm"] - t["width_deviation_mm"]) <= o["width"]["uncertainty"]["U_mm"]
    assert abs(o["height"]["deviation_mm"] - t["height_deviation_mm"]) < 0.15
    assert abs(o["position_y"]["deviation_mm"] - t["position_deviation_mm"][1]) < 0.15
    assert np.max(np.abs(m.corners_mm - truth)[:, 1]) < 0.15


def test_robust_fit_keeps_the_majority_and_flags_a_displaced_stretch():
    from formcheck.detect.linefit import robust_line

    rng = np.random.default_rng(0)
    u = np.linspace(20, 2980, 990)
    for shift in (1.5, 6.0):
        v = rng.normal(0, 0.03, len(u))
        v[(u > 800) & (u < 2150)] += shift
        fit = robust_line(u, v, np.ones(len(u), bool), 1.5)
        assert abs(fit["beta"][0]) < 0.05  # the line follows the 55 % majority, not a compromise
        frac, off = fit["off_line"]
        assert 0.4 < frac < 0.5 and abs(off - shift) < 0.1


def test_displaced_stretch_of_a_side_is_never_a_pass(design, camera):
    sc = generate(design, camera, Deviations())
    img = sc.image.copy()
    # push the middle third of the right side's edge 2 px (about 6 mm) outward
    top = camera.project([[3000, 500, -200]])[0]
    bot = camera.project([[3000, 1000, -200]])[0]
    x = int(round(top[0]))
    rows = slice(int(top[1]), int(bot[1]))
    img[rows, x - 30 : x + 30] = np.roll(img[rows, x - 30 : x + 30], 2, axis=1)
    r = formcheck.inspect(img, design, camera)
    assert r.verdict != "pass"
    assert any("side right" in x and "off the straight line" in x for x in r.reasons), r.reasons


def test_profile_height_from_the_parallax_of_top_edge_and_foot(design, camera, ideal_scene):
    """Where the inner top edge and the inner foot are both measured, the profile height follows from
    their parallax: it equals the rendered one, and a design that states a thicker panel shows it."""
    import formcheck
    from formcheck.design import Design

    rep = formcheck.inspect(ideal_scene.image, design, camera).to_dict()
    heights = [s["profile_height"] for s in rep["sides"].values() if s.get("profile_height")]
    assert len(heights) >= 2
    for h in heights:
        assert abs(h["measured_mm"] - 200.0) <= max(0.5, h["uncertainty"]["U_mm"]), h
        assert h["in_verdict"] is False and h["tolerance"] == {"lower_mm": -2.0, "upper_mm": 0.0}
    # the same image judged against a 206 mm design: the profiles are 6 mm short of it
    thick = Design(design.panel_id, design.outline, 206.0, design.openings)
    rep = formcheck.inspect(ideal_scene.image, thick, camera).to_dict()
    heights = [s["profile_height"] for s in rep["sides"].values() if s.get("profile_height")]
    assert heights and all(abs(h["deviation_mm"] + 6.0) <= max(1.0, h["uncertainty"]["U_mm"]) for h in heights), heights
    assert all(h["status"] == "fail" for h in heights if h["uncertainty"]["U_mm"] < 3.0)


def test_an_opening_that_is_not_there_is_not_measured(design, camera):
    """The design has a box-out the pallet does not: the opening is not measured on some other edge."""
    import formcheck
    from formcheck.design import Contour, rectangle_design
    from formcheck.synth import Deviations, generate

    sc = generate(design, camera, Deviations())
    op = Contour("W1", np.array([[800, 400], [1400, 400], [1400, 1000], [800, 1000]], float), is_opening=True)
    with_opening = rectangle_design(3000, 1500, 200, panel_id="T1", openings=(op,))
    r = formcheck.inspect(sc.image, with_opening, camera)
    (o,) = r.to_dict()["openings"]
    assert r.verdict == "inconclusive" and o["status"] == "inconclusive" and "width" not in o
    assert any("opening W1 not measured" in x for x in r.reasons)


def test_a_designed_profile_width_is_used_even_outside_the_search_range(camera, ideal_scene):
    """The design's `profile_width_mm` carries the outer top edge; a width outside the default
    search range (20-150 mm) works the same."""
    from formcheck.design import Design, rectangle_design

    d = rectangle_design(3000, 1500, 200, panel_id="T1")
    with_w = Design(d.panel_id, d.outline, d.thickness_mm, d.openings, profile_width_mm=60.0)
    det = get_detector("guided")(ideal_scene.image, camera, with_w)
    assert det.diagnostics["profile_width_source"] == "design"
    used = [s.get("edges_used") for s in det.diagnostics["sides"]["outline"].values()]
    assert sum("outer top edge" in (u or []) for u in used) >= 2, used
    # forcing the search range away from 60 mm does not matter when the design states it
    det2 = get_detector("guided")(
        ideal_scene.image, camera, with_w, min_profile_width_mm=100.0, max_profile_width_mm=150.0
    )
    assert np.allclose(det2.contours["outline"].x, det.contours["outline"].x, atol=1e-6)


def test_a_plan_made_beforehand_gives_the_same_measurement(design, camera, ideal_scene):
    """``plan()`` is the pixel-free part of ``detect()`` (made while the image decodes): handed back,
    the measurement is the same to the bit; a plan made for another camera, design or parameters is
    refused, never used."""
    from formcheck.detect.guided import detect, plan

    img = ideal_scene.image
    ref = detect(img, camera, design)
    got = detect(img, camera, design, plan=plan(camera, design))
    np.testing.assert_array_equal(got.contours["outline"].x, ref.contours["outline"].x)
    np.testing.assert_array_equal(got.contours["outline"].cov_x, ref.contours["outline"].cov_x)
    other = default_camera(design, image_size=camera.image_size, tilt_deg=(1.0, 0.0))
    for pl, kw in ((plan(other, design), {}), (plan(camera, design, coarse_search_mm=40.0), {})):
        with pytest.raises(ValueError, match="plan was made for another"):
            detect(img, camera, design, plan=pl, **kw)


def test_an_image_still_decoding_gives_the_same_measurement(design, camera):
    """``ready=``: the detector reads no row before ``ready`` said it is final. Rows are handed over
    only when asked for (the rest is noise, unlike any scene): the measurement is the same to the
    bit (the fine fits made ahead while the rows decode included), and the outline's first side is
    measured before the last rows are asked for."""
    from formcheck.detect.guided import detect

    sc = generate(
        design,
        camera,
        Deviations(offsets_mm=(1.0, -2.0, 0.5, 0.0), rotations_deg=(0.1, 0.0, -0.2, 0.0)),
        options=SceneOptions(kind="realistic", seed=5),
    )
    img = sc.image
    H = img.shape[0]
    lazy = np.random.default_rng(0).integers(0, 256, img.shape, dtype=np.uint8)
    asked = []

    def ready(n):
        done = max(asked, default=0)
        n = min(n, H)
        asked.append(n)
        if n > done:
            lazy[done:n] = img[done:n]

    ref = detect(img, camera, design)
    got = detect(lazy, camera, design, ready=ready)
    np.testing.assert_array_equal(got.contours["outline"].x, ref.contours["outline"].x)
    np.testing.assert_array_equal(got.contours["outline"].cov_x, ref.contours["outline"].cov_x)
    assert got.diagnostics["sides"] == ref.diagnostics["sides"]
    assert max(asked) == H
    assert asked[0] < 0.6 * H, asked  # the top side's bands end well above the image's bottom
