"""A robust geometric circle fit of edge points on a plane (table mm): a start that follows the
majority, Tukey-weighted geometric least squares, and a final refit of the inliers."""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from .linefit import neighbour_correlation, off_line_stretch, tukey_weights

__all__ = ["fit_circle"]


# ------------------------------------------------------------------ fit and uncertainty
def _residuals(beta, P, sw):
    """Weighted geometric residuals (N,) of points P (N, 2) about the circle ``beta = (cx, cy, r)``, mm."""
    return sw * (np.hypot(P[:, 0] - beta[0], P[:, 1] - beta[1]) - beta[2])


def _jacobian(beta, P, sw):
    """Jacobian (N, 3) of :func:`_residuals`."""
    d = np.maximum(np.hypot(P[:, 0] - beta[0], P[:, 1] - beta[1]), 1e-12)
    return sw[:, None] * np.column_stack([(beta[0] - P[:, 0]) / d, (beta[1] - P[:, 1]) / d, -np.ones(len(P))])


def _majority_start(P, tol):
    """A start that follows the majority of the points, not a compromise between an edge and what
    crosses it: Kåsa's algebraic circle through all of them, or the circle through three points 60 or
    120 degrees apart along it, whichever most points lie within ``tol`` of; and their 0/1 weights."""
    n = len(P)
    i = np.linspace(0, n, 16, endpoint=False).astype(int)
    tri = np.concatenate([np.column_stack([i, (i + k) % n, (i + 2 * k) % n]) for k in (max(n // 6, 1), max(n // 3, 1))])
    A, B, C = P[tri[:, 0]], P[tri[:, 1]], P[tri[:, 2]]
    a2, b2, c2 = (np.sum(X**2, axis=1) for X in (A, B, C))
    D = 2 * (A[:, 0] * (B[:, 1] - C[:, 1]) + B[:, 0] * (C[:, 1] - A[:, 1]) + C[:, 0] * (A[:, 1] - B[:, 1]))
    with np.errstate(divide="ignore", invalid="ignore"):
        ux = (a2 * (B[:, 1] - C[:, 1]) + b2 * (C[:, 1] - A[:, 1]) + c2 * (A[:, 1] - B[:, 1])) / D
        uy = (a2 * (C[:, 0] - B[:, 0]) + b2 * (A[:, 0] - C[:, 0]) + c2 * (B[:, 0] - A[:, 0])) / D
    k = np.linalg.lstsq(np.column_stack([2 * P, np.ones(n)]), np.sum(P**2, axis=1), rcond=None)[0]
    cand = np.vstack(
        [
            [k[0], k[1], np.sqrt(max(k[2] + k[0] ** 2 + k[1] ** 2, 1e-12))],
            np.column_stack([ux, uy, np.hypot(A[:, 0] - ux, A[:, 1] - uy)]),
        ]
    )
    cand = cand[np.all(np.isfinite(cand), axis=1)]
    near = np.abs(np.hypot(P[None, :, 0] - cand[:, None, 0], P[None, :, 1] - cand[:, None, 1]) - cand[:, 2:]) < tol
    best = int(np.argmax(near.sum(axis=1)))
    return cand[best], near[best].astype(float)


def fit_circle(points_mm, gsd_mm: float) -> dict | None:
    """Robust circle through edge points (N, 2) on a plane (table mm, in order along the circle).

    From :func:`_majority_start`, geometric least squares with Tukey weights, iteratively reweighted
    (scale from the median absolute deviation, at least 0.05 px of ``gsd_mm``); the inliers (within 3
    scales, at least 0.25 px) are refitted unweighted (``scipy.optimize.least_squares``). Returns None
    with fewer than 8 points or inliers, else a dict: ``centre`` (2,), ``radius`` (mm), ``cov`` (3, 3)
    of (cx, cy, r) from the inliers' residuals inflated by (1 + ρ)/(1 − ρ) for the correlation ρ of
    neighbouring ones, ``noise_var`` (a point's residual variance so inflated, mm²), ``JtJ_inv`` and
    ``jac`` (n_in, 3), ``inliers`` (indices), ``res`` (the inliers' residuals, mm), ``rms``, ``off_line`` (a long stretch off the circle: (fraction, offset mm) or None).
    """
    P = np.asarray(points_mm, float).reshape(-1, 2)
    if len(P) < 8:
        return None
    beta, w = _majority_start(P, 0.5 * gsd_mm)
    sig = 0.05 * gsd_mm
    for it in range(8):
        w_old = w
        if it > 0:  # a Gauss-Newton step per reweighting (the start is close); least squares at the end
            sw = np.sqrt(w)
            beta = beta - np.linalg.lstsq(_jacobian(beta, P, sw), _residuals(beta, P, sw), rcond=None)[0]
        res = _residuals(beta, P, 1.0)
        w, sig = tukey_weights(res, w, sig, it, 0.05 * gsd_mm, about_median=True)
        if it > 2 and np.max(np.abs(w - w_old)) < 1e-3:
            break
    inl = np.abs(res) < max(3.0 * sig, 0.25 * gsd_mm)
    if inl.sum() < 8:
        return None
    sol = least_squares(_residuals, beta, _jacobian, method="lm", args=(P[inl], np.ones(int(inl.sum()))))
    J, r_in = sol.jac, sol.fun
    JtJ_inv = np.linalg.inv(J.T @ J)
    rho = neighbour_correlation(r_in)
    noise_var = float(r_in @ r_in) / max(len(r_in) - 3, 1) * (1 + rho) / (1 - rho)
    return {
        "centre": sol.x[:2],
        "radius": float(sol.x[2]),
        "jac": J,
        "JtJ_inv": JtJ_inv,
        "cov": noise_var * JtJ_inv,
        "noise_var": noise_var,
        "inliers": np.nonzero(inl)[0],
        "res": r_in,
        "rms": float(np.sqrt(np.mean(r_in**2))),
        "off_line": off_line_stretch(res[~inl], np.nonzero(~inl)[0], len(P), sig),
    }
