"""Model-guided sub-pixel edge measurement (formcheck's default detector).

How it works (``docs/detector.md`` explains the choices):

1. **Bands.** For every side of every contour, the design and the camera model predict where
   the side's inner top edge (z = -thickness) must appear. The image is sampled through the
   camera model (lens distortion included) on a grid of table points ``A + u·d + v·m`` on the
   plane z = -thickness, ``u`` along the side, ``v`` across it toward the formwork: the band
   is a rectified strip in table millimetres, so a found edge position is already a table
   coordinate.
2. **Cross-section** (:mod:`formcheck.detect.section`; the panel may stand centimetres off its
   design position, a side may be rotated by a few degrees): each side's band is sampled in log
   linear light on the top plane and on the table; every straight line in either proposes the
   inner top edge (as that edge, its foot or the outer top edge), and the proposal that explains
   most of the profile's edges wins, with the profile width shared by all sides. Priors
   (placement, size) may confirm a choice, never make it: a side they would decide is ambiguous.
3. **Roles**: the side is measured on its inner top edge (averaged with the outer top edge less
   the width where both are clean), else the outer edge, else the foot; the roles must agree
   with each other, and the top edge with the foot gives the profile height.
4. **Fine measurement**: one profile every third pixel along the side, sampled every pixel
   (bicubic, from the Gaussian-smoothed gradient of linear light, σ = 0.7 px) in a narrow
   window around the coarse line, then again around the first fit; the peak of the signed
   derivative is refined by a parabola through the logs of the three samples around it (exact
   for a Gaussian-blurred step).
5. **Robust fit**: a Tukey-weighted line fit, started from the line through the majority of the
   points, rejects what crosses the band (rebar ends, magnets, stains, shadow borders, an
   occluder's edge); a long stretch standing steadily off the line (a bent, split or displaced
   profile) is reported instead of dropped. The inliers' residuals give the line's covariance
   (inflated for their correlation along the side), its RMS, and the straightness.
6. Corners are the intersections of adjacent lines (:func:`formcheck.detect.lines_to_corners`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import cv2
import numpy as np

from ..camera import Camera
from ..design import Contour, Design, contour_sides
from ..project import edge_height_mm, to_3d
from ..transfer import Transfer, linearize, resolve
from . import ContourMeasurement, Detection, SideStats
from .section import ROLE_NAMES, Band, Line, Section, wls_line, choose, coarse_step_mm, face_geometry, gather, learn_width, \
    sample_side, size_adjustments, with_outer_proposals

__all__ = ["detect", "GuidedParams"]


@dataclass(frozen=True)
class GuidedParams:
    """Parameters of the guided detector (lengths in mm on the plane of the measured edge).

    Attributes
    ----------
    polarity : str
        ``"auto"`` (each side's edges are identified with either sign), ``"rising"`` (the profile
        tops brighter than what lies inward of them) or ``"falling"``.
    coarse_search_mm : float
        Half-width of the coarse search band around each predicted side.
    max_angle_deg : float
        Largest rotation of a side searched for.
    strip_mm : float
        Width beyond an inner top edge that must hold the profile top's level.
    min_contrast : float
        Smallest edge step that counts, as a step of log linear light (0.05: 5 % of the light).
    min_profile_width_mm, max_profile_width_mm : float
        Range searched for the profile width when the design gives none.
    ambiguity : float
        A side whose runner-up explanation scores at least this fraction of the best one, more
        than a few millimetres away, is ambiguous: not measured.
    fine_halfwidth_mm : float or None
        Half-width of the fine window; None: from the coarse step.
    end_margin_mm : float
        Length left out at each end of a side (where the adjacent profile crosses the band).
    min_fraction_seen : float
        A side seen over less than this fraction of its length is not measured.
    min_points : int
    corner_reach : float
        A corner counts as seen when edge points reach within this fraction of the side
        length of it on both adjacent sides.
    max_rms_px : float
        Residual RMS above this many pixels: the edge is not a clean formwork edge.
    systematic_px : float
        Standard uncertainty of the edge estimator's bias (pixel locking, blur asymmetry),
        pixels; added to each side's offset and not reduced by averaging.
    edge_on_px, edge_on_bias_px : float
        When the vertical face below a measured edge appears narrower than ``edge_on_px``
        pixels, its far edge pulls the estimate; the offset's standard uncertainty is raised by
        up to ``edge_on_bias_px`` pixels (linearly, full at zero width).
    max_step_mm : float
        A stretch of a side (over 8 % of its edge points) standing steadily off the line through
        the rest by more than this is not measured as one straight side (inconclusive: a bent,
        split or displaced profile); a smaller step widens the side's uncertainty by half of it.
    """

    polarity: str = "auto"
    coarse_search_mm: float = 80.0
    max_angle_deg: float = 2.5
    strip_mm: float = 15.0
    min_contrast: float = 0.05
    min_profile_width_mm: float = 20.0
    max_profile_width_mm: float = 150.0
    ambiguity: float = 0.85
    fine_halfwidth_mm: float | None = None
    end_margin_mm: float = 20.0
    min_fraction_seen: float = 0.4
    min_points: int = 30
    corner_reach: float = 0.12
    max_rms_px: float = 0.75
    systematic_px: float = 0.05
    edge_on_px: float = 6.0
    edge_on_bias_px: float = 0.4
    max_step_mm: float = 1.0

    def __post_init__(self):
        from dataclasses import fields

        from ..errors import InputError

        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "polarity":
                if v not in ("auto", "rising", "falling"):
                    raise InputError(f"polarity must be auto, rising or falling, got {v!r}")
            elif not (v is None and f.name == "fine_halfwidth_mm"):
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
                    raise InputError(f"detector parameter {f.name} must be a finite number >= 0, got {v!r}")
        if self.min_profile_width_mm > self.max_profile_width_mm:
            raise InputError(f"detector parameters: min_profile_width_mm ({self.min_profile_width_mm:g}) is above "
                             f"max_profile_width_mm ({self.max_profile_width_mm:g})")


def _bands(contour: Contour) -> list[Band]:
    c, d, n = contour_sides(contour.corners_mm)
    m = -n if contour.is_opening else n
    L = contour.side_lengths_mm
    return [Band(c[i], d[i], m[i], float(L[i])) for i in range(4)]


def _fine_side(gray, tr: Transfer, camera, band: Band, z, gsd, coarse: Line, s: int, p: GuidedParams,
               halfwidth_mm: float | None = None):
    """Sub-pixel edge points along one side: u (mm), v (mm) and the mask of columns that have one.

    The image is smoothed (Gaussian, σ = 0.7 px) and differentiated in the pixel domain; the
    directional derivative across the edge is sampled every pixel (bicubic) along a window
    around the coarse line, and its peak is refined by a parabola through the log of the three
    samples around it (exact for a Gaussian-blurred step).
    """
    h = halfwidth_mm or p.fine_halfwidth_mm or max(3.0, 2.5 * coarse_step_mm(gsd) + 1.0)
    du = max(3.0 * gsd, 0.5)  # a profile every third pixel: neighbours share the blur anyway
    n_u = int(np.clip((band.length - 2 * p.end_margin_mm) / du, 10, 6000))
    u = np.linspace(p.end_margin_mm, band.length - p.end_margin_mm, n_u)
    vc = coarse.v0 + (u - coarse.u_c) * coarse.slope
    step_mm = gsd  # one pixel: the log-parabola needs well-spread samples
    n_v = int(np.ceil(2 * h / step_mm)) + 1
    t = np.linspace(-h, h, n_v)
    # exact projection of the window ends at every 8th column, linear in between: over a few
    # millimetres across and ~10 mm along, the map departs from linear by far less than 1e-3 px
    knots = np.unique(np.r_[np.arange(0, n_u, 8), n_u - 1])
    ends = np.concatenate([band.start + u[knots, None] * band.d + (vc[knots, None] + e) * band.m for e in (-h, h)])
    pk = camera.project(to_3d(ends, z)).reshape(2, len(knots), 2)
    cols = np.arange(n_u)
    pe = np.stack([np.column_stack([np.interp(cols, knots, pk[k][:, 0]), np.interp(cols, knots, pk[k][:, 1])])
                   for k in (0, 1)])
    w = ((t + h) / (2 * h)).astype(np.float32)[None, :, None]
    pix = pe[0].astype(np.float32)[:, None, :] * (1 - w) + pe[1].astype(np.float32)[:, None, :] * w  # (n_u, n_v, 2)
    nrm = pe[1] - pe[0]
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    gx, gy, ok_px = _sample_gradient(gray, tr, pix[..., 0], pix[..., 1])
    g = s * (gx * nrm[:, None, 0] + gy * nrm[:, None, 1])  # grey levels per px, toward the formwork
    good_col = np.all(ok_px, axis=1)
    g = np.nan_to_num(g)
    k = np.argmax(g, axis=1)
    rows = np.arange(n_u)
    gmax = g[rows, k]
    interior = (k > 0) & (k < n_v - 1)
    kk = np.clip(k, 1, n_v - 2)
    gm, g0, gp = g[rows, kk - 1], g[rows, kk], g[rows, kk + 1]
    pos = (gm > 0) & (gp > 0) & (g0 > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        lm, l0, lp = np.log(np.where(pos, gm, 1)), np.log(np.where(pos, g0, 1)), np.log(np.where(pos, gp, 1))
        den_log = lm - 2 * l0 + lp
        den = gm - 2 * g0 + gp
        off = np.where(pos & (den_log < 0), 0.5 * (lm - lp) / np.where(den_log < 0, den_log, -1),
                       np.where(den < 0, 0.5 * (gm - gp) / np.where(den < 0, den, -1), 0.0))
    off = np.clip(off, -0.5, 0.5)
    t_edge = t[0] + (kk + off) * (t[1] - t[0])
    # contrast gate: a real step of the expected sign, not much weaker than along the rest of the side
    med = np.median(gmax[good_col & interior]) if np.any(good_col & interior) else 0.0
    ok = good_col & interior & (gmax > 0) & (gmax >= 0.35 * med)
    return u, vc + t_edge, ok


def _sample_gradient(gray, tr: Transfer, px_x, px_y, sigma_px: float = 0.7):
    """Gradient (per pixel) of the Gaussian-smoothed image in linear light, sampled (bicubic) at
    float positions: the crop is linearised with the camera's transfer curve first."""
    H, W = gray.shape
    pad = int(np.ceil(3 * sigma_px)) + 3
    x0 = int(max(0, np.floor(px_x.min()) - pad))
    y0 = int(max(0, np.floor(px_y.min()) - pad))
    x1 = int(min(W, np.ceil(px_x.max()) + pad + 1))
    y1 = int(min(H, np.ceil(px_y.max()) + pad + 1))
    inside = (px_x >= 0) & (px_x <= W - 1) & (px_y >= 0) & (px_y <= H - 1)
    if x1 - x0 < 3 or y1 - y0 < 3:
        z = np.zeros(px_x.shape, np.float32)
        return z, z, np.zeros(px_x.shape, bool)
    crop = linearize(gray[y0:y1, x0:x1], tr)
    sm = cv2.GaussianBlur(crop, (0, 0), sigma_px)
    gx = cv2.Sobel(sm, cv2.CV_32F, 1, 0, ksize=1, scale=0.5)  # central difference
    gy = cv2.Sobel(sm, cv2.CV_32F, 0, 1, ksize=1, scale=0.5)
    mx = (px_x - x0).astype(np.float32)
    my = (px_y - y0).astype(np.float32)
    # cubic: bilinear interpolation would put every peak on a pixel node (pixel locking)
    sx = cv2.remap(gx, mx, my, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REPLICATE)
    sy = cv2.remap(gy, mx, my, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REPLICATE)
    return sx, sy, inside


