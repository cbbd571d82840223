"""Line fits of edge points: a robust (Tukey) fit that starts from the line through the majority of
the points and reports a long stretch standing off it (compiled: :func:`formcheck.detect._kernels.line_fit`),
and the pieces the circle fit shares with it (Tukey weights, the neighbours' correlation, the
off-line stretch) and the variances read from a fitted line.

Lines are ``v = a + b·u`` in a band's frame (mm; :mod:`formcheck.detect.bands`).
"""

from __future__ import annotations

import numpy as np

from ._kernels import line_fit

__all__ = [
    "robust_line",
    "tukey_weights",
    "neighbour_correlation",
    "mid_var",
    "slope_var",
    "widen_at",
]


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
    """Tukey IRLS fit of v = a + b·u on ok points (the compiled :func:`formcheck.detect._kernels.line_fit`);
    returns dict or None.

    The fit starts from the line through the majority of the points and reweighs them with Tukey's
    biweight (the scale about the line, not the residuals' median: :func:`tukey_weights`); the
    inliers (within 3 scales, at least a quarter pixel) are refitted by least squares. Their
    residuals give the covariance (inflated for the correlation of neighbouring ones), the
    straightness and the wander: the residuals averaged over ~50 mm, whose excess is what they hold
    beyond the noise (a mean of win residuals of variance s2, correlated so, keeps s2·infl/win of it,
    which the line's covariance already counts)."""
    uu, vv = np.ascontiguousarray(u[ok], float), np.ascontiguousarray(v[ok], float)
    if len(uu) < 5:
        return None
    out = line_fit(uu, vv, float(gsd))
    if out is None:
        return None
    beta, cov, rms, straight, wander, wander_excess, inl, r, sig = out
    return {
        "beta": beta,
        "cov": cov,
        "rms": rms,
        "straight": straight,
        "wander": wander,
        "wander_excess": wander_excess,
        "u_in": uu[inl],
        "inliers": np.nonzero(ok)[0][inl],
        "n": int(np.count_nonzero(inl)),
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
