"""The Python API: formcheck.inspect on paths and on objects gives the same JSON."""

import json

import numpy as np
import pytest

import formcheck
from formcheck.files.scene_files import write_scene
from formcheck.synth import Deviations, SceneOptions, generate


def test_api_objects_and_paths_agree(tmp_path, design, camera, ideal_scene):
    r1 = formcheck.inspect(ideal_scene.image, design, camera)
    p = write_scene(ideal_scene, tmp_path / "s", force=False)
    r2 = formcheck.inspect(p["image"], p["design"], p["camera"])
    d1, d2 = r1.to_dict(), r2.to_dict()
    assert d1["verdict"] == d2["verdict"]
    assert np.isclose(d1["width"]["deviation_mm"], d2["width"]["deviation_mm"], atol=1e-3)
    json.dumps(d1, allow_nan=False)  # strictly JSON
    assert r1.verdict in ("pass", "fail", "inconclusive")


def test_api_accepts_colour_and_dict(design, camera, ideal_scene):
    import cv2

    bgr = cv2.cvtColor(ideal_scene.image, cv2.COLOR_GRAY2BGR)
    r = formcheck.inspect(bgr, design.to_dict(), camera)
    assert r.verdict == "pass"


def test_false_pass_never_on_out_of_tolerance(design, camera):
    # sides a little beyond tolerance, in noise: never "pass"
    rng = np.random.default_rng(7)
    for k in range(6):
        off = rng.uniform(5.3, 7.0) * rng.choice([-1, 1])
        rot = rng.uniform(1.05, 1.6) * rng.choice([-1, 1])
        dev = Deviations(
            offsets_mm=(0, off, 0, 0) if k % 2 else (0, 0, 0, 0),
            rotations_deg=(0, 0, 0, 0) if k % 2 else (0, 0, rot, 0),
        )
        sc = generate(design, camera, dev, options=SceneOptions(noise=5.0, seed=k))
        r = formcheck.inspect(sc.image, design, camera)
        assert r.verdict != "pass", (k, r.reasons)


def _pairs(design, camera, params=None):
    """(measured, true, U) of every reported deviation over 24 noisy scenes (seeded): 240 values."""
    rng = np.random.default_rng(2024)
    pairs = []
    for k in range(24):
        dev = Deviations(
            offsets_mm=tuple(rng.uniform(-3, 3, 4)),
            rotations_deg=tuple(rng.uniform(-0.8, 0.8, 4)),
            placement_mm=tuple(rng.uniform(-30, 30, 2)),
        )
        sc = generate(
            design,
            camera,
            dev,
            options=SceneOptions(noise=float(rng.uniform(3, 12)), seed=k, blur_px=float(rng.uniform(0.5, 1.2))),
        )
        rep = formcheck.inspect(sc.image, design, camera, detector_params=params).to_dict()
        t = sc.truth
        pairs += [
            (rep["width"]["deviation_mm"], t["width_deviation_mm"], rep["width"]["uncertainty"]["U_mm"]),
            (rep["height"]["deviation_mm"], t["height_deviation_mm"], rep["height"]["uncertainty"]["U_mm"]),
        ]
        for name, s in rep["sides"].items():
            pairs.append((s["offset_mm"], t["sides"][name]["offset_mm"], s["uncertainty"]["offset_mm"]))
            pairs.append(
                (
                    s["orientation_deviation_deg"],
                    t["sides"][name]["orientation_deviation_deg"],
                    s["uncertainty"]["orientation_deg"],
                )
            )
    assert len(pairs) == 240
    return pairs


@pytest.fixture(scope="module")
def coverage_pairs(design, camera):
    return _pairs(design, camera)


def _coverage(pairs) -> float:
    return sum(abs(m - tr) <= U for m, tr, U in pairs) / len(pairs)


# U is stated for k = 2 (about 95 %). For 240 independent values the binomial 99 % interval of the
# fraction within U is 0.9125 to 0.983 (219 to 236 of 240); the values of one scene are correlated,
# so the bounds are widened a little: 0.88 to 0.99 (at most 237 of 240).
def test_uncertainty_covers_truth_95_percent(coverage_pairs):
    """Over many noisy scenes, about 95 % of true deviations lie within ±U of the measured ones: not fewer."""
    frac = _coverage(coverage_pairs)
    assert frac >= 0.88, frac  # U is not dishonest


def test_the_random_part_of_u_is_calibrated_two_sided(design, camera):
    """Without the bias floor (``systematic_px``, for the biases of real images that do not average
    out along a side, which these scenes do not have: a symmetric blur, the exact transfer curve),
    U holds the edge points' noise, its correlation and the edge's wander beyond the noise: about
    95 % within U, neither fewer nor many more, and the 95th percentile of error / U near 1."""
    pairs = _pairs(design, camera, {"systematic_px": 0.0})
    frac = _coverage(pairs)
    assert 0.88 <= frac <= 0.99, frac
    ratio = sorted(abs(m - tr) / U for m, tr, U in pairs)
    assert 0.6 <= ratio[int(0.95 * len(ratio))] <= 1.6, ratio[int(0.95 * len(ratio))]


