"""The compiled inner loops (:mod:`formcheck.detect._kernels`) against the NumPy they replaced.

The oracles (``numpy_forms.py``) are the NumPy forms the detector used before its loops were
compiled, kept verbatim in their arithmetic. The band steps must agree to the bit (they round as NumPy does,
float32 where NumPy kept float32); the others to the last bits of a sum's order.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy_forms import np_column_peaks, np_hough, np_irls, np_peaks, np_robust_line, np_steps

from formcheck.detect import _kernels as K
from formcheck.detect.linefit import robust_line


# ------------------------------------------------------------------ band data
def _band(rng, nv, nu):
    """A band's cumulative sums as BandSums keeps them: log light with a few steps and noise."""
    rows = np.arange(nv)[:, None]
    L = 0.4 * (rows > nv // 3) - 0.3 * (rows > 2 * nv // 3) + rng.normal(0, 0.05, (nv, nu))
    C = np.vstack([np.zeros((1, nu)), np.cumsum(L, axis=0)]).astype(np.float32)
    D = np.vstack([np.diff(C, axis=0), np.zeros((1, nu), np.float32)])
    return C, D


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    nv=st.integers(8, 240),
    nu=st.integers(1, 64),
    n_l=st.integers(1, 6),
    n_t=st.integers(1, 12),
    a=st.sampled_from([0.5, 1.0, 1.5, 2.25, 4.0 / 3.0]),
)
def test_band_steps_are_numpys_to_the_bit(seed, nv, nu, n_l, n_t, a):
    rng = np.random.default_rng(seed)
    C, D = _band(rng, nv, nu)
    # lines across the band, some of whose windows leave it (NaN and 0 there)
    B = rng.uniform(-3, nv + 3, (n_l, 1)) + rng.uniform(-2, 2, (n_l, 1)) * np.linspace(-1, 1, nu)[None, :]
    t_rows = rng.uniform(-20, 20, n_t)
    bi = np.maximum(a + 1.0, rng.uniform(0, 8, n_t))
    bo = np.maximum(a + 1.0, rng.uniform(0, 8, n_t))
    m, agree = K.band_steps(C, D, np.ascontiguousarray(B), t_rows, a, bi, bo)
    m0, agree0 = np_steps(C, B, t_rows, a, bi, bo)
    np.testing.assert_array_equal(m, m0)
    np.testing.assert_array_equal(agree, agree0)


def test_band_steps_find_a_step_and_refuse_windows_off_the_band():
    rng = np.random.default_rng(3)
    C, D = _band(rng, 90, 40)  # a step of +0.4 at row 30 and -0.3 at row 60
    B = np.full((1, 40), 30.0)
    m, agree = K.band_steps(C, D, B, np.array([0.0, 30.0, 80.0]), 1.5, np.full(3, 6.0), np.full(3, 6.0))
    assert m[0, 0] == pytest.approx(0.4, abs=0.05) and agree[0, 0] > 0.9
    assert m[0, 1] == pytest.approx(-0.3, abs=0.05) and agree[0, 1] > 0.9
    assert np.isnan(m[0, 2]) and agree[0, 2] == 0.0  # row 110 lies beyond the band's 90
    with pytest.raises(ValueError):
        K.band_steps(C, D, np.zeros((1, 39)), np.zeros(1), 1.0, np.full(1, 3.0), np.full(1, 3.0))


@settings(max_examples=120, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 300), levels=st.integers(0, 6))
def test_median_is_numpys(seed, n, levels):
    """Exact, also among many ties (a few levels: the partitions' runs of the pivot's equals, and
    the middle pair split across a partition's border)."""
    rng = np.random.default_rng(seed)
    x = rng.normal(size=n) if levels == 0 else rng.integers(0, levels, n).astype(float)
    if n > 3 and levels == 0:
        x[: n // 3] = x[0]  # ties
    x.setflags(write=False)  # read-only input is fine, and left as it was
    assert K.median(x) == np.median(x)


def test_median_of_nothing_or_with_a_nan_is_nan():
    assert np.isnan(K.median(np.zeros(0)))
    assert np.isnan(K.median(np.array([3.0, np.nan, 1.0, 2.0])))


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(3, 120),
    nu=st.integers(1, 64),
    thr=st.floats(0.0, 0.3),
    at_a_value=st.booleans(),
)
def test_column_peaks_are_numpys(seed, n, nu, thr, at_a_value):
    rng = np.random.default_rng(seed)
    G = rng.normal(0, 0.1, (n, nu)).astype(np.float32)
    if at_a_value:  # a threshold equal to a sample's size: compared in float32 either way
        thr = float(np.abs(G).flat[rng.integers(G.size)])
    row, col = K.column_peaks(G, thr, 8)
    row0, col0 = np_column_peaks(G, thr)
    # the same peaks; the order within the arrays is not part of the result
    got = sorted(zip(col.tolist(), row.tolist()))
    want = sorted(zip(col0.tolist(), row0.tolist()))
    assert got == want


