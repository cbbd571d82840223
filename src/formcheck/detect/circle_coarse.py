"""Round openings, the coarse stage: where the box-out's top edge is, and whether it can be told
from the other round edges near it.

A Hough vote over the Canny edges of the box-out's plane (z = -T, sampled in log linear light)
proposes centres and radii within the search range; each proposal is moved onto the edge its rays
see (:func:`_relocate`) and scored with the cross-section model (:func:`_score`): a step all round
whose inside level holds, and its foot on the table where the wall is in view.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

from ..geometry import to_3d
from .bands import coarse_step_mm, log_light, project_along
from .circlefit import fit_circle
from .coarse import edge_weight, step_windows_mm
from .params import GuidedParams
from .subpixel import FineImage

__all__ = ["Coarse", "coarse_circle", "unit_vectors", "ray_light", "foot_parallax", "N_PROPOSALS", "MIN_VOTES"]

#: Hough proposals scored per circle, and the least vote (fraction of a full circumference) for one.
N_PROPOSALS, MIN_VOTES = 8, 0.25


@dataclass(frozen=True)
class Coarse:
    """The coarse circle (centre (2,), radius; mm) and the polarity on rays at angles ``theta`` (rad)
    about it: +1 brighter toward the formwork (inward), -1 darker, 0 no step."""

    centre: np.ndarray
    radius: float
    theta: np.ndarray
    sign: np.ndarray


def unit_vectors(theta) -> np.ndarray:
    return np.column_stack([np.cos(theta), np.sin(theta)])


# ------------------------------------------------------------------ coarse
def coarse_circle(img: FineImage, c0, R0, z, gsd, p: GuidedParams, others) -> Coarse | str:
    """The box-out's circle: the Hough proposals, each moved onto its edge and scored by the
    cross-section model; or why not (none, or two different edges scoring alike)."""
    dv = max(coarse_step_mm(gsd), R0 / 150.0)  # a large circle's search is sampled more coarsely
    props: list = []
    for c, r in _proposals(img, c0, R0, z, dv, p):  # (one already met on its edge would meet it again)
        if all(max(np.linalg.norm(c - c2), abs(r - r2)) > 3.0 * dv for c2, r2 in props):
            props.append(_relocate(img, c, r, z, dv, p))
    # an edge that another design circle explains better is that opening's
    props = [
        (c, r)
        for c, r in props
        if not any(
            np.linalg.norm(c - o.center_mm) + abs(r - 0.5 * o.diameter_mm) < np.linalg.norm(c - c0) + abs(r - R0)
            for o in others
        )
    ]
    scored = sorted((_score(img, c, r, z, dv, p) + (c, r) for c, r in props), key=lambda s: -s[0])
    if not scored or scored[0][0] <= 0:
        return (
            f"no round formwork edge within ±{p.coarse_search_mm:g} mm of its design position (the box-out "
            "hidden, missing, or elsewhere)"
        )
    best, theta, sign, c, r = scored[0]
    # proposals of one edge meet on it (within a coarse step or so): one farther off is another edge
    rival = next((s for s in scored[1:] if max(np.linalg.norm(s[3] - c), abs(s[4] - r)) > 3.0 * dv), None)
    if rival is not None and rival[0] >= p.ambiguity * best:
        return (
            f"ambiguous: two different round edges ({2 * r:.0f} and {2 * rival[4]:.0f} mm across, centres "
            f"{np.linalg.norm(rival[3] - c):.0f} mm apart) explain the box-out almost equally (scores "
            f"{best:.2f} and {rival[0]:.2f}); not measured on either"
        )
    return Coarse(c, float(r), theta, sign)


def _proposals(img: FineImage, c0, R0, z, dv, p: GuidedParams) -> list:
    """Up to :data:`N_PROPOSALS` circles ``(centre (2,), radius)`` (mm) within the search: a two-stage
    Hough vote of the Canny edges of the plane z (log linear light every ``dv`` mm), for centres along
    each edge's gradient (both ways) at every radius searched, then for radii about the best centres."""
    S, dr = p.coarse_search_mm, min(p.coarse_search_mm, 0.5 * R0)
    n_s, n_r = int(round(S / dv)), int(round(dr / dv))
    k = dv * np.arange(-(n_s + int(np.ceil((R0 + dr) / dv)) + 4), n_s + int(np.ceil((R0 + dr) / dv)) + 5)
    L = _patch_light(img, c0, k, z)
    if not np.any(np.isfinite(L)):
        return []
    L = cv2.GaussianBlur(np.nan_to_num(L, nan=float(np.nanmedian(L))), (0, 0), 0.8)
    gx = cv2.Sobel(L, cv2.CV_32F, 1, 0, ksize=3, scale=0.125)  # per sample
    gy = cv2.Sobel(L, cv2.CV_32F, 0, 1, ksize=3, scale=0.125)
    # hysteresis above the least step that counts and well above the noise (most of the patch is plain)
    hi = 1000.0 * max(0.25 * p.min_contrast, 4.0 * float(np.median(np.hypot(gx, gy))))
    dx16, dy16 = (np.clip(1000.0 * g, -32767, 32767).astype(np.int16) for g in (gx, gy))
    ey, ex = np.nonzero(cv2.Canny(dx16, dy16, 0.5 * hi, hi, L2gradient=True))
    mag = np.hypot(gx[ey, ex], gy[ey, ex])
    keep = np.argsort(-mag)[: int(6 * np.pi * (R0 + dr) / dv)]  # the strongest: noise cannot outvote a circle
    ey, ex, ux, uy = ey[keep], ex[keep], gx[ey[keep], ex[keep]] / mag[keep], gy[ey[keep], ex[keep]] / mag[keep]
    radii = R0 + dv * np.arange(-n_r, n_r + 1)
    i0, n_c = len(k) // 2 - n_s, 2 * n_s + 1  # the centre window's first grid index, and its size
    acc = np.zeros(n_c * n_c)
    for sg in (1.0, -1.0):
        cx = np.rint(ex + sg * ux * radii[:, None] / dv).astype(int) - i0
        cy = np.rint(ey + sg * uy * radii[:, None] / dv).astype(int) - i0
        good = (cx >= 0) & (cx < n_c) & (cy >= 0) & (cy < n_c)
        acc += np.bincount((cy * n_c + cx)[good], minlength=n_c * n_c)
    acc = ndimage.uniform_filter(acc.reshape(n_c, n_c), 3, mode="constant")
    iy, ix = np.nonzero((acc == ndimage.maximum_filter(acc, size=5, mode="constant")) & (acc > 0))
    out = []
    for j in np.argsort(-acc[iy, ix])[:N_PROPOSALS]:
        vx, vy = ex - (ix[j] + i0), ey - (iy[j] + i0)  # the edges whose gradient points at it, by distance
        dist = np.hypot(vx, vy)
        kr = np.rint(dist[np.abs(vx * ux + vy * uy) > 0.9 * dist] - (R0 - dr) / dv).astype(int)
        hist = np.bincount(kr[(kr >= 0) & (kr < len(radii))], minlength=len(radii)).astype(float)
        sup = np.convolve(hist, np.ones(3), mode="same") / (2 * np.pi * radii / dv)
        peaks = np.nonzero((sup == ndimage.maximum_filter1d(sup, 5, mode="constant")) & (sup >= MIN_VOTES))[0]
        c = c0 + dv * np.array([ix[j] - n_s, iy[j] - n_s], float)
        out += [(sup[m], c, float(radii[m])) for m in peaks[np.argsort(-sup[peaks])][:2]]
    return [(c, r) for _, c, r in sorted(out, key=lambda t: -t[0])[:N_PROPOSALS]]


