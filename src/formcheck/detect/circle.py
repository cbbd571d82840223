"""Round openings: a box-out's top edge measured as a circle on its own plane, through the camera model.

A round opening's box-out (a cylinder) stands *inside* it, the concrete outside; its top outer edge at
z = -T (T its height) is measured, as for polygonal openings. Its image is a conic; on the plane z = -T
it is a circle. So radial profiles are laid out on that plane and projected through the camera model:
every edge point found is a table point, and a circle is fitted in table millimetres. Steps: a coarse
Hough vote for centre and radius (a displaced or resized box-out), each proposal moved onto the edge
its rays see and scored with the cross-section model (:func:`_score`); two fine passes of sub-pixel
edge points in linear light (:func:`_edge_pass`); a robust geometric fit (:func:`fit_circle`); the
uncertainty (:func:`_uncertainty`). ``docs/detector.md`` ("Round openings") explains the choices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..design import Circle
from ..geometry import to_3d
from ._kernels import edge_peaks, window_grid
from .circle_coarse import Coarse, coarse_circle, foot_parallax, unit_vectors
from .circlefit import fit_circle
from .params import GuidedParams
from .result import ContourMeasurement
from .subpixel import FineImage, fine_halfwidth_mm, sample_gradient

__all__ = ["measure_circle", "fit_circle", "MIN_SEEN_ROUND", "MAX_GAP_DEG"]


#: A circle is measured when its top edge is found on this fraction of its circumference or more...
MIN_SEEN_ROUND = 0.75


#: ... with no gap wider than this (degrees): a larger one means something covers or replaces it.
MAX_GAP_DEG = 60.0


@dataclass(frozen=True)
class _Profiles:
    """One fine pass about ``centre`` (2,) mm, per profile: angle (rad), edge radius (mm), edge point
    found, the edge's blur along it (mm), window inside the image, inward pixel direction (n, 2)."""

    centre: np.ndarray
    theta: np.ndarray
    rho: np.ndarray
    ok: np.ndarray
    sigma_mm: np.ndarray
    inside: np.ndarray
    nrm_px: np.ndarray

    @property
    def points(self) -> np.ndarray:
        """Edge points (n, 2), table mm on the pass's plane."""
        return self.centre + self.rho[:, None] * unit_vectors(self.theta)


