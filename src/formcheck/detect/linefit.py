"""Line fits of edge points: closed-form weighted least squares, and a robust (Tukey) fit that
starts from the line through the majority of the points and reports a long stretch standing off it
(its iterations are compiled: :func:`formcheck.detect._kernels.tukey_irls`).

Lines are ``v = a + b·u`` in a band's frame (mm; :mod:`formcheck.detect.bands`).
"""

from __future__ import annotations

import numpy as np

from ._kernels import tukey_irls

__all__ = [
    "wls_line",
    "robust_line",
    "tukey_weights",
    "neighbour_correlation",
    "mid_var",
    "slope_var",
    "widen_at",
]


def wls_line(x, y, w):
    """Weighted least-squares line y = a + b·x in closed form: (a, b), and (XᵀWX)⁻¹ (2, 2)."""
    sw, sx, sy = w.sum(), (w * x).sum(), (w * y).sum()
    sxx, sxy = (w * x * x).sum(), (w * x * y).sum()
    det = sw * sxx - sx * sx
    b = (sw * sxy - sx * sy) / det
    a = (sy - b * sx) / sw
    return np.array([a, b]), np.array([[sxx, -sx], [-sx, sw]]) / det


def tukey_weights(r, w, sig: float, it: int, floor: float, about_median: bool = False):
    """One reweighting of an iteratively reweighted Tukey fit: ``(weights, scale)`` for residuals ``r``.

    The scale (1.4826 × the median absolute residual of the points still weighted, about 0 or, with
    ``about_median``, about their median; at least ``floor``) is re-estimated in the first three
    iterations ``it`` only: it settles within a few, then only the weights move. The weights are
    Tukey's biweight with c = 4.685 scales."""
    if it < 3:
        rs = r[w > 0] if np.count_nonzero(w) > 5 else r
        dev = rs - np.median(rs) if about_median else rs
        sig = max(1.4826 * float(np.median(np.abs(dev))), floor)
    c = 4.685 * sig
    return np.where(np.abs(r) < c, (1 - (r / c) ** 2) ** 2, 0.0), sig


def neighbour_correlation(r) -> float:
    """Correlation (0 to 0.95) of neighbouring residuals along an edge, 0 for 10 or fewer: a fit's
    variance is inflated by (1 + ρ)/(1 − ρ) for it."""
    if len(r) <= 10:
        return 0.0
    a0, a1 = r[:-1] - r[:-1].mean(), r[1:] - r[1:].mean()
    den = np.sqrt((a0 @ a0) * (a1 @ a1))
    return float(np.clip((a0 @ a1) / den, 0.0, 0.95)) if den > 0 else 0.0


def robust_line(u, v, ok, gsd):
    """Tukey IRLS fit of v = a + b·u on ok points; returns dict or None."""
    uu, vv = u[ok], v[ok]
    if len(uu) < 5:
        return None
    floor = 0.05 * gsd
    # the starting line through the majority of the points, then the Tukey iterations (the scale
    # about the line, not the residuals' median: tukey_weights's)
    uu, vv = np.ascontiguousarray(uu, float), np.ascontiguousarray(vv, float)
    beta, r, sig = tukey_irls(uu, vv, floor, max(0.25 * gsd, 3 * floor))
    inl = np.abs(r) < max(3.0 * sig, 0.25 * gsd)
    if inl.sum() < 5:
        return None
    ui = uu[inl]
    beta, XtX_inv = wls_line(ui, vv[inl], np.ones(int(inl.sum())))
    r_in = vv[inl] - (beta[0] + beta[1] * ui)
    dof = max(inl.sum() - 2, 1)
    s2 = float(r_in @ r_in / dof)
    # correlation of neighbouring residuals along the side inflates the variance
    rho = neighbour_correlation(r_in)
    infl = (1 + rho) / (1 - rho)
    cov = s2 * infl * XtX_inv
    # straightness: residuals smoothed over ~50 mm, largest excursion
    step = float(np.median(np.diff(ui))) if len(ui) > 1 else 1.0
    win = max(int(round(50.0 / max(step, 1e-6))), 1)
    sm = np.convolve(r_in, np.ones(win) / win, mode="valid") if len(r_in) >= win else np.array([np.mean(r_in)])
    # the wander: the residuals smoothed over ~50 mm; its excess is what they hold beyond the noise (a
    # mean of win residuals of variance s2, correlated as above, keeps s2·infl/win of it, which the
    # line's covariance already counts)
    noise2 = s2 * infl / min(win, len(r_in))
    idx_ok = np.nonzero(ok)[0][inl]
    return {
        "beta": beta,
        "cov": cov,
        "rms": float(np.sqrt(np.mean(r_in**2))),
        "straight": float(np.max(np.abs(sm))),
        "wander": float(np.sqrt(np.mean(sm**2))),
        "wander_excess": float(np.sqrt(max(float(np.mean(sm**2)) - noise2, 0.0))),
        "u_in": ui,
        "inliers": idx_ok,
        "n": int(inl.sum()),
        "off_line": off_line_stretch(r[~inl], np.nonzero(~inl)[0], len(uu), sig),
    }


