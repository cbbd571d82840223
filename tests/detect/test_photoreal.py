"""The guided detector on scenes from a renderer that is not ours (``../shared/scenes``).

``dev_factory``: 24 path-traced factory pallets (sRGB JPEG, per-side finishes, fixed steel edge,
magnets, shadows, tilted camera); ``dev_ideal``: 12 flat-shaded sRGB PNGs of the paper's protocol.
Errors are against each scene's ``truth.json`` (:func:`formcheck.devtools.photoreal.photoreal`, which also
writes these figures into docs/benchmarks.md); the bounds are stated with each assertion.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from formcheck.devtools.photoreal import photoreal

SCENES = Path(__file__).resolve().parents[3] / "shared" / "scenes"


def _run(set_name):
    r = photoreal(SCENES / set_name)
    if r is None:
        pytest.skip(f"shared scenes not available: {SCENES / set_name}")
    return r


@pytest.fixture(scope="module")
def factory():
    return _run("dev_factory")


def test_photoreal_no_wrong_edge_and_no_false_pass(factory):
    s = factory["summary"]
    # today 23 of 24: 007 is inconclusive with the reason (its top side and its right side each with
    # two explanations that neither the edges nor the faces tell apart)
    assert s["measured"] >= 23, s
    assert s["wrong_edges"] == 0, s  # an error of centimetres is another edge
    assert s["sides_wrong_edge"] == 0 and s["sides_measured"] >= 85, s  # also in the cases not fully measured
    assert s["false_passes"] == 0, s
    for c in factory["cases"]:
        if c["expected"] in ("fail", "not-pass"):
            assert c["verdict"] != "pass", c["case"]


def test_photoreal_accuracy(factory):
    s = factory["summary"]
    # the targets (today: 0.060 / 0.067 mm MAE, 0.30 mm max, 0.004°)
    assert s["mae_w_mm"] <= 0.1 and s["mae_h_mm"] <= 0.1, s
    assert s["max_mm"] <= 0.31, s
    assert s["mae_o_deg"] <= 0.005, s


def test_photoreal_uncertainty_covers_truth_two_sided(factory):
    frac = factory["summary"]["within_U"]
    # 95 % nominal (k = 2); neither dishonest (< 90 %) nor useless (> 98 %)
    assert 0.90 <= frac <= 0.98, frac


def test_flat_srgb_scenes_have_no_gamma_bias():
    r = _run("dev_ideal")
    s = r["summary"]
    assert s["measured"] == s["cases"], s
    assert s["mae_w_mm"] <= 0.01 and s["mae_h_mm"] <= 0.01, s
    assert abs(s["bias_mm"]) <= 0.01, s  # measured in linear light: no inward bias
    dims = np.array([e for c in r["cases"] for k, e, _ in c["errors"] if k in "wh"])
    assert len(dims) == 2 * s["cases"]