def measure_circle(
    img: FineImage, circle: Circle, z_mm: float, gsd_mm: float, p: GuidedParams, others: tuple = ()
) -> ContourMeasurement:
    """Measure a round opening: its box-out's top edge as a circle on the plane ``z_mm``.

    Parameters
    ----------
    img : FineImage
        The image, its transfer curve and the posed camera.
    circle : Circle
        The design's round opening (table frame, mm).
    z_mm : float
        Plane of its box-out's top edge (``formcheck.design.edge_height_mm(design, circle)``, < 0).
    gsd_mm : float
        mm per pixel on that plane at the circle.
    p : GuidedParams
    others : tuple of Circle
        The element's other round openings: an edge one of them explains better is not this one's.

    Returns
    -------
    ContourMeasurement
        ``kind="circle"``, ``x = [cx_mm, cy_mm, diameter_mm]`` (table frame, on the plane z),
        ``cov_x`` (3, 3), ``edge_points_px`` (one (N, 2) array of the points used); or ``reason``.
    """
    c0, R0 = np.asarray(circle.center_mm, float), 0.5 * float(circle.diameter_mm)
    n_pts = int(np.ceil(2 * np.pi * R0 / (3.0 * gsd_mm)))
    q = img.camera.project(to_3d(c0 + (R0 + 8.0) * unit_vectors(np.linspace(0.0, 2 * np.pi, 72)), z_mm))
    W, H = img.camera.image_size
    why: str | tuple
    if n_pts < p.min_points:
        why = (
            f"too small to measure: its circumference of {2 * np.pi * R0 / gsd_mm:.0f} px gives {n_pts} edge "
            f"points (needs {p.min_points})"
        )
    elif np.any((q[:, 0] < 0) | (q[:, 0] > W - 1) | (q[:, 1] < 0) | (q[:, 1] > H - 1)):
        why = "partly out of the image: its top edge is not seen all round"
    else:
        co = coarse_circle(img, c0, R0, z_mm, gsd_mm, p, others)
        why = co if isinstance(co, str) else _fine(img, co, z_mm, gsd_mm, p)
    if isinstance(why, str):
        return ContourMeasurement(circle.id, reason=why, kind="circle", corners_seen=np.zeros(0, bool))
    prof, fit, used, bias = why
    beta, cov = _uncertainty(fit, prof, used, bias, gsd_mm, p)
    A = np.diag([1.0, 1.0, 2.0])  # (cx, cy, r) -> (cx, cy, diameter)
    P = prof.points[used]
    px = img.camera.project(to_3d(P[:: max(1, len(P) // 400)], z_mm))
    return ContourMeasurement(
        circle.id,
        x=A @ beta,
        cov_x=A @ cov @ A,
        kind="circle",
        sides=(),
        corners_seen=np.zeros(0, bool),
        edge_points_px=(px,),
    )


# ------------------------------------------------------------------ fine
def _fine(img: FineImage, co: Coarse, z, gsd, p: GuidedParams) -> tuple | str:
    """Two fine passes (a wide one, then one centred on its fit) and the fit on the points that carry
    the circle: ``(profiles, fit, used (indices of the fitted points), edge-on pull of each (mm))``,
    or why it cannot be measured."""
    h = fine_halfwidth_mm(gsd, p)
    centre, r = co.centre, co.radius
    for hw in (max(2 * h, 8.0), h):
        prof = _edge_pass(img, centre, r, z, gsd, hw, co)
        if not np.all(prof.inside):
            return "partly out of the image: its top edge is not seen all round"
        found = fit_circle(prof.points[prof.ok], gsd)
        if found is None:
            return "its top edge was not found along its circumference (hidden, or no clear step)"
        fit: dict = found
        centre, r = fit["centre"], float(fit["radius"])
    if max(float(np.linalg.norm(centre - co.centre)), abs(r - co.radius)) > max(2 * h, 8.0):
        return "its fine edge left the coarse one's window (another edge?): not measured"
    used = np.nonzero(prof.ok)[0][fit["inliers"]]
    th = np.sort(prof.theta[used])
    frac, gap = len(th) / len(prof.theta), float(np.degrees(np.max(np.diff(np.r_[th, th[0] + 2 * np.pi]))))
    if frac < MIN_SEEN_ROUND or gap > MAX_GAP_DEG:
        return (
            f"its top edge is not seen all round: found on {100 * frac:.0f}% of its circumference with a gap "
            f"of {gap:.0f}° (needs {100 * MIN_SEEN_ROUND:.0f}% and no gap over {MAX_GAP_DEG:g}°): hidden in "
            "part, or not a round box-out"
        )
    # where the face below the edge is seen nearly edge-on its foot lies within the blur and pulls the
    # estimate (by up to a few tenths of a pixel): those points are left out when enough remain
    w = _face_px(img.camera, prof, z)
    vis = w > 0  # ... and where the face turns away, within edge_on_px of it along the edge (its limb's blur)
    flips = prof.theta[vis != np.roll(vis, 1)]
    near = np.abs((prof.theta[:, None] - flips[None, :] + np.pi) % (2 * np.pi) - np.pi) < p.edge_on_px * gsd / r
    edge_on = (vis & (w < p.edge_on_px)) | np.any(near, axis=1)
    keep = used[~edge_on[used]]
    if len(keep) < len(used) and len(keep) >= max(p.min_fraction_seen * len(prof.theta), 8):
        fit2 = fit_circle(prof.points[keep], gsd)
        if fit2 is not None:
            fit, used = fit2, keep[fit2["inliers"]]
    if fit["off_line"] is not None and abs(fit["off_line"][1]) > p.max_step_mm:
        return (
            f"{100 * fit['off_line'][0]:.0f}% of its edge stands {fit['off_line'][1]:+.1f} mm off the circle "
            "through the rest (a deformed or displaced box-out?): not measured as one circle"
        )
    if fit["rms"] > p.max_rms_px * gsd:
        return (
            f"edge residual {fit['rms']:.2f} mm RMS is far above the noise level (limit "
            f"{p.max_rms_px * gsd:.2f} mm): not a clean round formwork edge"
        )
    return prof, fit, used, np.where(edge_on, p.edge_on_bias_px * (1.0 - w / max(p.edge_on_px, 1e-9)) * gsd, 0.0)[used]


def _edge_pass(img: FineImage, centre, r, z, gsd, h, co: Coarse) -> _Profiles:
    """Sub-pixel edge points on radial profiles, one every ~3 px of circumference, within ±h mm of the
    circle (centre, r) on the plane z: the derivative toward the formwork (inward, with the polarity the
    coarse rays found) of the Gaussian-smoothed linear light, sampled every pixel (bicubic), its peak
    refined by a parabola through the logs of three samples, as ``subpixel.edge_points`` does."""
    theta = np.linspace(0.0, 2 * np.pi, max(int(np.ceil(2 * np.pi * r / (3.0 * gsd))), 8), endpoint=False)
    u = unit_vectors(theta)
    t = np.linspace(-h, h, int(np.ceil(2 * h / gsd)) + 1)
    # the window ends projected exactly; over a few millimetres the map is linear to far below 1e-3 px
    pe = img.camera.project(to_3d(np.concatenate([centre + (r - h) * u, centre + (r + h) * u]), z))
    pe = pe.reshape(2, len(theta), 2)
    px_x, px_y = window_grid(
        np.ascontiguousarray(pe[0]), np.ascontiguousarray(pe[1]), ((t + h) / (2 * h)).astype(np.float32)
    )
    nrm = (pe[0] - pe[1]) / np.linalg.norm(pe[0] - pe[1], axis=1, keepdims=True)
    gx, gy, inside = sample_gradient(img.gray, img.tr, px_x, px_y)
    s = co.sign[np.rint(theta / (2 * np.pi) * len(co.theta)).astype(int) % len(co.theta)]
    # the derivative inward (grey levels per px), its peak and the log-parabola's offset
    pos, gmax, interior, den_log = edge_peaks(gx, gy, nrm, np.asarray(s, float))
    in_img = np.all(inside, axis=1)
    good = in_img & (s != 0) & interior & (gmax > 0)
    # a real step of the expected sign, not much weaker than along the rest of the circle
    ok = good & (gmax >= 0.35 * (np.median(gmax[good]) if np.any(good) else 0.0))
    dt = t[1] - t[0]
    sigma = np.where(den_log < 0, dt / np.sqrt(np.abs(np.nan_to_num(den_log, nan=-1.0))), np.nan)
    return _Profiles(np.asarray(centre, float), theta, r + t[0] + pos * dt, ok, sigma, in_img, nrm)


def _face_px(camera, prof: _Profiles, z) -> np.ndarray:
    """Apparent width (px, along each profile) of the box-out's face below its edge point; 0 where hidden."""
    P = prof.points
    q = camera.project(np.vstack([to_3d(P, z), to_3d(P, 0.0)])).reshape(2, len(P), 2)
    vis = foot_parallax(camera, prof.centre, prof.rho, prof.theta, z) > 0
    return np.where(vis, np.abs(np.einsum("ij,ij->i", q[1] - q[0], prof.nrm_px)), 0.0)


def _uncertainty(fit: dict, prof: _Profiles, used, pull, gsd, p: GuidedParams):
    """``(cx, cy, r)`` with the curved edge's blur corrected, and its covariance (3, 3), mm.

    Beside the fit's own covariance: the edge's wander (its residuals smoothed over 50 mm arcs, beyond
    their noise, which average over the circle as independent stretches), the estimator's bias floor ``systematic_px``
    on the radius (the same at every point: it moves the whole diameter), half the blur correction,
    half a stretch standing off the circle, and the ``pull`` (mm, per used point) of points kept where
    the face is seen edge-on, propagated through the fit.
    """
    beta = np.array([*fit["centre"], fit["radius"]])
    cov = np.array(fit["cov"], float)
    res = fit["res"]
    step = 2 * np.pi * beta[2] / len(prof.theta)  # mm of arc between profiles
    win = int(np.clip(round(50.0 / step), 1, len(res)))
    # beyond the points' noise, which the fit's covariance holds already (a mean of win residuals keeps
    # noise_var / win of it)
    wander2 = max(float(np.mean(ndimage.uniform_filter1d(res, win, mode="wrap") ** 2)) - fit["noise_var"] / win, 0.0)
    cov += wander2 * len(res) / max(len(res) * step / 50.0, 1.0) * fit["JtJ_inv"]
    # the gradient peak of a blurred circle lies sigma^2 / 2R inside it (sigma: the lens's blur and the
    # estimator's smoothing together, as the profiles' log-parabolas measure it)
    sig = float(np.clip(np.nanmedian(prof.sigma_mm[used]), 0.3 * gsd, 5.0 * gsd))
    delta = sig**2 / (2.0 * beta[2])
    beta[2] += delta
    cov[2, 2] += (p.systematic_px * gsd) ** 2 + (0.5 * delta) ** 2
    if fit["off_line"] is not None:
        cov += (0.5 * fit["off_line"][1]) ** 2 * np.eye(3)
    db = fit["JtJ_inv"] @ (fit["jac"].T @ pull)
    return beta, cov + np.outer(db, db)
