"""Measure one side on the edge or edges its cross-section identified, with its uncertainty.

Roles are tried top → outer → foot: the inner top edge (averaged with the outer top edge less the
width where both are clean), else the outer edge less the width, else the inner foot (among
magnets, grime and shadows, last, and only when the cross-section is well seen). The roles must
agree with each other; the top edge with the foot gives the profile height.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..camera import Camera
from ..geometry import to_3d
from .bands import Band
from .crosssection import ROLE_NAMES, Section
from .linefit import mid_var, slope_var, widen_at
from .params import GuidedParams
from .subpixel import FineImage, fine_two_pass, fit_problem

__all__ = ["SideResult", "measure_side", "profile_height", "edge_on_pull_px", "fit_stats"]


@dataclass(frozen=True)
class SideResult:
    reason: str | None
    beta: np.ndarray | None = None  # (a, b) of v = a + b·u on the band of the inner top edge
    cov: np.ndarray | None = None
    stats: dict | None = None
    seen_ends: tuple = (False, False)
    points_px: np.ndarray | None = None
    notes: tuple = ()
    diag: dict | None = None


#: A side carried by its inner foot alone needs a cross-section seen at least this well (about one
#: and a half of its edges): the foot lies among magnets, grime and the profiles' shadows.
FOOT_ALONE_SCORE = 1.2


#: Weight of the outer top edge (less the width) beside the inner top edge when both are clean.
OUTER_WEIGHT = 0.33


@dataclass(frozen=True)
class _Fit:
    """One role's fine fit: the edge points' u, v (mm), the fit, its plane z and its GSD (mm/px)."""

    u: np.ndarray
    v: np.ndarray
    fit: dict
    z: float
    gsd: float

    def as_tuple(self):
        return self.u, self.v, self.fit, self.z, self.gsd


def measure_side(
    img: FineImage, band: Band, sec: Section, face, z, gsd, gsd_foot, width, p: GuidedParams
) -> SideResult:
    """Measure one side on the edge(s) its cross-section identified.

    Parameters
    ----------
    img : FineImage
    band : Band
        The side's frame on the table (mm).
    sec : Section
        The side's cross-section, from :func:`formcheck.detect.crosssection.choose`.
    face : tuple
        ``(parallax_mm, width_px)`` of its inner face (:func:`formcheck.detect.bands.face_geometry`).
    z : float
        Plane of the inner top edge, mm (negative: above the table).
    gsd, gsd_foot : float
        mm per pixel on that plane and on the table.
    width : tuple or None
        ``(width_mm, std_mm, n_sides)`` of the profile, measured finely, or None.
    p : GuidedParams

    Returns
    -------
    SideResult
        ``beta`` (a, b) of the inner top edge's line ``v = a + b·u`` and its covariance, or the
        reason the side is not measured.
    """
    d = _side_diag(sec, face)
    why = _refusal(sec, p)
    if why is not None:
        return SideResult(why, diag=d)
    roles = [
        r
        for r in ("top", "foot", "outer")
        if sec.seen(r, p.min_contrast) and (r != "outer" or (width and sec.width_mm is not None))
    ]
    if not roles:
        return SideResult("no edge of the profile has contrast along it", diag=d)
    fits = _fit_roles(img, band, sec, roles, z, gsd, gsd_foot, width, p)
    um = 0.5 * band.length
    d["fits"] = {
        r: {
            "rms_mm": round(f.fit["rms"], 4),
            "n": f.fit["n"],
            "v_mid_mm": round(float(f.fit["beta"] @ [1.0, um]) - (width[0] if r == "outer" else 0.0), 3),
        }
        for r, f in fits.items()
    }
    if not fits:
        return SideResult("edge not found along its length", diag=d)
    clean = {r: f for r, f in fits.items() if fit_problem(f.as_tuple(), p) is None}
    if not clean:
        f0 = next(iter(fits.values()))
        return SideResult(fit_problem(f0.as_tuple(), p), stats=fit_stats(f0.fit, len(f0.u)), diag=d)
    hgt = _height(img, band, clean, face, z, p)
    why = _disagreement(clean, hgt, z, um, gsd, width, p)
    if why is not None:
        return SideResult(why, diag=d)
    role = next(r for r in ("top", "outer", "foot") if r in clean)  # the foot, among magnets and grime, last
    if role == "foot" and sec.score < FOOT_ALONE_SCORE:
        return SideResult(
            f"only its inner foot was measured, and the profile's cross-section is too weakly seen "
            f"(score {sec.score:.2f}, needs {FOOT_ALONE_SCORE:g}) to trust it alone; not measured",
            diag=d,
        )
    f = fits[role]
    beta, cov, fit, used = _combine(role, f.fit, clean, width, um)
    cov = _lone_check(beta, cov, used, fits, width, um, p)
    d["edges_used"] = [ROLE_NAMES[r] for r in used]
    d["polarity"] = "rising" if sec.polarity[role] > 0 else "falling"
    cov, notes = _local_effects(cov, fit, f.u, role, face[1], gsd, f.gsd, p)
    if hgt is not None:
        d["height"] = hgt
    inl = fit["inliers"]
    reach = p.corner_reach * band.length + p.end_margin_mm
    ends = (bool(f.u[inl].min() <= reach), bool(f.u[inl].max() >= band.length - reach))
    P3 = band.start + f.u[inl][:, None] * band.d + f.v[inl][:, None] * band.m
    pts = img.camera.project(to_3d(P3[:: max(1, len(P3) // 400)], f.z))
    return SideResult(None, beta, cov, fit_stats(fit, len(f.u)), ends, pts, tuple(notes), d)


def _height(img: FineImage, band: Band, clean: dict, face, z, p: GuidedParams) -> dict | None:
    """The profile height where the top edge and the foot both fitted cleanly (:func:`profile_height`),
    with each edge's estimator bias and the pull of a face seen nearly edge-on; else None."""
    if "top" not in clean or "foot" not in clean:
        return None
    pull = edge_on_pull_px(face[1], p)
    bias = tuple(float(np.hypot(p.systematic_px, pull) * clean[r].gsd) for r in ("top", "foot"))
    return profile_height(img.camera, band, clean["top"].fit, clean["foot"].fit, z, bias)


