"""Line fits (:mod:`formcheck.detect.linefit`): the closed-form weighted fit against numpy, and the
robust fit through clutter."""

import numpy as np
import pytest
from numpy_forms import wls_line  # the closed form the kernels' least squares follow

from formcheck.detect._kernels import tukey_irls
from formcheck.detect.linefit import robust_line


@pytest.mark.parametrize("seed", range(5))
def test_wls_line_agrees_with_numpy_polyfit(seed):
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(-1500, 1500, 200))
    y = 0.7 - 0.003 * x + rng.normal(0, 0.2, len(x))
    w = rng.uniform(0.1, 3.0, len(x))
    beta, cov = wls_line(x, y, w)
    # polyfit weighs the residuals (w_i r_i): sqrt of the weights of a weighted sum of squares
    (b, a), pcov = np.polyfit(x, y, 1, w=np.sqrt(w), cov="unscaled")
    np.testing.assert_allclose(beta, [a, b], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(cov, pcov[::-1, ::-1], rtol=1e-9)  # (XᵀWX)⁻¹, in the order (a, b)
    X = np.column_stack([np.ones_like(x), x])
    np.testing.assert_allclose(cov, np.linalg.inv(X.T @ (w[:, None] * X)), rtol=1e-9)


def test_wls_line_is_exact_on_a_line():
    x = np.linspace(0, 10, 7)
    beta, _ = wls_line(x, 2.0 + 0.5 * x, np.ones_like(x))
    np.testing.assert_allclose(beta, [2.0, 0.5], atol=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_robust_line_recovers_a_line_through_30_percent_outliers(seed):
    rng = np.random.default_rng(100 + seed)
    n, sigma, gsd = 1000, 0.05, 1.5  # edge points along a 3 m side, 0.05 mm noise, 1.5 mm per pixel
    u = np.linspace(20, 2980, n)
    a, b = 0.8, 4e-4
    v = a + b * u + rng.normal(0, sigma, n)
    bad = rng.choice(n, int(0.3 * n), replace=False)
    v[bad] = a + b * u[bad] + rng.choice([-1, 1], len(bad)) * rng.uniform(1.0, 20.0, len(bad))  # clutter, scattered
    fit = robust_line(u, v, np.ones(n, bool), gsd)
    assert fit is not None
    line = fit["beta"][0] + fit["beta"][1] * u
    # the fit of ~700 inliers at 0.05 mm: about 0.004 mm standard error at the ends; bound 0.02 mm (5x)
    assert np.max(np.abs(line - (a + b * u))) < 0.02, fit["beta"]
    assert set(fit["inliers"]).isdisjoint(bad)  # every outlier left out (each at least 1 mm = 20 σ off)
    assert 0.68 * n <= fit["n"] <= 0.70 * n
    assert fit["rms"] == pytest.approx(sigma, rel=0.15)
    # the stated covariance is of the right size: the intercept's standard error within a factor 2
    X = np.column_stack([np.ones(fit["n"]), u[fit["inliers"]]])
    se = sigma * np.sqrt(np.linalg.inv(X.T @ X)[0, 0])
    assert 0.5 * se < np.sqrt(fit["cov"][0, 0]) < 2 * se
    assert fit["off_line"] is None  # scattered clutter is not a displaced stretch


def test_robust_line_uses_only_ok_points_and_needs_five():
    rng = np.random.default_rng(1)
    u = np.linspace(0, 1000, 200)
    v = 0.1 * rng.normal(size=200)
    ok = np.ones(200, bool)
    ok[:50] = False
    v[:50] += 30.0  # points marked not ok are never seen, however far off
    fit = robust_line(u, v, ok, 1.5)
    assert abs(fit["beta"][0]) < 0.1 and np.all(fit["inliers"] >= 50)
    few = np.zeros(200, bool)
    few[:4] = True
    assert robust_line(u, v, few, 1.5) is None


def test_initial_line_follows_the_majority():
    u = np.linspace(0, 3000, 600)
    v = np.where((u > 1000) & (u < 2200), 6.0, 0.0)  # 40 % of the side stands 6 mm off
    beta, _, _ = tukey_irls(u, v, 0.05, 0.5, n_iter=0)  # the starting line alone
    np.testing.assert_allclose(beta, [0.0, 0.0], atol=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_the_wander_is_what_the_edge_holds_beyond_its_noise(seed):
    """White noise is in the line's covariance already: its excess wander is about nil, so that it is
    not counted twice; a slow wave of the edge (residue, shading) is, about its RMS."""
    rng = np.random.default_rng(300 + seed)
    n, gsd = 1000, 1.5
    u = np.linspace(20, 2980, n)  # a point every 3 mm
    white = robust_line(u, 0.3 + rng.normal(0, 0.08, n), np.ones(n, bool), gsd)
    assert white["wander_excess"] < 0.01, white[
        "wander_excess"
    ]  # the smoothed noise alone is about 0.08/sqrt(17) = 0.019
    wave = 0.1 * np.sin(2 * np.pi * u / 400.0)  # 0.071 mm RMS over 400 mm periods
    wavy = robust_line(u, 0.3 + wave + rng.normal(0, 0.08, n), np.ones(n, bool), gsd)
    assert 0.05 < wavy["wander_excess"] < 0.075, wavy["wander_excess"]
    assert white["wander"] > 0.01  # the raw wander holds the smoothed noise (it weighs edges)