def off_line_stretch(r_out, pos_out, n_ok, sig, min_frac: float = 0.08):
    """A long stretch of edge points that agree with each other but not with the line.

    Clutter rejected by the robust fit scatters; a bent, split or displaced profile gives a run
    of consecutive edge points standing off the line by a steady amount. Returns
    ``(fraction of the side's edge points, median offset)`` of the longest such run, or None.
    ``pos_out`` are the outliers' positions among the side's edge points, in order along it.
    """
    if len(pos_out) < max(10, min_frac * n_ok):
        return None
    # runs of outliers, allowing gaps of a few points (shadows, rebar crossing)
    breaks = np.nonzero(np.diff(pos_out) > 4)[0]
    starts = np.r_[0, breaks + 1]
    ends = np.r_[breaks + 1, len(pos_out)]
    best = None
    for a, b in zip(starts, ends):
        if b - a < max(10, min_frac * n_ok):
            continue
        seg = r_out[a:b]
        med = float(np.median(seg))
        spread = 1.4826 * float(np.median(np.abs(seg - med)))
        if abs(med) > 3.0 * sig and spread < 0.35 * abs(med):
            frac = (b - a) / n_ok
            if best is None or frac > best[0]:
                best = (float(frac), med)
    return best


# ------------------------------------------------------------------ a fitted line's variances
def mid_var(fit, um, wander: str = "wander") -> float:
    """Variance of a fitted line's position at u = um: the fit's own, and the edge's local wander
    averaged over 50 mm stretches (see :func:`formcheck.detect.side.measure_side`). ``wander``: the raw one (which holds the
    points' smoothed noise: for weights) or ``"wander_excess"`` (beyond it: for a test of agreement)."""
    J = np.array([1.0, um])
    return float(J @ fit["cov"] @ J) + fit[wander] ** 2 / max(_span(fit) / 50.0, 1.0)


def _span(fit) -> float:
    """Length (mm) of the stretch of side its inliers cover (1 when unknown)."""
    return max(float(np.ptp(fit["u_in"])), 1.0) if "u_in" in fit else 1.0


def slope_var(fit) -> float:
    """Variance of a fitted line's slope: the fit's own, and the edge's wander beyond its noise over
    50 mm stretches (as :func:`mid_var` for its position)."""
    span = _span(fit)
    return float(fit["cov"][1, 1]) + 12.0 * fit["wander_excess"] ** 2 / (max(span / 50.0, 1.0) * span**2)


def widen_at(cov, um: float, chi2_mid: float, chi2_slope: float) -> np.ndarray:
    """A line's covariance (intercept at u = 0, slope) with the variances of its position at u = um
    and of its slope scaled by the chi-squares above 1 (never reduced)."""
    T = np.array([[1.0, um], [0.0, 1.0]])  # (a, b) -> (position at um, b)
    c = T @ cov @ T.T
    k = np.sqrt([max(chi2_mid, 1.0), max(chi2_slope, 1.0)])
    c = c * np.outer(k, k)
    Ti = np.array([[1.0, -um], [0.0, 1.0]])
    return Ti @ c @ Ti.T