def _side_diag(sec: Section, face) -> dict:
    """The cross-section's facts for the report's diagnostics."""
    P = face[0]
    return {
        "contrast": {k: round(float(v), 3) for k, v in sec.contrast.items() if np.isfinite(v)},
        "score": round(sec.score, 3),
        "runner_up": round(sec.runner_up, 3),
        "v0_mm": None if sec.line is None else round(sec.line.v0, 2),
        "runner_up_v0_mm": None if sec.runner_up_v0 is None else round(sec.runner_up_v0, 2),
        "parallax_mm": None if P is None else round(P, 2),
    }


def _refusal(sec: Section, p: GuidedParams) -> str | None:
    """Why the side's cross-section cannot be measured at all, or None."""
    if sec.line is None:
        return (
            f"no straight formwork edge within ±{p.coarse_search_mm:g} mm of its design position "
            f"({sec.reason}: hidden, missing, or the panel is elsewhere)"
        )
    if sec.ambiguous is not None:
        return f"ambiguous: {sec.ambiguous}; not measured"
    if sec.runner_up >= p.ambiguity * sec.score:
        return (
            f"ambiguous: two different edges explain the profile's cross-section almost equally "
            f"(scores {sec.score:.2f} and {sec.runner_up:.2f}); not measured on either"
        )
    forced = {"rising": 1, "falling": -1}.get(p.polarity)
    if forced is not None and sec.polarity.get("top") != forced:
        return f"its inner top edge does not step the forced way ({p.polarity})"
    return None


def _fit_roles(img: FineImage, band: Band, sec: Section, roles, z, gsd, gsd_foot, width, p) -> dict:
    """The fine fit of every role's edge that could be fitted: role -> :class:`_Fit`."""
    if sec.line is None:  # a bug: _refusal refuses such a side first
        raise RuntimeError("_fit_roles: the side's cross-section has no line")
    fits = {}
    for r in roles:
        zr = 0.0 if r == "foot" else z
        line = sec.line.shifted(width[0]) if r == "outer" else sec.line  # roles: "outer" only with a width
        g = gsd_foot if r == "foot" else gsd
        u, v, fit = fine_two_pass(img, band, zr, g, line, sec.polarity[r], p)
        if fit is not None:
            fits[r] = _Fit(u, v, fit, zr, g)
    return fits


def _disagreement(clean: dict, hgt: dict | None, z, um, gsd, width, p) -> str | None:
    """Why the clean roles' edges cannot all be the one profile's, or None."""
    if hgt is not None:
        # a vertical face: its top edge (on the top plane) and its foot (on the table) are one line, up
        # to the parallax of a profile height that differs from the design's. A difference that would
        # need a profile far taller or shorter than designed means one of them is another edge.
        lim = max(5.0, 0.05 * -z) + 3.0 * hgt["std_fit_mm"]  # the lines' own: the bias floors do not widen it
        if not (np.isfinite(hgt["height_mm"]) and np.isfinite(lim)) or abs(hgt["height_mm"] + z) > lim:
            return (
                f"its inner top edge and its inner foot imply a profile {hgt['height_mm'] + z:+.0f} mm off "
                f"the design's height (limit ±{lim:.0f} mm): one of them is another edge; not measured"
            )
    if "top" not in clean and "foot" in clean and "outer" in clean:
        # without the top edge, the foot and the outer edge (less the width) must tell the same story
        vf = clean["foot"].fit["beta"] @ [1.0, um]
        vo = clean["outer"].fit["beta"] @ [1.0, um] - width[0]
        lim = max(1.0, 4.0 * np.hypot(width[1], 2 * p.systematic_px * gsd))
        if abs(vf - vo) > lim:
            return (
                f"its inner top edge has no clean contrast, and its inner foot and outer edge disagree "
                f"by {vf - vo:+.1f} mm: not measured on either"
            )
    return None


def _lone_check(beta, cov, used: list, fits: dict, width, um, p: GuidedParams) -> np.ndarray:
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


def _combine(role: str, fit: dict, clean: dict, width, um):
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


def _local_effects(cov, fit: dict, u, role: str, face_px, gsd, g, p: GuidedParams):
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
