"""How the fine fits of a side's edges make its line: the inner top edge with the outer one less the
profile width, a side carried by one edge checked against the other, the effects that do not
average out along a side, and the profile height from the top edge and the foot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..camera import Camera
from .bands import Band
from .linefit import mid_var, slope_var, widen_at
from .params import GuidedParams

__all__ = [
    "OUTER_WEIGHT",
    "Fit",
    "width_gap",
    "lone_check",
    "combine",
    "local_effects",
    "fit_stats",
    "edge_on_pull_px",
    "profile_height",
]


#: Weight of the outer top edge (less the width) beside the inner top edge when both are clean.
OUTER_WEIGHT = 0.33


@dataclass(frozen=True)
class Fit:
    """One role's fine fit: the edge points' u, v (mm), the fit, its plane z and its GSD (mm/px)."""

    u: np.ndarray
    v: np.ndarray
    fit: dict
    z: float
    gsd: float

    def as_tuple(self):
        return self.u, self.v, self.fit, self.z, self.gsd


def width_gap(clean: dict, role: str, um, gsd, width, p: GuidedParams) -> tuple[float, float]:
    """``(gap, limit)`` mm: where ``role``'s clean edge stands from the outer top edge less the profile
    width at the side's middle, and how far the two may disagree as one profile's edges (the width's
    spread and both edges' estimator bias, four times over, at least 1 mm)."""
    vo = clean["outer"].fit["beta"] @ [1.0, um] - width[0]
    lim = max(1.0, 4.0 * np.hypot(width[1], 2 * p.systematic_px * gsd))
    return float(clean[role].fit["beta"] @ [1.0, um] - vo), lim


def lone_check(beta, cov, used: list, fits: dict, width, um, p: GuidedParams) -> np.ndarray:
    """A side carried by one edge, widened by its disagreement with the same face's other top edge
    (for the foot, the outer one) where that edge's fit was refused only for a stretch off its line:
    one of the two is off by about their disagreement, so its square, beyond what their
    uncertainties explain, is added to the variance of the side's middle. A fit refused for anything
    else says nothing; the foot and the top edge differ by the parallax of the height's own error."""
    other = {"top": "outer", "outer": "top", "foot": "outer"}[used[0]]
    if len(used) > 1 or other not in fits or width is None:
        return cov
    f = fits[other]
    g = f.fit
    seen = g["n"] >= max(p.min_points, p.min_fraction_seen * len(f.u)) and g["rms"] <= p.max_rms_px * f.gsd
    if not (seen and g["off_line"] is not None and abs(g["off_line"][1]) > p.max_step_mm):
        return cov
    shift = width[0] if other == "outer" else 0.0  # beta is the inner top edge's line already
    d_mid = float(np.asarray(beta) @ [1.0, um] - (np.asarray(g["beta"]) @ [1.0, um] - shift))
    J = np.array([1.0, um])
    var = float(J @ cov @ J) + mid_var(g, um, "wander_excess") + width[1] ** 2
    out = np.array(cov, float)
    out[0, 0] += max(d_mid**2 - var, 0.0)  # the intercept's variance: the middle's alone grows
    return out


def combine(role: str, fit: dict, clean: dict, width, um):
    """The side's line from the role that carries it (with the outer top edge beside the inner one
    where both are clean): ``(beta, cov, fit, roles used)``."""
    beta = np.array(fit["beta"], float)
    cov = np.array(fit["cov"], float)
    if role == "outer":
        beta[0] -= width[0]
        cov[0, 0] += width[1] ** 2
    used = [role]
    if role == "top" and "outer" in clean and width is not None:
        # both edges of the top face seen cleanly: their mean, less half the width, cancels what shifts
        # the two edges of one face apart or together (rounded or worn edges, a highlight, blur)
        fo = clean["outer"].fit
        # weights by variance (the outer edge's own, and the width's), the outer one at most OUTER_WEIGHT
        var_t = mid_var(fit, um)
        var_w = width[1] ** 2 / max(width[2], 1)  # the width's, as the sides that gave it average it
        var_o = mid_var(fo, um) + var_w
        wo = min(OUTER_WEIGHT, var_t / (var_t + var_o))
        beta_t = beta.copy()
        d_mid = float((beta - np.asarray(fo["beta"], float)) @ [1.0, um]) + width[0]  # top minus (outer - width)
        beta = (1 - wo) * beta + wo * (np.asarray(fo["beta"], float) - [width[0], 0.0])
        cov = (1 - wo) ** 2 * cov + wo**2 * np.asarray(fo["cov"], float)
        # the width's own uncertainty (the profiles' spread over the sides that gave it)
        cov[0, 0] += (wo * width[1] / np.sqrt(max(width[2], 1))) ** 2
        # two edges of one face that disagree beyond their own uncertainties show an error that
        # neither states (residue on one edge, a worn or rounded edge): the offset's variance is
        # scaled by their disagreement's chi-square (the Birge ratio squared) at the side's middle,
        # never reduced
        var_d = mid_var(fit, um, "wander_excess") + mid_var(fo, um, "wander_excess") + var_w
        # and so for their directions (the slopes' variances with the wander's share, as for the offset)
        d_b = float(beta_t[1] - fo["beta"][1])
        cov = widen_at(cov, um, d_mid**2 / max(var_d, 1e-12), d_b**2 / max(slope_var(fit) + slope_var(fo), 1e-18))
        fit = {
            **fit,
            "straight": max(fit["straight"], fo["straight"]),
            "wander": float(np.sqrt(0.5 * (fit["wander"] ** 2 + fo["wander"] ** 2))),
            "wander_excess": float(np.sqrt(0.5 * (fit["wander_excess"] ** 2 + fo["wander_excess"] ** 2))),
        }
        used.append("outer")
    return beta, cov, fit, used


def local_effects(cov, fit: dict, u, role: str, face_px, gsd, g, p: GuidedParams):
    """The covariance with what does not average out along a side: ``(cov, notes)``.

    The edge wanders about its line (clutter close to the edge, residue, shading across the face):
    local effects correlated over ~50 mm, which the residuals' correlation inflation underrates; over
    a side they average as independent 50 mm stretches, on the offset and on the angle (the wander
    beyond the edge points' noise: the noise is in the fit's covariance already). The
    estimator's bias (systematic_px) adds a tilt between the ends that does not average at all.
    """
    notes = []
    cov = cov.copy()
    inl = fit["inliers"]
    span = max(float(np.ptp(u[inl])), 1.0)
    n_seg = max(span / 50.0, 1.0)
    wander = fit["wander_excess"]  # beyond the noise, which the fit's covariance holds already
    cov[0, 0] += wander**2 / n_seg
    cov[1, 1] += 12.0 * wander**2 / (n_seg * span**2) + (p.systematic_px * g / span) ** 2
    if fit["off_line"] is not None:
        fr, off = fit["off_line"]
        cov[0, 0] += (0.5 * off) ** 2
        notes.append(
            f"{100 * fr:.0f}% of its edge stands {off:+.2f} mm off the line through the rest; "
            "uncertainty raised accordingly"
        )
    pull = edge_on_pull_px(face_px, p) if role == "top" else 0.0
    if pull > 0:
        bias = pull * gsd
        cov[0, 0] += bias**2
        notes.append(
            f"its inner face is seen nearly edge-on ({face_px:.1f} px wide); uncertainty raised by {2 * bias:.2f} mm"
        )
    return cov, notes


def fit_stats(fit, n_u) -> dict:
    return {
        "n_points": fit["n"],
        "fraction_seen": float(fit["n"] / n_u),
        "rms_mm": fit["rms"],
        "straightness_mm": fit["straight"],
    }


def edge_on_pull_px(face_px, p: GuidedParams) -> float:
    """How far (standard uncertainty, px) the far edge of a vertical face seen nearly edge-on
    (narrower than ``edge_on_px``) may pull an edge's estimate: up to ``edge_on_bias_px``, 0 for a
    face seen wide or hidden."""
    if face_px is None or face_px >= p.edge_on_px:
        return 0.0
    return float(p.edge_on_bias_px * (1.0 - face_px / p.edge_on_px))


def profile_height(camera: Camera, band: Band, fit_top, fit_foot, z, bias_mm=(0.0, 0.0)) -> dict:
    """Profile height from the parallax between the inner top edge and the inner foot.

    The top edge's line was measured on the plane z (the design height); the true top edge lies on
    the same rays, at the height h where they stand directly above the foot (a vertical face).
    Evaluated at the side's middle; the standard uncertainty ``std_mm`` from the two lines'
    covariances, their wander, and ``bias_mm`` (top, foot): each edge's estimator bias (mm on its own
    plane), which does not average along the side and which the parallax, a few pixels across,
    magnifies; ``std_fit_mm`` without the biases.
    """
    um = 0.5 * band.length
    C = camera.centre_table_mm

    def height(v_top, v_foot):
        X = band.start + um * band.d + v_top * band.m
        k = ((X - C[:2]) @ band.m) / (z - C[2])
        return float(-C[2] - (v_foot - (C[:2] - band.start) @ band.m) / k)

    def at(fit):
        a, b = fit["beta"]
        J = np.array([1.0, um])
        return float(a + b * um), float(J @ fit["cov"] @ J)

    vt, var_t = at(fit_top)
    vf, var_f = at(fit_foot)
    h = height(vt, vf)
    e = 1e-3
    dh_t = (height(vt + e, vf) - h) / e
    dh_f = (height(vt, vf + e) - h) / e
    var_fit = dh_t**2 * (var_t + (0.5 * fit_top["straight"]) ** 2) + dh_f**2 * (
        var_f + (0.5 * fit_foot["straight"]) ** 2
    )
    var = var_fit + (dh_t * bias_mm[0]) ** 2 + (dh_f * bias_mm[1]) ** 2
    return {"height_mm": h, "std_mm": float(np.sqrt(var)), "std_fit_mm": float(np.sqrt(var_fit))}