def _patch_light(img: FineImage, c0, k, z, every: int = 8) -> np.ndarray:
    """Log linear light on the grid ``c0 + (k_x, k_y)`` (mm) of the plane z, shape (len(k), len(k)),
    rows along y: exact projections every ``every`` samples, bilinear in between (coarse use only)."""
    idx = np.unique(np.r_[np.arange(0, len(k), every), len(k) - 1])
    X, Y = np.meshgrid(c0[0] + k[idx], c0[1] + k[idx])
    q = img.camera.project(to_3d(np.column_stack([X.ravel(), Y.ravel()]), z)).reshape(len(idx), len(idx), 2)
    M = np.column_stack([np.interp(np.arange(len(k)), idx, e) for e in np.eye(len(idx))])
    return log_light(img.gray, img.tr, M @ q[..., 0] @ M.T, M @ q[..., 1] @ M.T)


def ray_light(img: FineImage, c, r, t, theta, z) -> np.ndarray:
    """Log linear light on rays from ``c`` at angles theta, at radii ``r + t`` on the plane z
    (through the camera model, :func:`~formcheck.detect.bands.project_along`), shape (len(theta),
    len(t)); NaN outside the image."""
    u = unit_vectors(theta)
    qx, qy = project_along(img.camera, c + r * u, u, t, z)  # (len(t), len(theta)) each
    return log_light(img.gray, img.tr, qx, qy).T


def _relocate(img: FineImage, c, r, z, dv, p: GuidedParams, n_iter: int = 4):
    """A proposal moved onto the edge its rays see, so that proposals of one edge meet: on each ray
    the strongest step within the step windows' reach (3 dv + 6 mm), and the robust circle through
    them (:func:`fit_circle`), a few times over. The proposal itself when too few rays see a step."""
    theta = np.linspace(0.0, 2 * np.pi, int(np.clip(np.pi * r / dv, 48, 180)), endpoint=False)
    reach = 3 * dv + 6.0
    t = np.arange(-reach, reach + dv / 2, dv)
    c1, r1 = np.asarray(c, float), float(r)
    for _ in range(n_iter):
        G = np.abs(np.nan_to_num(np.diff(ray_light(img, c1, r1, t, theta, z), axis=1)))
        k = np.argmax(G, axis=1)
        seen = G[np.arange(len(theta)), k] >= 0.5 * p.min_contrast
        pts = (c1 + (r1 + t[k] + dv / 2)[:, None] * unit_vectors(theta))[seen]
        fit = fit_circle(pts, dv) if seen.sum() >= 0.5 * len(theta) else None
        if fit is None or max(np.linalg.norm(fit["centre"] - c), abs(fit["radius"] - r)) > reach:
            break
        moved = max(np.linalg.norm(fit["centre"] - c1), abs(fit["radius"] - r1))
        c1, r1 = fit["centre"], fit["radius"]
        if moved < 0.25 * dv:
            break
    return c1, r1