def test_column_peaks_keep_every_peak_tied_with_the_kth():
    """Log light comes in steps of the codes, so two peaks of one size are common: the k strongest
    and any as strong as the k-th are kept, never one of them at random."""
    G = np.zeros((30, 1), np.float32)
    for r, a in ((3, 0.9), (8, 0.5), (13, 0.5), (18, 0.5), (23, 0.2)):
        G[r, 0] = a
    row, _ = K.column_peaks(G, 0.1, 2)
    assert sorted(np.rint(row).astype(int)) == [3, 8, 13, 18]
    row, _ = K.column_peaks(G, 0.1, 1)
    assert list(np.rint(row).astype(int)) == [3]
    row, _ = K.column_peaks(G, 0.1, 8)
    assert len(row) == 5


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_lines=st.integers(0, 4), clutter=st.integers(0, 300))
def test_hough_lines_are_numpys(seed, n_lines, clutter):
    rng = np.random.default_rng(seed)
    dv, V0, nb = 1.5, -100.0, 140
    uu = rng.uniform(-1400, 1400, clutter)
    v_pt = rng.uniform(-100, 110, clutter)
    for _ in range(n_lines):  # straight edges of a few points per column
        u = np.linspace(-1400, 1400, 64)
        v = rng.uniform(-90, 100) + rng.uniform(-0.03, 0.03) * u + rng.normal(0, 0.3, 64)
        uu, v_pt = np.r_[uu, u], np.r_[v_pt, v]
    slopes = np.tan(np.radians(np.arange(-2.0, 2.0 + 0.05, 0.09)))
    got = K.hough_lines(uu, v_pt, slopes, V0, dv, nb, 12.8, 12, 2)
    want = np_hough(uu, v_pt, slopes, V0, dv, nb, 12.8, 12, 2)
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


def test_hough_lines_without_a_refit_and_at_the_bands_ends():
    """A cell of points stacked at one u (no slope to refit) or of fewer than three keeps the cell's
    own line; lines in the first and last bins clear the bins up to the band's ends only."""
    dv, V0, nb = 1.5, 0.0, 40
    slopes = np.array([-0.01, 0.0, 0.01])
    uu = np.r_[np.zeros(14), [-100.0, 100.0], np.linspace(-500, 500, 5)]
    v_pt = np.r_[np.full(14, 0.5), [58.9, 58.9], np.full(5, 30.2)]
    got = K.hough_lines(uu, v_pt, slopes, V0, dv, nb, 1.5, 12, 2)
    want = np_hough(uu, v_pt, slopes, V0, dv, nb, 1.5, 12, 2)
    assert got.shape == want.shape and len(got) >= 3
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    assert K.hough_lines(uu, v_pt, slopes[:0], V0, dv, nb, 1.5, 12, 2).shape == (0, 3)
    with pytest.raises(ValueError):
        K.hough_lines(uu, v_pt[:-1], slopes, V0, dv, nb, 1.5, 12, 2)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_u=st.integers(1, 50), n_v=st.integers(3, 25))
