"""The guided detector on scenes from a renderer that is not ours (``../shared/scenes``).

``dev_factory``: 24 path-traced factory pallets (sRGB JPEG, per-side finishes, fixed steel edge,
magnets, shadows, tilted camera); ``dev_ideal``: 12 flat-shaded sRGB PNGs of the paper's protocol.
Errors are against each scene's ``truth.json``; the bounds are the ones stated in docs/benchmarks.md.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import formcheck

SCENES = Path(__file__).resolve().parents[3] / "shared" / "scenes"
SIDES = ("top", "right", "bottom", "left")


def _run(set_name):
    root = SCENES / set_name
    if not (root / "manifest.json").is_file():
        pytest.skip(f"shared scenes not available: {root}")
    rows = []
    for c in json.loads((root / "manifest.json").read_text())["cases"]:
        d = root / c["case"]
        t = json.loads((d / "truth.json").read_text())
        r = formcheck.inspect(d / t["image"], d / "design.json", d / "camera.yaml", command="test")
        rows.append((t, r.verdict, r.to_dict()))
    return rows


def _errors(rows):
    err, cov = [], []
    for t, _, rep in rows:
        dv = t["deviations"]
        pairs = []
        if rep["width"] is not None:
            pairs += [(rep["width"]["deviation_mm"] - dv["width_mm"], rep["width"]["uncertainty"]["U_mm"], "w"),
                      (rep["height"]["deviation_mm"] - dv["height_mm"], rep["height"]["uncertainty"]["U_mm"], "h")]
            pairs += [(rep["sides"][s]["orientation_deviation_deg"] - dv["orientation_deg"][s],
                       rep["sides"][s]["uncertainty"]["orientation_deg"], "o") for s in SIDES]
        for e, U, k in pairs:
            err.append((k, e))
            cov.append(abs(e) <= U)
    return err, cov


@pytest.fixture(scope="module")
def factory():
    return _run("dev_factory")


def test_photoreal_no_wrong_edge_and_no_false_pass(factory):
    measured = [rep for _, _, rep in factory if rep["width"] is not None]
    # today 17 of 24: the rest are inconclusive with the reason (ambiguous edges, disagreeing roles)
    assert len(measured) >= 17, len(measured)
    err, _ = _errors(factory)
    dims = np.array([e for k, e in err if k in "wh"])
    assert np.all(np.abs(dims) < 5.0), dims  # an error of centimetres is another edge
    for t, verdict, _ in factory:
        if t["expected"] in ("fail", "not-pass"):
            assert verdict != "pass", t["case"]


def test_photoreal_accuracy(factory):
    err, _ = _errors(factory)
    w = np.abs([e for k, e in err if k == "w"])
    h = np.abs([e for k, e in err if k == "h"])
    o = np.abs([e for k, e in err if k == "o"])
    # the targets (today: 0.060 / 0.067 mm MAE, 0.30 mm max, 0.004°)
    assert w.mean() <= 0.1 and h.mean() <= 0.1, (w.mean(), h.mean())
    assert max(w.max(), h.max()) <= 0.3, (w.max(), h.max())
    assert o.mean() <= 0.005, o.mean()


def test_photoreal_uncertainty_covers_truth_two_sided(factory):
    _, cov = _errors(factory)
    frac = float(np.mean(cov))
    # 95 % nominal (k = 2); neither dishonest (< 90 %) nor useless (> 98 %)
    assert 0.90 <= frac <= 0.98, frac


def test_flat_srgb_scenes_have_no_gamma_bias():
    rows = _run("dev_ideal")
    err, _ = _errors(rows)
    dims = np.array([e for k, e in err if k in "wh"])
    assert len(dims) == 2 * len(rows)
    assert np.abs(dims).mean() <= 0.01, dims
    assert abs(dims.mean()) <= 0.01, dims.mean()  # measured in linear light: no inward bias