def _initial_line(uu, vv, tol, n_seg: int = 6):
    """A starting line that follows the majority of the points, not a compromise between two
    stretches: through the medians of two of ``n_seg`` stretches of the side, the pair whose line
    has the most points within ``tol``."""
    m = len(uu) // n_seg
    if m < 3:
        return wls_line(uu, vv, np.ones_like(uu))[0]
    med = np.column_stack([np.median(uu[: m * n_seg].reshape(n_seg, m), axis=1),
                           np.median(vv[: m * n_seg].reshape(n_seg, m), axis=1)])
    i, j = np.triu_indices(len(med), 1)
    du = med[j, 0] - med[i, 0]
    good = du != 0
    if not np.any(good):
        return wls_line(uu, vv, np.ones_like(uu))[0]
    i, j, du = i[good], j[good], du[good]
    b = (med[j, 1] - med[i, 1]) / du
    a = med[i, 1] - b * med[i, 0]
    counts = (np.abs(vv[None, :] - (a[:, None] + b[:, None] * uu[None, :])) < tol).sum(axis=1)
    k = int(np.argmax(counts))
    return np.array([a[k], b[k]])


def _robust_line(u, v, ok, gsd):
    """Tukey IRLS fit of v = a + b·u on ok points; returns dict or None."""
    uu, vv = u[ok], v[ok]
    if len(uu) < 5:
        return None
    floor = 0.05 * gsd
    beta = _initial_line(uu, vv, max(0.25 * gsd, 3 * floor))
    w = np.ones_like(uu)
    for it in range(8):
        w_old = w
        if it > 0:
            beta, _ = wls_line(uu, vv, w)
        r = vv - (beta[0] + beta[1] * uu)
        if it < 3:  # the robust scale settles within a few iterations; then only the weights move
            rs = r[w > 0] if np.count_nonzero(w) > 5 else r
            sig = max(1.4826 * float(np.median(np.abs(rs))), floor)  # about the line, not the residuals' median
        c = 4.685 * sig
        w = np.where(np.abs(r) < c, (1 - (r / c) ** 2) ** 2, 0.0)
        if it > 2 and np.max(np.abs(w - w_old)) < 1e-3:
            break
    inl = np.abs(r) < max(3.0 * sig, 0.25 * gsd)
    if inl.sum() < 5:
        return None
    ui = uu[inl]
    beta, XtX_inv = wls_line(ui, vv[inl], np.ones(int(inl.sum())))
    r_in = vv[inl] - (beta[0] + beta[1] * ui)
    dof = max(inl.sum() - 2, 1)
    s2 = float(r_in @ r_in / dof)
    # correlation of neighbouring residuals along the side inflates the variance
    rho = 0.0
    if len(r_in) > 10:
        a0, a1 = r_in[:-1] - r_in[:-1].mean(), r_in[1:] - r_in[1:].mean()
        den = np.sqrt((a0 @ a0) * (a1 @ a1))
        if den > 0:
            rho = float(np.clip((a0 @ a1) / den, 0.0, 0.95))
    infl = (1 + rho) / (1 - rho)
    cov = s2 * infl * XtX_inv
    # straightness: residuals smoothed over ~50 mm, largest excursion
    step = float(np.median(np.diff(ui))) if len(ui) > 1 else 1.0
    win = max(int(round(50.0 / max(step, 1e-6))), 1)
    sm = np.convolve(r_in, np.ones(win) / win, mode="valid") if len(r_in) >= win else np.array([np.mean(r_in)])
    idx_ok = np.nonzero(ok)[0][inl]
    return {"beta": beta, "cov": cov, "rms": float(np.sqrt(np.mean(r_in**2))), "straight": float(np.max(np.abs(sm))),
            "wander": float(np.sqrt(np.mean(sm**2))), "u_in": ui,
            "inliers": idx_ok, "n": int(inl.sum()),
            "off_line": _off_line_stretch(r[~inl], np.nonzero(~inl)[0], len(uu), sig)}