def foot_parallax(camera, centre, r, theta, z) -> np.ndarray:
    """Radial offset (mm, outward) at which the box-out's foot (z = 0) appears on the plane z beside its
    top edge, per angle; <= 0 where its face is hidden (turned away from the camera)."""
    C = camera.centre_table_mm
    u = unit_vectors(theta)
    s = (z - C[2]) / (0.0 - C[2])  # central projection between the planes: a homothety about the nadir
    return (1.0 - s) * np.einsum("ij,ij->i", C[:2] - (centre + np.asarray(r, float)[..., None] * u), u)


def _steps(L, t, a_in, b_in, a, b_out) -> np.ndarray:
    """Per ray (rows of L at radial offsets t, mm): the mean level from a_in to a_in + b_in inside less
    the mean from a to a + b_out outside (``b_*`` scalars or per ray); NaN without samples."""
    b_in, b_out = (np.broadcast_to(np.asarray(b, float), (len(L),))[:, None] for b in (b_in, b_out))
    fin = np.isfinite(L)
    m_in, m_out = (t <= -a_in) & (t >= -a_in - b_in) & fin, (t >= a) & (t <= a + b_out) & fin
    n_in, n_out = m_in.sum(axis=1), m_out.sum(axis=1)
    L0 = np.where(fin, L, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        step = (L0 * m_in).sum(axis=1) / n_in - (L0 * m_out).sum(axis=1) / n_out
    return np.where((n_in > 0) & (n_out > 0), step, np.nan)


def _at_edge(L, t, dv, min_contrast) -> np.ndarray:
    """Per ray: whether an edge lies *at* the proposal, not merely within its step windows: a local
    maximum of the step between samples within 1.5 dv of it, at least half the strongest on the ray
    (noise has local maxima everywhere; another edge as strong is another proposal's)."""
    A = np.abs(np.nan_to_num(np.diff(L, axis=1)))
    thr = np.maximum(0.5 * min_contrast, 0.5 * A.max(axis=1, initial=0.0))[:, None]
    peak = (A[:, 1:-1] >= A[:, :-2]) & (A[:, 1:-1] >= A[:, 2:]) & (A[:, 1:-1] >= thr)
    return np.any(peak & (np.abs(t[1:-2] + 0.5 * (t[1] - t[0])) <= 1.5 * dv), axis=1)


def _score(img: FineImage, c, r, z, dv, p: GuidedParams) -> tuple:
    """A proposal's score with the cross-section model, and its rays' polarity: ``(score, theta, sign)``.

    About 1 for a step at it all round on the plane z whose inner level holds (the box-out's top), plus
    up to the fraction of the circle where its face is in view for its foot's step on the table at the
    same radius (anything lying on the table appears at another radius there); weighted like a side's
    edges (:func:`formcheck.detect.coarse._edge_terms`)."""
    theta = np.linspace(0.0, 2 * np.pi, int(np.clip(np.pi * r / dv, 48, 180)), endpoint=False)
    a, b = step_windows_mm(dv)
    hold = max(2 * dv, min(p.strip_mm, 0.5 * r))
    t = np.arange(-min(hold + b, r - dv), a + b + dv / 2, dv)
    L = ray_light(img, c, r, t, theta, z)
    P = foot_parallax(img.camera, c, r, theta, z)
    b_out = np.where(a + dv < P, np.minimum(b, P - a), b)  # the face alone, where it is seen wide
    s_top, s_far = (np.nan_to_num(_steps(L, t, a_in, b, a, b_out)) for a_in in (a, hold))
    sg = np.sign(s_top)
    ok = (np.abs(s_top) >= p.min_contrast) & (np.sign(s_far) == sg) & (np.abs(s_far) >= 0.5 * np.abs(s_top))
    ok &= _at_edge(L, t, dv, p.min_contrast) & (sg == {"rising": 1, "falling": -1}.get(p.polarity, sg))
    score = float(np.mean(np.where(ok, edge_weight(s_top), 0.0)))
    vis = a + 2 * dv <= P
    if np.any(vis):
        L0 = ray_light(img, c, r, t, theta[vis], 0.0)
        s_f = np.nan_to_num(_steps(L0, t, a, np.minimum(b, P[vis] - a), a, b))
        hit = (np.abs(s_f) >= p.min_contrast) & _at_edge(L0, t, dv, p.min_contrast)
        score += float(np.sum(np.where(hit, edge_weight(s_f), 0.0)) / len(theta))
    smooth = ndimage.uniform_filter1d(np.where(ok, sg, 0.0), 5, mode="wrap")
    return score, theta, np.where(np.abs(smooth) >= 0.4, np.sign(smooth), 0.0)