@pytest.mark.xfail(
    strict=True,
    reason=(
        "U is inflated on generated scenes with the default bias floor: 240 of 240 true deviations lie within U; "
        "the largest error is 0.68 U and the 95th percentile 0.30 U. The floor GuidedParams.systematic_px (0.05 px "
        "on every side offset, not reduced by averaging) is calibrated on the photoreal dev_factory scenes (92 % "
        "within U; 0.02 px gives 85 %); these scenes have none of those biases, and without it U is calibrated "
        "(test_the_random_part_of_u_is_calibrated_two_sided). An observable that tells the two apart is not found yet"
    ),
)
def test_uncertainty_is_not_inflated(coverage_pairs):
    """Not many more than 95 % within U either: coverage far above the claim means U is inflated."""
    frac = _coverage(coverage_pairs)
    assert frac <= 0.99, frac  # at most 237 of 240 (binomial 99 % upper bound 0.983, widened for correlation)
    ratio = sorted(abs(m - tr) / U for m, tr, U in coverage_pairs)
    assert ratio[int(0.95 * len(ratio))] >= 0.6, ratio[int(0.95 * len(ratio))]  # the 95th percentile near 1 U


def test_api_rejects_non_8bit_arrays(design, camera, ideal_scene):
    import pytest

    from formcheck.errors import ImageError

    with pytest.raises(ImageError, match="uint"):
        formcheck.inspect(ideal_scene.image.astype(np.float32), design, camera)
    with pytest.raises(ImageError, match="shape"):
        formcheck.inspect(np.zeros((10, 10, 2), np.uint8), design, camera)


def test_the_plan_made_while_decoding_changes_nothing(tmp_path, monkeypatch, ideal_scene):
    """The detector's pixel-free work is made while the image decodes; where that fails, the detector
    does it itself: the same report either way, and with no plan at all."""
    import formcheck.pipeline as pl

    p = write_scene(ideal_scene, tmp_path / "s", force=False)
    made = []
    planner = pl.get_planner("guided")
    monkeypatch.setattr(pl, "get_planner", lambda name: lambda *a, **k: made.append(1) or planner(*a, **k))
    planned = formcheck.inspect(p["image"], p["design"], p["camera"]).to_dict()
    assert made == [1]

    def broken(*a, **k):
        raise RuntimeError("no plan")

    monkeypatch.setattr(pl, "get_planner", lambda name: broken)
    unplanned = formcheck.inspect(p["image"], p["design"], p["camera"]).to_dict()
    monkeypatch.setattr(pl, "get_planner", lambda name: None)
    plain = formcheck.inspect(p["image"], p["design"], p["camera"]).to_dict()
    for r in (unplanned, plain):
        assert r["verdict"] == planned["verdict"]
        for side, s in planned["sides"].items():
            assert r["sides"][side]["offset_mm"] == s["offset_mm"]
            assert r["sides"][side]["uncertainty"] == s["uncertainty"]


def test_a_jpeg_measured_while_it_decodes_gives_the_report_of_one_decoded_whole(tmp_path, monkeypatch, design, camera):
    """The guided detector starts on the rows decoded so far (:class:`formcheck.files.ImageReading`):
    the same report as with the image decoded whole first, and as with the decoded array."""
    import cv2

    import formcheck.pipeline as pl

    sc = generate(
        design, camera, Deviations(offsets_mm=(1.0, 0.0, -1.5, 0.0)), options=SceneOptions(kind="realistic", seed=3)
    )
    p = write_scene(sc, tmp_path / "s", force=False)
    jpg = tmp_path / "scene.jpg"
    jpg.write_bytes(cv2.imencode(".jpg", sc.image, [cv2.IMWRITE_JPEG_QUALITY, 90])[1].tobytes())
    assert formcheck.files.ImageReading(jpg).rows is not None  # this JPEG does decode row by row

    def report(image):
        r = formcheck.inspect(image, p["design"], p["camera"]).to_dict()
        r.pop("provenance")
        return r

    rows = report(jpg)
    monkeypatch.setattr(pl, "reads_rows", lambda name: False)
    assert report(jpg) == rows
    assert report(formcheck.files.read_image(jpg)) == rows


def test_a_blank_image_is_inconclusive_and_says_so(tmp_path, design, camera):
    import cv2

    p = write_scene(generate(design, camera, Deviations()), tmp_path / "s", force=False)
    for name in ("blank.jpg", "blank.png"):
        cv2.imwrite(str(tmp_path / name), np.full(camera.image_size[::-1], 117, np.uint8))
        r = formcheck.inspect(tmp_path / name, p["design"], p["camera"]).to_dict()
        assert r["verdict"] == "inconclusive", name
        assert "the image is blank (no contrast at all)" in json.dumps(r), name