def _off_line_stretch(r_out, pos_out, n_ok, sig, min_frac: float = 0.08):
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


def detect(gray: np.ndarray, camera: Camera, design: Design, **params) -> Detection:
    """Measure every contour of the design with guided edge measurement.

    Parameters
    ----------
    gray : ndarray, shape (H, W), uint8 or uint16
        The original image (not undistorted: the camera model handles distortion), encoded
        with the camera's transfer curve (``camera.transfer``; sRGB for 8-bit by default).
    camera : Camera
        Posed camera for this image.
    design : Design
    **params
        Fields of :class:`GuidedParams`.

    Returns
    -------
    Detection
    """
    t_start = time.perf_counter()
    p = GuidedParams(**params)
    tr = resolve(camera.transfer, gray.dtype)
    T = float(design.thickness_mm)
    z = edge_height_mm(design)
    centre = design.outline.corners_mm.mean(axis=0)
    gsd = camera.gsd_mm([centre[0], centre[1], z])
    gsd_foot = camera.gsd_mm([centre[0], centre[1], 0.0])
    diag: dict = {"gsd_mm": gsd, "transfer": tr.to_dict()}
    if gsd > MAX_GSD_MM:
        return Detection("guided", {}, reason=f"the image is too coarse to measure the formwork: {gsd:.1f} mm per "
                         f"pixel at the profile tops (at most {MAX_GSD_MM:g}; a profile's edges must be pixels "
                         "apart)", diagnostics=diag)
    width_design = getattr(design, "profile_width_mm", None)
    bands_of = {c.id: _bands(c) for c in design.contours}
    faces = {cid: [face_geometry(camera, b, z) for b in bands] for cid, bands in bands_of.items()}
    w_max = width_design + 5.0 if width_design else p.max_profile_width_mm
    samples = {cid: [sample_side(gray, tr, camera, b, T, gsd, search_mm=p.coarse_search_mm, width_max_mm=w_max,
                                 face_visible=f[0] is not None) for b, f in zip(bands_of[cid], faces[cid])]
               for cid in bands_of}

    # widths tried: the design's (within a few mm), else the parameters' range
    w_range = ((max(5.0, width_design - 5.0), width_design + 5.0) if width_design
               else (p.min_profile_width_mm, p.max_profile_width_mm))
    kw = dict(search_mm=p.coarse_search_mm, min_contrast=p.min_contrast, width_range_mm=w_range, strip_mm=p.strip_mm)
    evidence = {cid: [gather(S, max_angle_deg=p.max_angle_deg, min_support=0.8 * p.min_fraction_seen,
                             parallax_mm=f[0], **kw) for S, f in zip(samples[cid], faces[cid])]
                for cid in bands_of}
    width, width_src, tol = (float(width_design), "design", 2.0) if width_design else (None, None, 3.0)
    if width is None:
        width = learn_width(evidence["outline"], tol)
        width_src = None if width is None else "learned from the sides where both top edges are seen"
    sections = _choose_all(evidence, width, tol, kw)
    diag["profile_width_mm"] = width
    diag["profile_width_source"] = width_src
    if all(sec.line is None for sec in sections["outline"]):
        return Detection("guided", {}, reason="panel not found: no formwork edge along any side within "
                         f"±{p.coarse_search_mm:g} mm of the design position", diagnostics=diag)
    img = _Img(gray, tr, camera, {})
    fine_width = _fine_width(img, bands_of["outline"], sections["outline"], z, gsd, p)
    if fine_width is not None and (width is None or abs(fine_width[0] - width) > 1.5):
        # the coarse width was a few millimetres off: choose again with the measured one
        width, tol = fine_width[0], 2.0
        sections = _choose_all(evidence, width, tol, kw)
        diag["profile_width_mm"] = width
    t_coarse = time.perf_counter()
    contours = {}
    diag["sides"] = {}
    diag["profile_width_fine"] = None if fine_width is None else {"width_mm": fine_width[0], "std_mm": fine_width[1],
                                                                   "sides": fine_width[2]}
    if fine_width is None and width_design:
        fine_width = (float(width_design), 0.2, 1)  # as designed: a rolled profile's width to a few tenths
    for c in design.contours:
        contours[c.id] = _measure_contour(img, c, bands_of[c.id], sections[c.id], faces[c.id], z,
                                          gsd, gsd_foot, fine_width if c.id == "outline" else None, p, diag)
    if all(sd.get("edges_used") is None for sd in diag["sides"]["outline"].values()):
        return Detection("guided", {}, reason="panel not found: no formwork edge measured on any side within "
                         f"±{p.coarse_search_mm:g} mm of the design position", diagnostics=diag)
    pols = {sd.get("polarity") for sd in diag["sides"].get("outline", {}).values()} - {None}
    diag["polarity"] = pols.pop() if len(pols) == 1 else ("mixed" if pols else None)
    diag["timings_s"] = {"coarse search": t_coarse - t_start, "fine measurement + fits": time.perf_counter() - t_coarse}
    return Detection("guided", contours, diagnostics=diag)