def test_edge_peaks_are_numpys(seed, n_u, n_v):
    rng = np.random.default_rng(seed)
    s = rng.choice([-1.0, 0.0, 1.0], n_u)  # an edge of either sign, or none expected
    centre = rng.uniform(-1, n_v, (n_u, 1))  # some peaks on or beyond the window's ends
    j = np.arange(n_v)[None, :]
    prof = rng.uniform(0.5, 30, (n_u, 1)) * np.exp(-0.5 * ((j - centre) / 1.2) ** 2) + rng.normal(0, 0.5, (n_u, n_v))
    ang = rng.uniform(0, 2 * np.pi, n_u)
    nrm = np.column_stack([np.cos(ang), np.sin(ang)])
    gx = (s[:, None] * prof * nrm[:, :1]).astype(np.float32)
    gy = (s[:, None] * prof * nrm[:, 1:]).astype(np.float32)
    pos, gmax, interior, d2 = K.edge_peaks(gx, gy, nrm, s)
    pos0, gmax0, interior0, d20 = np_peaks(gx, gy, nrm, s)
    np.testing.assert_array_equal(interior, interior0)
    np.testing.assert_allclose(gmax, gmax0, rtol=1e-15, atol=0)
    np.testing.assert_allclose(pos, pos0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(d2, d20, rtol=0, atol=1e-12)


def test_edge_peaks_treat_nan_as_no_derivative_and_need_three_samples_for_a_position():
    g = np.array([[0.0, np.nan, 2.0, 1.0], [np.nan, np.nan, np.nan, np.nan]], np.float32)
    nrm = np.tile([1.0, 0.0], (2, 1))
    pos, gmax, interior, d2 = K.edge_peaks(g, np.zeros_like(g), nrm, np.ones(2))
    pos0, gmax0, interior0, d20 = np_peaks(g, np.zeros_like(g), nrm, np.ones(2))
    np.testing.assert_array_equal(interior, interior0)
    np.testing.assert_allclose(pos, pos0)
    np.testing.assert_array_equal(gmax, gmax0)
    # a window of two samples has no peak inside it (the side gets no points), as before
    g2 = np.array([[1.0, 3.0], [2.0, 1.0]], np.float32)
    _, gmax, interior, _ = K.edge_peaks(g2, np.zeros_like(g2), nrm, np.ones(2))
    assert not interior.any() and list(gmax) == [3.0, 2.0]


def test_edge_peaks_find_a_gaussian_blurred_step_exactly():
    """The log-parabola is exact for a Gaussian derivative profile, and its second difference gives
    the blur."""
    j = np.arange(11.0)
    centre = np.array([4.3, 5.0, 6.71])
    g = np.exp(-0.5 * ((j[None, :] - centre[:, None]) / 1.1) ** 2).astype(np.float32)
    pos, _, interior, d2 = K.edge_peaks(g, np.zeros_like(g), np.tile([1.0, 0.0], (3, 1)), np.ones(3))
    np.testing.assert_allclose(pos, centre, atol=1e-5)
    np.testing.assert_allclose(1 / np.sqrt(-d2), 1.1, rtol=1e-5)
    assert interior.all()


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_u=st.integers(1, 40), n_v=st.integers(1, 20))
def test_window_grid_is_numpys(seed, n_u, n_v):
    rng = np.random.default_rng(seed)
    pe0 = rng.uniform(0, 4000, (n_u, 2))
    pe1 = pe0 + rng.uniform(-20, 20, (n_u, 2))
    w = np.linspace(0, 1, n_v).astype(np.float32)
    x, y = K.window_grid(pe0, pe1, w)
    ww = w[None, :, None]
    pix = pe0.astype(np.float32)[:, None, :] * (1 - ww) + pe1.astype(np.float32)[:, None, :] * ww
    np.testing.assert_array_equal(x, pix[..., 0])
    np.testing.assert_array_equal(y, pix[..., 1])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(5, 1500), frac_out=st.floats(0.0, 0.45))  # robust_line needs 5
def test_tukey_irls_is_numpys(seed, n, frac_out):
    rng = np.random.default_rng(seed)
    u = np.sort(rng.uniform(0, 3000, n))
    v = 0.5 + 2e-4 * u + rng.normal(0, 0.05, n)
    out = rng.random(n) < frac_out
    v[out] += rng.uniform(-20, 20, int(out.sum()))
    gsd = 1.5
    beta, r, sig = K.tukey_irls(u, v, 0.05 * gsd, 0.375)
    beta0, r0, sig0 = np_irls(u, v, 0.05 * gsd, 0.375)
    np.testing.assert_allclose(beta, beta0, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(r, r0, rtol=0, atol=1e-8)
    assert sig == pytest.approx(sig0, rel=1e-9, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(3, 1500),
    frac_out=st.floats(0.0, 0.6),
    stretch=st.booleans(),
    gsd=st.sampled_from([0.6, 1.5, 3.0]),
)
def test_robust_line_is_numpys(seed, n, frac_out, stretch, gsd):
    rng = np.random.default_rng(seed)
    u = np.sort(rng.uniform(0, 3000, n))
    v = 0.5 + 2e-4 * u + rng.normal(0, 0.05, n) + 0.2 * np.sin(u / 300.0)  # noise and a slow wave
    out = rng.random(n) < frac_out
    v[out] += rng.uniform(-20, 20, int(out.sum()))
    if stretch:  # a displaced stretch: the off-line report
        v[n // 3 : n // 2] += 3.0
    ok = rng.random(n) > 0.1
    got, want = robust_line(u, v, ok, gsd), np_robust_line(u, v, ok, gsd)
    assert (got is None) == (want is None)
    if got is None:
        return
    np.testing.assert_array_equal(got["inliers"], want["inliers"])
    assert got["n"] == want["n"]
    np.testing.assert_allclose(got["beta"], want["beta"], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(got["cov"], want["cov"], rtol=1e-7, atol=1e-15)
    for key in ("rms", "straight", "wander", "wander_excess"):
        assert got[key] == pytest.approx(want[key], rel=1e-7, abs=1e-9), key
    assert (got["off_line"] is None) == (want["off_line"] is None)
    if got["off_line"] is not None:
        np.testing.assert_allclose(got["off_line"], want["off_line"], rtol=1e-9, atol=1e-9)