def _choose_all(evidence: dict, width: float | None, tol: float, kw: dict) -> dict:
    """Each contour's sections: the outline's with the profile width (and the proposals that take a
    line for the outer top edge), opposite sides chosen together."""
    sections = {}
    for cid, evs in evidence.items():
        w = width if cid == "outline" else None
        if w is not None:
            evs = [with_outer_proposals(ev, w, **kw) for ev in evs]
        adj = [None] * 4
        for i, j in ((0, 2), (1, 3)):
            adj[i], adj[j] = size_adjustments(evs[i], evs[j], w, tol)
        sections[cid] = [choose(ev, w, tol, a) for ev, a in zip(evs, adj)]
    return sections


def _measure_contour(img, c: Contour, bands, sections, faces, z, gsd, gsd_foot, width, p, diag):
    """Fine measurement and line fits of one contour's four sides."""
    names = ("top", "right", "bottom", "left")
    label = "panel" if c.id == "outline" else f"opening {c.id}"
    x = np.zeros(8)
    cov = np.zeros((8, 8))
    sides, pts_px, reasons, warnings, notes = [], [], [], [], []
    seen_ends = np.zeros((4, 2), bool)
    side_diag = {}
    for i, band in enumerate(bands):
        name = names[i] if c.id == "outline" else f"{c.id} {names[i]}"
        res = _measure_side(img, band, sections[i], faces[i], z, gsd, gsd_foot, width, p)
        side_diag[names[i]] = res.diag
        if res.reason is not None:
            why = f"side {name}: {res.reason}"
            reasons.append(why)
            sides.append(SideStats(names[i], **({} if res.stats is None else res.stats), reason=why))
            pts_px.append(np.zeros((0, 2)))
            continue
        sides.append(SideStats(names[i], **res.stats))
        seen_ends[i] = res.seen_ends
        x[2 * i:2 * i + 2] = res.beta
        cov[2 * i:2 * i + 2, 2 * i:2 * i + 2] = res.cov
        pts_px.append(res.points_px)
        notes.extend(f"side {name}: {w}" for w in res.notes)
    diag["sides"][c.id] = side_diag
    # the estimator's bias does not average out along a side, and may push every side the same
    # way (blur asymmetry): a systematic floor on the offsets, fully correlated between sides
    a_idx = np.arange(0, 8, 2)
    cov[np.ix_(a_idx, a_idx)] += (p.systematic_px * gsd) ** 2
    corners_seen = np.array([seen_ends[i - 1, 1] and seen_ends[i, 0] for i in range(4)])
    for i in np.nonzero(~corners_seen)[0]:
        warnings.append(f"{label} corner {('TL', 'TR', 'BR', 'BL')[i]} not seen: its position is extrapolated "
                        "from the sides")
    diag.setdefault("notes", []).extend(notes)
    if reasons:
        return ContourMeasurement(c.id, reason="; ".join(reasons), sides=tuple(sides), corners_seen=corners_seen,
                                  edge_points_px=tuple(pts_px), warnings=tuple(warnings))
    return ContourMeasurement(c.id, x=x, cov_x=cov, kind="lines", ref=_ref(c), sides=tuple(sides),
                              corners_seen=corners_seen, edge_points_px=tuple(pts_px), warnings=tuple(warnings))


@dataclass(frozen=True)
class _Img:
    """The image being measured: grey values, the camera's transfer curve, the camera, and the
    fine fits made so far (the same edge is never fitted twice)."""

    gray: np.ndarray
    tr: Transfer
    camera: Camera
    fine_cache: dict


@dataclass(frozen=True)
class _SideResult:
    reason: str | None
    beta: np.ndarray | None = None  # (a, b) of v = a + b·u on the band of the inner top edge
    cov: np.ndarray | None = None
    stats: dict | None = None
    seen_ends: tuple = (False, False)
    points_px: np.ndarray | None = None
    notes: tuple = ()
    diag: dict | None = None


def _mid_var(fit, um) -> float:
    """Variance of a fitted line's position at u = um: the fit's own, and the edge's local wander
    averaged over 50 mm stretches (see _measure_side)."""
    J = np.array([1.0, um])
    span = max(float(np.ptp(fit["u_in"])), 1.0) if "u_in" in fit else 1.0
    return float(J @ fit["cov"] @ J) + fit["wander"] ** 2 / max(span / 50.0, 1.0)


def _fine_width(img, bands, sections, z, gsd, p):
    """The profile width measured finely on the sides where both top edges are clear: (weighted
    mean mm, standard deviation of one profile's width mm, number of sides), or None.

    Each side's width is weighed by its variance (both edges' fits and wander); with three sides or
    more, one that disagrees with the others' median by more than three of its own sigmas (or of
    their spread) is left out. It carries a side whose inner top edge has no contrast from its
    outer top edge, and steadies the sides where both are seen."""
    ws, vs = [], []
    for band, sec in zip(bands, sections):
        if sec.line is None or sec.width_mm is None or not (sec.seen("top", 2 * p.min_contrast)
                                                             and sec.seen("outer", 2 * p.min_contrast)):
            continue
        got = []
        um = 0.5 * band.length
        for line, s in ((sec.line, sec.polarity["top"]), (sec.line.shifted(sec.width_mm), sec.polarity["outer"])):
            u, v, fit = _fine_two_pass(img, band, z, gsd, line, s, p, wide=True)
            if fit is None or _fit_problem((u, v, fit, z, gsd), p) is not None:
                break
            got.append((float(fit["beta"] @ [1.0, um]), _mid_var(fit, um)))
        if len(got) == 2:
            ws.append(got[1][0] - got[0][0])
            vs.append(got[0][1] + got[1][1])
    if len(ws) < 2:  # one side's width could be another edge's: it carries no other side
        return None
    w, var = np.array(ws), np.array(vs)
    if len(w) >= 3:
        med = float(np.median(w))
        mad = 1.4826 * float(np.median(np.abs(w - med)))
        keep = np.abs(w - med) <= 3.0 * np.maximum(np.sqrt(var), mad)
        w, var = w[keep], var[keep]
    wt = 1.0 / np.maximum(var, 1e-12)
    mean = float(np.sum(wt * w) / np.sum(wt))
    formal = float(np.sqrt(1.0 / np.sum(wt)))
    spread = float(np.sqrt(np.sum(wt * (w - mean) ** 2) / np.sum(wt))) if len(w) >= 2 else 0.0
    return mean, max(spread * np.sqrt(len(w)), formal * np.sqrt(len(w)), 0.2), len(w)


#: Coarsest ground sampling the guided detector measures at, mm per pixel: beyond it a profile's top
#: face is a couple of pixels wide and its edges cannot be told apart.
MAX_GSD_MM = 10.0

#: A side carried by its inner foot alone needs a cross-section seen at least this well (about one
#: and a half of its edges): the foot lies among magnets, grime and the profiles' shadows.
FOOT_ALONE_SCORE = 1.2

#: Weight of the outer top edge (less the width) beside the inner top edge when both are clean.
OUTER_WEIGHT = 0.33


def _measure_side(img, band: Band, sec: Section, face, z, gsd, gsd_foot, width, p) -> _SideResult:
    """Measure one side on the edge(s) its cross-section identified."""
    P, face_px = face
    d = {"contrast": {k: round(float(v), 3) for k, v in sec.contrast.items() if np.isfinite(v)},
         "score": round(sec.score, 3), "runner_up": round(sec.runner_up, 3),
         "v0_mm": None if sec.line is None else round(sec.line.v0, 2),
         "runner_up_v0_mm": None if sec.runner_up_v0 is None else round(sec.runner_up_v0, 2),
         "parallax_mm": None if P is None else round(P, 2)}
    if sec.line is None:
        return _SideResult(f"no straight formwork edge within ±{p.coarse_search_mm:g} mm of its design position "
                           f"({sec.reason}: hidden, missing, or the panel is elsewhere)", diag=d)
    if sec.ambiguous is not None:
        return _SideResult(f"ambiguous: {sec.ambiguous}; not measured", diag=d)
    if sec.runner_up >= p.ambiguity * sec.score:
        return _SideResult(f"ambiguous: two different edges explain the profile's cross-section almost equally "
                           f"(scores {sec.score:.2f} and {sec.runner_up:.2f}); not measured on either", diag=d)
    forced = {"rising": 1, "falling": -1}.get(p.polarity)
    roles = [r for r in ("top", "foot", "outer") if sec.seen(r, p.min_contrast) and (r != "outer" or width)
             and (r != "outer" or sec.width_mm is not None)]
    if forced is not None and sec.polarity.get("top") != forced:
        return _SideResult(f"its inner top edge does not step the forced way ({p.polarity})", diag=d)
    if not roles:
        return _SideResult("no edge of the profile has contrast along it", diag=d)
    fits = {}
    for r in roles:
        zr = 0.0 if r == "foot" else z
        line = sec.line.shifted(width[0]) if r == "outer" else sec.line  # roles: "outer" only with a width
        g = gsd_foot if r == "foot" else gsd
        u, v, fit = _fine_two_pass(img, band, zr, g, line, sec.polarity[r], p)
        if fit is not None:
            fits[r] = (u, v, fit, zr, g)
    um = 0.5 * band.length
    d["fits"] = {r: {"rms_mm": round(f[2]["rms"], 4), "n": f[2]["n"],
                     "v_mid_mm": round(float(f[2]["beta"] @ [1.0, um]) - (width[0] if r == "outer" else 0.0), 3)}
                 for r, f in fits.items()}
    if not fits:
        return _SideResult("edge not found along its length", diag=d)
    clean = {r: f for r, f in fits.items() if _fit_problem(f, p) is None}
    if not clean:
        r0 = next(iter(fits))
        u, _, fit, _, _ = fits[r0]
        return _SideResult(_fit_problem(fits[r0], p), stats=_stats(fit, len(u)), diag=d)
    if "top" in clean and "foot" in clean:
        # a vertical face: its top edge (on the top plane) and its foot (on the table) are one line, up
        # to the parallax of a profile height that differs from the design's. A difference that would
        # need a profile far taller or shorter than designed means one of them is another edge.
        hgt = _profile_height(img.camera, band, clean["top"][2], clean["foot"][2], z)
        lim = max(5.0, 0.05 * -z) + 3.0 * hgt["std_mm"]
        if not (np.isfinite(hgt["height_mm"]) and np.isfinite(lim)) or abs(hgt["height_mm"] + z) > lim:
            return _SideResult(f"its inner top edge and its inner foot imply a profile {hgt['height_mm'] + z:+.0f} mm off "
                               f"the design's height (limit ±{lim:.0f} mm): one of them is another edge; not measured",
                               diag=d)
    if "top" not in clean and "foot" in clean and "outer" in clean:
        # without the top edge, the foot and the outer edge (less the width) must tell the same story
        vf = clean["foot"][2]["beta"] @ [1.0, um]
        vo = clean["outer"][2]["beta"] @ [1.0, um] - width[0]
        lim = max(1.0, 4.0 * np.hypot(width[1], 2 * p.systematic_px * gsd))
        if abs(vf - vo) > lim:
            return _SideResult(f"its inner top edge has no clean contrast, and its inner foot and outer edge disagree "
                               f"by {vf - vo:+.1f} mm: not measured on either", diag=d)
    role = next(r for r in ("top", "outer", "foot") if r in clean)  # the foot, among magnets and grime, last
    if role == "foot" and sec.score < FOOT_ALONE_SCORE:
        return _SideResult(f"only its inner foot was measured, and the profile's cross-section is too weakly seen "
                           f"(score {sec.score:.2f}, needs {FOOT_ALONE_SCORE:g}) to trust it alone; not measured", diag=d)
    u, v, fit, zr, g = fits[role]
    beta = np.array(fit["beta"], float)
    cov = np.array(fit["cov"], float)
    notes = []
    if role == "outer":
        beta[0] -= width[0]
        cov[0, 0] += width[1] ** 2
    used = [role]
    if role == "top" and "outer" in clean and width is not None:
        # both edges of the top face seen cleanly: their mean, less half the width, cancels what shifts
        # the two edges of one face apart or together (rounded or worn edges, a highlight, blur)
        fo = clean["outer"][2]
        # weights by variance (the outer edge's own, and the width's), the outer one at most OUTER_WEIGHT
        var_t = _mid_var(fit, um)
        var_o = _mid_var(fo, um) + width[1] ** 2 / max(width[2], 1)
        wo = min(OUTER_WEIGHT, var_t / (var_t + var_o))
        beta = (1 - wo) * beta + wo * (np.asarray(fo["beta"], float) - [width[0], 0.0])
        cov = (1 - wo) ** 2 * cov + wo**2 * np.asarray(fo["cov"], float)
        # the width's own uncertainty (the profiles' spread over the sides that gave it)
        cov[0, 0] += (wo * width[1] / np.sqrt(max(width[2], 1))) ** 2
        fit = {**fit, "straight": max(fit["straight"], fo["straight"]),
               "wander": float(np.sqrt(0.5 * (fit["wander"] ** 2 + fo["wander"] ** 2)))}
        used.append("outer")
    d["edges_used"] = [ROLE_NAMES[r] for r in used]
    d["polarity"] = "rising" if sec.polarity[role] > 0 else "falling"
    # the edge wanders about its line (clutter close to the edge, residue, shading across the face):
    # local effects correlated over ~50 mm, which the residuals' correlation inflation underrates; over
    # a side they average as independent 50 mm stretches, on the offset and on the angle. The
    # estimator's bias (systematic_px) adds a tilt between the ends that does not average at all.
    inl = fit["inliers"]
    span = max(float(np.ptp(u[inl])), 1.0)
    n_seg = max(span / 50.0, 1.0)
    cov[0, 0] += fit["wander"] ** 2 / n_seg
    cov[1, 1] += 12.0 * fit["wander"] ** 2 / (n_seg * span**2) + (p.systematic_px * g / span) ** 2
    if fit["off_line"] is not None:
        fr, off = fit["off_line"]
        cov[0, 0] += (0.5 * off) ** 2
        notes.append(f"{100 * fr:.0f}% of its edge stands {off:+.2f} mm off the line through the rest; "
                     "uncertainty raised accordingly")
    if role == "top" and face_px is not None and face_px < p.edge_on_px:
        bias = p.edge_on_bias_px * (1.0 - face_px / p.edge_on_px) * gsd
        cov[0, 0] += bias**2
        notes.append(f"its inner face is seen nearly edge-on ({face_px:.1f} px wide); uncertainty raised by "
                     f"{2 * bias:.2f} mm")
    if "top" in clean and "foot" in clean:
        d["height"] = hgt
    inl = fit["inliers"]
    reach = p.corner_reach * band.length + p.end_margin_mm
    ends = (bool(u[inl].min() <= reach), bool(u[inl].max() >= band.length - reach))
    P3 = band.start + u[inl][:, None] * band.d + v[inl][:, None] * band.m
    pts = img.camera.project(to_3d(P3[:: max(1, len(P3) // 400)], zr))
    return _SideResult(None, beta, cov, _stats(fit, len(u)), ends, pts, tuple(notes), d)


def _fine_two_pass(img: "_Img", band, z, gsd, line: Line, s: int, p: GuidedParams, wide: bool = False):
    """Fine points and robust line: a first pass in a window twice as wide follows the edge where the
    coarse line's angle is a little off; the second pass measures in the normal window around the
    first pass's line. ``wide``: the fitted line may stand as far from the coarse one as the wide
    window reaches (the width pass, whose coarse outer line carries the coarse width's error), else
    only the normal window. Results are kept in ``img.fine_cache`` (the width pass and the side's
    measurement fit the same edges)."""
    h = p.fine_halfwidth_mm or max(3.0, 2.5 * coarse_step_mm(gsd) + 1.0)
    h1 = max(2 * h, 8.0)
    key = (band.start.tobytes(), band.d.tobytes(), float(z), round(line.v0, 9), round(line.slope, 12), s)
    hit = img.fine_cache.get(key)
    if hit is None:
        hit = img.fine_cache[key] = _fine_fit(img, band, z, gsd, line, s, p, h, h1)
    u, v, fit = hit
    if fit is not None:
        # the fine line may follow the edge a little off the coarse one (within the normal window: the
        # coarse line is good to a step or two), never wander to another edge
        ui = u[fit["inliers"]]
        a, b = fit["beta"]
        if np.any(np.abs(a + b * ui - line.at(ui)) > (h1 if wide else h)):
            fit = None
    return u, v, fit


def _fine_fit(img: "_Img", band, z, gsd, line: Line, s: int, p: GuidedParams, h: float, h1: float):
    """The passes of :func:`_fine_two_pass`: (u, v, fit or None)."""
    gray, tr, camera = img.gray, img.tr, img.camera
    u, v, ok = _fine_side(gray, tr, camera, band, z, gsd, line, s, p)
    fit = _robust_line(u, v, ok, gsd)
    if fit is None or _fit_problem((u, v, fit, z, gsd), p) is not None:
        # the coarse line's angle may be a little off: follow the edge in a wider window first
        u, v, ok = _fine_side(gray, tr, camera, band, z, gsd, line, s, p, halfwidth_mm=h1)
        fit = _robust_line(u, v, ok, gsd)
    if fit is not None and fit["n"] >= p.min_points:
        # measure again in a window centred on the fitted edge: the samples then lie symmetric about
        # the edge, and the peak interpolation's phase error (0.01-0.02 px) cancels
        a, b = fit["beta"]
        line = Line(float(a + b * line.u_c), float(b), line.u_c)
        u, v, ok = _fine_side(gray, tr, camera, band, z, gsd, line, s, p)
        fit = _robust_line(u, v, ok, gsd)
    return u, v, fit


def _stats(fit, n_u) -> dict:
    return {"n_points": fit["n"], "fraction_seen": float(fit["n"] / n_u), "rms_mm": fit["rms"],
            "straightness_mm": fit["straight"]}


def _fit_problem(f, p) -> str | None:
    """Why a fitted edge cannot carry its side, or None."""
    u, v, fit, _, g = f
    frac = fit["n"] / len(u)
    if frac < p.min_fraction_seen or fit["n"] < p.min_points:
        return f"only {100 * frac:.0f}% of its length seen (needs {100 * p.min_fraction_seen:.0f}%)"
    if fit["off_line"] is not None and abs(fit["off_line"][1]) > p.max_step_mm:
        fr, off = fit["off_line"]
        return (f"{100 * fr:.0f}% of its edge stands {off:+.1f} mm off the straight line through the rest (a bent, "
                "split or displaced profile?): not measured as one straight side")
    if fit["rms"] > p.max_rms_px * g:
        return (f"edge residual {fit['rms']:.2f} mm RMS is far above the noise level (limit {p.max_rms_px * g:.2f} mm): "
                "not a clean formwork edge")
    return None


def _profile_height(camera: Camera, band: Band, fit_top, fit_foot, z) -> dict:
    """Profile height from the parallax between the inner top edge and the inner foot.

    The top edge's line was measured on the plane z (the design height); the true top edge lies on
    the same rays, at the height h where they stand directly above the foot (a vertical face).
    Evaluated at the side's middle; the standard uncertainty from the two lines' covariances.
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
    var = dh_t**2 * (var_t + (0.5 * fit_top["straight"]) ** 2) + dh_f**2 * (var_f + (0.5 * fit_foot["straight"]) ** 2)
    return {"height_mm": h, "std_mm": float(np.sqrt(var))}

def _ref(contour: Contour):
    bands = _bands(contour)
    return (np.array([b.start for b in bands]), np.array([b.d for b in bands]), np.array([b.m for b in bands]))
