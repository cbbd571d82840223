"""Model-guided sub-pixel edge measurement (formcheck's default detector).

How it works (``docs/detector.md`` explains the choices):

1. **Bands.** For every side of every contour, the design and the camera model predict where
   the side's inner top edge (z = -thickness) must appear. The image is sampled through the
   camera model (lens distortion included) on a grid of table points ``A + u·d + v·m`` on the
   plane z = -thickness, ``u`` along the side, ``v`` across it toward the formwork: the band
   is a rectified strip in table millimetres, so a found edge position is already a table
   coordinate.
2. **Coarse search** (the panel may stand centimetres off its design position, a side may be
   rotated by a few degrees): in a wide band (±``coarse_search_mm``) the polarity-signed
   derivative's peaks in every column vote in a Hough accumulator over angle and offset. A
   candidate line must pass the *profile test*: beyond it, toward the formwork, the image
   stays at the new level for ``strip_mm`` (the profile's top face), which rejects painted
   plotter lines, rebar and other thin stripes. The passing line with the largest support x
   step wins; a same-polarity candidate at the predicted parallax inward of a comparable one
   is taken for the bottom edge of the inner face and dropped.
3. **Polarity** (``polarity="auto"``): the polarity whose coarse outline best fits the design's
   size (the wrong one locks onto outer edges or face bottoms: tens of mm off); when both fit
   within 3 mm, per-side votes from the edge geometry decide.
4. **Fine measurement**: one profile every third pixel along the side, sampled every pixel
   (bicubic, from the Gaussian-smoothed image's gradient, σ = 0.7 px) in a narrow window
   around the coarse line; the peak of the polarity-signed derivative is refined by a parabola
   through the logs of the three samples around it (exact for a Gaussian-blurred step).
5. **Robust fit**: a Tukey-weighted line fit, started from the line through the majority of the
   points, rejects what crosses the band (rebar ends, magnets, stains, shadow borders, an
   occluder's edge); a long stretch standing steadily off the line (a bent, split or displaced
   profile) is reported instead of dropped. The inliers' residuals give the line's covariance
   (inflated for their correlation along the side), its RMS, and the straightness.
6. Corners are the intersections of adjacent lines (:func:`formcheck.detect.lines_to_corners`).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..camera import Camera
from ..design import Contour, Design, contour_sides
from ..deviation import deviation_vector
from ..project import edge_height_mm, to_3d
from . import ContourMeasurement, Detection, SideStats, lines_to_corners

__all__ = ["detect", "GuidedParams"]


@dataclass(frozen=True)
class GuidedParams:
    """Parameters of the guided detector (lengths in mm on the plane of the measured edge).

    Attributes
    ----------
    polarity : str
        ``"auto"``, ``"rising"`` (formwork brighter than the concrete side) or ``"falling"``.
    coarse_search_mm : float
        Half-width of the coarse search band around each predicted side.
    max_angle_deg : float
        Largest rotation of a side searched for.
    strip_mm : float
        Width beyond an edge that must look like the profile's top face.
    min_contrast : float
        Smallest edge step accepted, grey levels.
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
    min_contrast: float = 12.0
    fine_halfwidth_mm: float | None = None
    end_margin_mm: float = 20.0
    min_fraction_seen: float = 0.4
    min_points: int = 30
    corner_reach: float = 0.12
    max_rms_px: float = 0.75
    systematic_px: float = 0.01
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


@dataclass(frozen=True)
class _Band:
    start: np.ndarray  # (2,) table mm
    d: np.ndarray  # (2,) unit direction along the side
    m: np.ndarray  # (2,) unit normal toward the formwork
    length: float


def _bands(contour: Contour) -> list[_Band]:
    c, d, n = contour_sides(contour.corners_mm)
    m = -n if contour.is_opening else n
    L = contour.side_lengths_mm
    return [_Band(c[i], d[i], m[i], float(L[i])) for i in range(4)]


def _sample(gray: np.ndarray, px_x: np.ndarray, px_y: np.ndarray) -> np.ndarray:
    """Bilinear samples of ``gray`` at float pixel positions (same shapes), NaN outside.

    Samples straight from the uint8 image (no float copy of the region): the rounding to whole
    grey levels is irrelevant to the coarse search, which is all this serves.
    """
    H, W = gray.shape
    s = cv2.remap(gray, px_x.astype(np.float32), px_y.astype(np.float32), cv2.INTER_LINEAR,
                  borderMode=cv2.BORDER_REPLICATE).astype(np.float32)
    inside = (px_x >= 0) & (px_x <= W - 1) & (px_y >= 0) & (px_y <= H - 1)
    s[~inside] = np.nan
    return s


def _band_pixels(camera: Camera, band: _Band, z: float, u, v, node_mm: float = 20.0):
    """Pixel positions of the band grid, shape (len(v), len(u)) each.

    Exact projections on every column at v nodes ``node_mm`` apart, linear in between: over
    20 mm the projection (distortion included) departs from linear by far less than 0.05 px,
    which the coarse search, sampling every 1.5 mm, cannot see.
    """
    n_nodes = max(2, int(np.ceil((v[-1] - v[0]) / node_mm)) + 1)
    vn = np.linspace(v[0], v[-1], n_nodes)
    U, VN = np.meshgrid(u, vn)
    pts = band.start + U.ravel()[:, None] * band.d + VN.ravel()[:, None] * band.m
    px = camera.project(to_3d(pts, z)).reshape(n_nodes, len(u) * 2)
    # linear interpolation between nodes as one small matrix product
    pos = np.interp(v, vn, np.arange(n_nodes))
    i0 = np.clip(np.floor(pos).astype(int), 0, n_nodes - 2)
    f = pos - i0
    M = np.zeros((len(v), n_nodes))
    M[np.arange(len(v)), i0] = 1 - f
    M[np.arange(len(v)), i0 + 1] += f
    out = (M @ px).reshape(len(v), len(u), 2)
    return out[..., 0], out[..., 1]


def _profile_along(B: np.ndarray, row: float, slope_rows: np.ndarray, offs: np.ndarray) -> np.ndarray:
    """Median over columns of B along a line (row + offs + slope_rows[k], nearest row) for each
    offset, shape (len(offs),); NaN where the line leaves the band. For the profile test only,
    which needs the coarse step's accuracy, not a fraction of it."""
    Nr0, Nu = B.shape
    idx = np.rint(row + offs[:, None] + slope_rows[None, :]).astype(int)
    if idx.min() < 0 or idx.max() >= Nr0:
        return np.full(len(offs), np.nan)
    return np.median(B[idx, np.arange(Nu)[None, :]], axis=1)


@dataclass(frozen=True)
class _Coarse:
    v0: float  # edge offset at the band's u_c, mm
    slope: float  # tan(angle)
    u_c: float
    support: float  # fraction of columns on the line
    step: float  # grey-level step across the edge


def _coarse_step_mm(gsd: float) -> float:
    """Sampling step across a coarse band: about a pixel, never under 1.5 mm (the fine stage refines)."""
    return max(1.5, 0.9 * gsd)


def _column_peaks(G: np.ndarray, thr: float, k: int = 6):
    """Up to k local maxima per column of G above thr: (row (float, parabola-refined), col, value)."""
    Gm, G0, Gp = G[:-2], G[1:-1], G[2:]
    cand = np.where((G0 > Gm) & (G0 >= Gp) & (G0 > thr), G0, -np.inf)
    k = min(k, cand.shape[0])
    # rows of the k largest per column (partitioned along contiguous memory: transposed)
    top = np.argpartition(-np.ascontiguousarray(cand.T), k - 1, axis=1)[:, :k].T  # (k, Nu)
    c = np.broadcast_to(np.arange(cand.shape[1]), top.shape)
    val = cand[top, c]
    keep = np.isfinite(val)
    r, c, val = top[keep], c[keep], val[keep]
    if len(r) == 0:
        return np.zeros(0), np.zeros(0, int), np.zeros(0)
    a, b, cc = Gm[r, c], G0[r, c], Gp[r, c]
    den = a - 2 * b + cc
    off = np.where(den < 0, 0.5 * (a - cc) / np.where(den < 0, den, -1), 0.0)
    return r + 1 + np.clip(off, -0.5, 0.5), c, val


def _coarse_side(gray, camera, band: _Band, z, gsd, p: GuidedParams, P: float | None = None):
    """Coarse candidate line of one side for each polarity: {+1: _Coarse or None, -1: ...}.

    ``P``: the parallax of the face below the edge (:func:`_face_geometry`), None when hidden.
    """
    V = p.coarse_search_mm
    dv = _coarse_step_mm(gsd)
    margin = min(V, 0.25 * band.length)
    Nu = int(np.clip((band.length - 2 * margin) / 20.0, 20, 64))
    u = np.linspace(margin, band.length - margin, Nu)
    pad = p.strip_mm + 5
    v = np.arange(-V - pad, V + pad + dv / 2, dv)
    px, py = _band_pixels(camera, band, z, u, v)
    B = _sample(gray, px, py)
    if np.all(np.isnan(B)):
        return {1: None, -1: None}  # the band lies outside the image
    nan = np.isnan(B)
    if nan.any():
        B = np.where(nan, np.nanmedian(B), B)
    B = B.astype(np.float64)
    G = np.diff(B, axis=0)  # grey levels per dv, located at v[:-1] + dv/2
    u_c = float(np.mean(u))
    du_range = max(u[-1] - u[0], 1.0)
    ang_step = np.degrees(np.arctan(3.0 * dv / du_range))  # a line may be off by 1.5 dv at the ends
    angles = np.arange(-p.max_angle_deg, p.max_angle_deg + ang_step / 2, ang_step)
    slopes = np.tan(np.radians(angles))
    strip_rows = int(round(p.strip_mm / dv))
    gap = int(np.ceil(3.0 / dv))
    offs = np.arange(-strip_rows - 1, strip_rows + 2, dtype=float)
    out = {}
    for s in (1, -1):
        rr, cc, val = _column_peaks(s * G, 0.25 * p.min_contrast * min(1.0, dv / max(gsd, 1e-9)))
        out[s] = None
        if len(rr) < 0.3 * Nu:
            continue
        v_pt = v[0] + dv / 2 + rr * dv
        uu = u[cc] - u_c
        # Hough vote: offset at u_c for every angle
        off = v_pt[None, :] - uu[None, :] * slopes[:, None]  # (n_ang, n_pts)
        bins = np.floor((off + V) / dv).astype(int)
        okb = (bins >= 0) & (bins < int(2 * V / dv) + 1)
        nb = int(2 * V / dv) + 2
        ja = np.repeat(np.arange(len(slopes))[:, None], len(rr), axis=1)
        acc = np.bincount((ja[okb] * nb + bins[okb]), minlength=len(slopes) * nb).reshape(len(slopes), nb).astype(float)
        acc = acc[:, :-2] + acc[:, 1:-1] + acc[:, 2:]  # the angle step lets a line spread over three bins
        passing = []
        top_votes = None
        for _ in range(5):
            j, b = np.unravel_index(int(np.argmax(acc)), acc.shape)
            votes = acc[j, b]
            top_votes = votes if top_votes is None else top_votes
            if votes < max(p.min_fraction_seen * 0.8 * Nu, 0.5 * top_votes):
                break
            v0 = -V + (b + 1.5) * dv
            # refine with the points near this line
            near = np.abs(v_pt - (v0 + uu * slopes[j])) < 2.5 * dv
            if near.sum() >= 3 and np.ptp(uu[near]) > 0:
                (v0r, sl), _ = _wls_line(uu[near], v_pt[near], np.ones(int(near.sum())))
            else:
                v0r, sl = v0, slopes[j]
            lo = max(0, b - gap - 1)
            acc[:, lo:b + gap + 2] = -1
            # profile test: beyond the edge, the profile's top face for strip_mm; judged on the
            # columns that support the line (an occluder over the rest must not decide it)
            row = (v0r - v[0]) / dv
            cols = np.unique(cc[near]) if near.sum() >= 3 else np.arange(Nu)
            prof = _profile_along(B[:, cols], row, (u[cols] - u_c) * sl / dv, offs)
            if np.any(np.isnan(prof)):
                continue
            inner = prof[: strip_rows + 1 - gap]
            outer = prof[strip_rows + 1 + gap:]
            lvl_in = float(np.sort(inner)[len(inner) // 2])
            o_sorted = np.sort(s * outer)  # ascending in the step's direction
            step = float(o_sorted[len(o_sorted) // 2]) - s * lvl_in
            worst = float(o_sorted[len(o_sorted) // 10]) - s * lvl_in
            if step >= p.min_contrast and worst >= 0.6 * step:
                passing.append(_Coarse(float(v0r), float(sl), u_c, float(votes / Nu), step))
        if P is not None and len(passing) > 1 and abs(P) > 2 * max(4.0, 3.0 * dv):
            # a visible inner face whose bottom edge steps the same way as its top edge: the
            # candidate lying the predicted parallax inward of another is that bottom edge
            tol = max(4.0, 3.0 * dv, 0.15 * abs(P))

            def is_bottom_of(c, o):
                if abs((c.v0 - o.v0) - P) >= tol or o.step * o.support < 0.7 * c.step * c.support:
                    return False
                # between a face's bottom and top edges the level never steps back; between a
                # profile's inner edge and anything beyond the profile it does (the outer edge)
                n = int((o.v0 - c.v0 - 6.0) / dv)
                if n < 2:
                    return False
                offs = 3.0 / dv + np.arange(n, dtype=float)
                prof = _profile_along(B, (c.v0 - v[0]) / dv, (u - u_c) * c.slope / dv, offs)
                if np.any(np.isnan(prof)):
                    return False
                return bool(np.min(s * (prof - np.median(prof[:3]))) > -0.5 * c.step)

            passing = [c for c in passing if not any(is_bottom_of(c, o) for o in passing if o is not c)]
        # the formwork edge is long and strongly contrasted: score support x step
        out[s] = max(passing, key=lambda c: c.support * c.step) if passing else None
    return out


def _fine_side(gray, camera, band: _Band, z, gsd, coarse: _Coarse, s: int, p: GuidedParams):
    """Sub-pixel edge points along one side: u (mm), v (mm) and the mask of columns that have one.

    The image is smoothed (Gaussian, σ = 0.7 px) and differentiated in the pixel domain; the
    directional derivative across the edge is sampled every pixel (bicubic) along a window
    around the coarse line, and its peak is refined by a parabola through the log of the three
    samples around it (exact for a Gaussian-blurred step).
    """
    h = p.fine_halfwidth_mm or max(3.0, 2.5 * _coarse_step_mm(gsd) + 1.0)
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
    gx, gy, ok_px = _sample_gradient(gray, pix[..., 0], pix[..., 1])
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
    # contrast gate: a real step of the expected sign (peak gradient of a blurred step ~ step / 3 px)
    med = np.median(gmax[good_col & interior]) if np.any(good_col & interior) else 0.0
    ok = good_col & interior & (gmax >= max(p.min_contrast / 6.0, 0.35 * med))
    return u, vc + t_edge, ok


def _sample_gradient(gray, px_x, px_y, sigma_px: float = 0.7):
    """Image gradient (per pixel) of the Gaussian-smoothed image, sampled (bicubic) at float positions."""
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
    crop = gray[y0:y1, x0:x1].astype(np.float32)
    sm = cv2.GaussianBlur(crop, (0, 0), sigma_px)
    gx = cv2.Sobel(sm, cv2.CV_32F, 1, 0, ksize=1, scale=0.5)  # central difference
    gy = cv2.Sobel(sm, cv2.CV_32F, 0, 1, ksize=1, scale=0.5)
    mx = (px_x - x0).astype(np.float32)
    my = (px_y - y0).astype(np.float32)
    # cubic: bilinear interpolation would put every peak on a pixel node (pixel locking)
    sx = cv2.remap(gx, mx, my, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REPLICATE)
    sy = cv2.remap(gy, mx, my, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REPLICATE)
    return sx, sy, inside


def _wls_line(x, y, w):
    """Weighted least-squares line y = a + b·x in closed form: (a, b), and (XᵀWX)⁻¹ (2, 2)."""
    sw, sx, sy = w.sum(), (w * x).sum(), (w * y).sum()
    sxx, sxy = (w * x * x).sum(), (w * x * y).sum()
    det = sw * sxx - sx * sx
    b = (sw * sxy - sx * sy) / det
    a = (sy - b * sx) / sw
    return np.array([a, b]), np.array([[sxx, -sx], [-sx, sw]]) / det


def _initial_line(uu, vv, tol, n_seg: int = 6):
    """A starting line that follows the majority of the points, not a compromise between two
    stretches: through the medians of two of ``n_seg`` stretches of the side, the pair whose line
    has the most points within ``tol``."""
    m = len(uu) // n_seg
    if m < 3:
        return _wls_line(uu, vv, np.ones_like(uu))[0]
    med = np.column_stack([np.median(uu[: m * n_seg].reshape(n_seg, m), axis=1),
                           np.median(vv[: m * n_seg].reshape(n_seg, m), axis=1)])
    i, j = np.triu_indices(len(med), 1)
    du = med[j, 0] - med[i, 0]
    good = du != 0
    if not np.any(good):
        return _wls_line(uu, vv, np.ones_like(uu))[0]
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
            beta, _ = _wls_line(uu, vv, w)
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
    beta, XtX_inv = _wls_line(ui, vv[inl], np.ones(int(inl.sum())))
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
    full_r = v - (beta[0] + beta[1] * u)
    step = float(np.median(np.diff(ui))) if len(ui) > 1 else 1.0
    win = max(int(round(50.0 / max(step, 1e-6))), 1)
    sm = np.convolve(r_in, np.ones(win) / win, mode="valid") if len(r_in) >= win else np.array([np.mean(r_in)])
    idx_ok = np.nonzero(ok)[0][inl]
    return {"beta": beta, "cov": cov, "rms": float(np.sqrt(np.mean(r_in**2))), "straight": float(np.max(np.abs(sm))),
            "inliers": idx_ok, "n": int(inl.sum()), "rho": rho, "resid": full_r,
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
    gray : ndarray, shape (H, W), uint8
        The original image (not undistorted: the camera model handles distortion).
    camera : Camera
        Posed camera for this image.
    design : Design
    **params
        Fields of :class:`GuidedParams`.

    Returns
    -------
    Detection
    """
    import time

    t_start = time.perf_counter()
    p = GuidedParams(**params)
    z = edge_height_mm(design)
    centre = design.outline.corners_mm.mean(axis=0)
    gsd = camera.gsd_mm([centre[0], centre[1], z])
    diag: dict = {"gsd_mm": gsd}

    # ---- coarse search on every side of every contour
    coarse: dict[str, list] = {}
    faces: dict[str, list] = {}
    bands_of = {c.id: _bands(c) for c in design.contours}
    for c in design.contours:
        faces[c.id] = [_face_geometry(camera, band, z) for band in bands_of[c.id]]
        coarse[c.id] = [_coarse_side(gray, camera, band, z, gsd, p, face[0])
                        for band, face in zip(bands_of[c.id], faces[c.id])]

    t_coarse = time.perf_counter()
    # ---- polarity
    if p.polarity == "auto":
        s, why = _choose_polarity(design, [f[0] for f in faces["outline"]], coarse["outline"], gsd)
        diag["polarity_rule"] = why
    else:
        s = 1 if p.polarity == "rising" else -1
    diag["polarity"] = "rising" if s == 1 else "falling"

    contours = {}
    names = ("top", "right", "bottom", "left")
    n_missing_outline = sum(r[s] is None for r in coarse["outline"])
    if n_missing_outline == 4:
        return Detection("guided", {}, reason="panel not found: no formwork edge along any side within "
                         f"±{p.coarse_search_mm:g} mm of the design position", diagnostics=diag)
    for c in design.contours:
        bands = bands_of[c.id]
        x = np.zeros(8)
        cov = np.zeros((8, 8))
        sides, pts_px, reasons, warnings = [], [], [], []
        seen_ends = np.zeros((4, 2), bool)
        warnings_side: list[str] = []
        for i, band in enumerate(bands):
            cs = coarse[c.id][i][s]
            if cs is None:
                reasons.append(f"side {names[i]}: no straight formwork edge over {100 * p.min_fraction_seen:.0f}% "
                               f"of its length within ±{p.coarse_search_mm:g} mm of its design position "
                               "(hidden, missing, or the panel is elsewhere)")
                sides.append(SideStats(names[i], reason=reasons[-1]))
                pts_px.append(np.zeros((0, 2)))
                continue
            u, v, ok = _fine_side(gray, camera, band, z, gsd, cs, s, p)
            fit = _robust_line(u, v, ok, gsd)
            if fit is None:
                reasons.append(f"side {names[i]}: edge not found along its length")
                sides.append(SideStats(names[i], reason=reasons[-1]))
                pts_px.append(np.zeros((0, 2)))
                continue
            frac = fit["n"] / len(u)
            stats = SideStats(names[i], fit["n"], float(frac), fit["rms"], fit["straight"])
            inl = fit["inliers"]
            if frac < p.min_fraction_seen or fit["n"] < p.min_points:
                why = (f"side {names[i]}: only {100 * frac:.0f}% of its length seen "
                       f"(needs {100 * p.min_fraction_seen:.0f}%)")
                reasons.append(why)
                sides.append(SideStats(**{**stats.__dict__, "reason": why}))
            elif fit["off_line"] is not None and abs(fit["off_line"][1]) > p.max_step_mm:
                fr, off = fit["off_line"]
                why = (f"side {names[i]}: {100 * fr:.0f}% of its edge stands {off:+.1f} mm off the straight line "
                       "through the rest (a bent, split or displaced profile?): not measured as one straight side")
                reasons.append(why)
                sides.append(SideStats(**{**stats.__dict__, "reason": why}))
            elif fit["rms"] > p.max_rms_px * gsd:
                why = (f"side {names[i]}: edge residual {fit['rms']:.2f} mm RMS is far above the noise level "
                       f"(limit {p.max_rms_px * gsd:.2f} mm): not a clean formwork edge")
                reasons.append(why)
                sides.append(SideStats(**{**stats.__dict__, "reason": why}))
            else:
                sides.append(stats)
            reach = p.corner_reach * band.length + p.end_margin_mm
            seen_ends[i, 0] = u[inl].min() <= reach
            seen_ends[i, 1] = u[inl].max() >= band.length - reach
            x[2 * i:2 * i + 2] = fit["beta"]
            cov[2 * i:2 * i + 2, 2 * i:2 * i + 2] = fit["cov"]
            # the edge wanders about its line by up to the straightness (clutter close to the edge,
            # a slight bow): local effects that do not average out; half of it on the offset
            cov[2 * i, 2 * i] += (0.5 * fit["straight"]) ** 2
            if fit["off_line"] is not None:
                # a small step along the side (a joint between profiles): the side's position is
                # uncertain by the step
                fr, off = fit["off_line"]
                cov[2 * i, 2 * i] += (0.5 * off) ** 2
                warnings_side.append(f"side {names[i]}: {100 * fr:.0f}% of its edge stands {off:+.2f} mm off the "
                                     "line through the rest; uncertainty raised accordingly")
            d_face = faces[c.id][i][1]
            if d_face is not None and d_face < p.edge_on_px:
                # the face below the edge is seen nearly edge-on: its bottom edge (opposite polarity)
                # lies within the blur and pulls the estimate by up to a few tenths of a pixel (docs/detector.md)
                bias = p.edge_on_bias_px * (1.0 - d_face / p.edge_on_px) * gsd
                cov[2 * i, 2 * i] += bias**2
                warnings_side.append(f"side {names[i]}: its inner face is seen nearly edge-on ({d_face:.1f} px wide); "
                                     f"uncertainty raised by {2 * bias:.2f} mm")
            P = band.start + u[inl][:, None] * band.d + v[inl][:, None] * band.m
            pts_px.append(camera.project(to_3d(P[:: max(1, len(P) // 400)], z)))
        # the estimator's bias does not average out along a side, and may push every side the same
        # way (blur asymmetry): a systematic floor on the offsets, fully correlated between sides
        a_idx = np.arange(0, 8, 2)
        cov[np.ix_(a_idx, a_idx)] += (p.systematic_px * gsd) ** 2
        # corner i joins side i-1 (its end) and side i (its start)
        corners_seen = np.array([seen_ends[i - 1, 1] and seen_ends[i, 0] for i in range(4)])
        label = "panel" if c.id == "outline" else f"opening {c.id}"
        for i in np.nonzero(~corners_seen)[0]:
            warnings.append(f"{label} corner {('TL', 'TR', 'BR', 'BL')[i]} not seen: its position is extrapolated "
                            "from the sides")
        diag.setdefault("notes", []).extend(warnings_side)
        if reasons:
            contours[c.id] = ContourMeasurement(c.id, reason="; ".join(reasons), sides=tuple(sides),
                                                corners_seen=corners_seen, edge_points_px=tuple(pts_px),
                                                warnings=tuple(warnings))
        else:
            contours[c.id] = ContourMeasurement(c.id, x=x, cov_x=cov, kind="lines", ref=_ref(c), sides=tuple(sides),
                                                corners_seen=corners_seen, edge_points_px=tuple(pts_px),
                                                warnings=tuple(warnings))
    diag["timings_s"] = {"coarse search": t_coarse - t_start, "fine measurement + fits": time.perf_counter() - t_coarse}
    return Detection("guided", contours, diagnostics=diag)


def _choose_polarity(design: Design, parallax: list, coarse_outline: list, gsd: float):
    """Which way the formwork edge steps: +1 rising (formwork brighter), -1 falling.

    Per side where both polarities found a candidate, the pair is explained by the geometry:
    the bottom edge of a visible inner face lies at a predicted parallax inward of the top
    edge (and steps the other way when the face is darker than both neighbours), and the
    profile's outer edge lies outward. The side votes for the polarity whose candidate is the
    top edge; otherwise for the clearly stronger step (the profile top is the most contrasted
    straight edge about); otherwise, for the inner one (the other is the profile's outer edge).
    The polarity whose coarse outline fits the design's size better wins; the votes decide when
    both fit within 3 mm.
    """
    votes = 0.0
    for P, res in zip(parallax, coarse_outline):
        r, f = res[1], res[-1]
        if r is None or f is None:
            continue
        tol = max(4.0, 3.0 * _coarse_step_mm(gsd), 0.15 * abs(P or 0.0))
        if P is not None and abs((f.v0 - r.v0) - P) < tol:
            votes += 1.0  # the falling edge is the bottom of the face below a rising top edge
        elif P is not None and abs((r.v0 - f.v0) - P) < tol:
            votes -= 1.0
        elif max(r.step, f.step) > 1.25 * min(r.step, f.step):
            votes += 1.0 if r.step > f.step else -1.0  # the profile's top is the strongest edge about
        else:
            votes += 1.0 if r.v0 < f.v0 else -1.0  # as strong: the other one is the profile's outer edge
    costs = {s_: _polarity_cost(design, [r[s_] for r in coarse_outline]) for s_ in (1, -1)}
    if abs(costs[1] - costs[-1]) > 3.0 or votes == 0:
        return (1 if costs[1] <= costs[-1] else -1), (f"fit to design (rising {costs[1]:.0f} mm, "
                                                       f"falling {costs[-1]:.0f} mm)")
    return (1 if votes > 0 else -1), f"edge geometry (vote {votes:+.0f})"


def _face_geometry(camera: Camera, band: _Band, z: float) -> tuple[float | None, float | None]:
    """How the vertical face below a side's measured edge is seen, at the side's middle.

    Returns ``(parallax_mm, width_px)``: the offset (band v, mm, negative toward the concrete)
    at which the face's bottom edge (z = 0) appears on the measured plane, and the face's
    apparent width in pixels; ``(None, None)`` when the face is hidden (the camera is on the
    formwork's side of the edge).
    """
    mid = band.start + 0.5 * band.length * band.d
    C = camera.centre_table_mm
    if (C[:2] - mid) @ band.m >= 0:
        return None, None
    q = camera.project(np.array([[mid[0], mid[1], z], [mid[0], mid[1], 0.0], [*(mid + band.m), z]]))
    back = camera.pixel_to_table(q[1:2], z)[0]
    n_px = (q[2] - q[0]) / max(np.linalg.norm(q[2] - q[0]), 1e-12)
    return float((back - mid) @ band.m), float(abs((q[1] - q[0]) @ n_px))


def _polarity_cost(design: Design, found: list) -> float:
    """How badly a polarity's coarse outline disagrees with the design's size, mm.

    Mean |width deviation| and |height deviation| over the pairs of opposite sides both found (a
    placement error changes neither); infinite when no pair was found. The wrong polarity finds
    the profiles' outer edges or their inner faces' bottom edges: tens of millimetres off.
    """
    x = np.array([[0.0, 0.0] if f is None else [f.v0 - f.slope * f.u_c, f.slope] for f in found]).ravel()
    corners = lines_to_corners(x, *_ref(design.outline))
    dv_ = deviation_vector(corners, design.outline.corners_mm)
    terms = []
    if found[1] is not None and found[3] is not None:
        terms.append(abs(dv_[8]))
    if found[0] is not None and found[2] is not None:
        terms.append(abs(dv_[9]))
    return float(np.mean(terms)) if terms else float("inf")


def _ref(contour: Contour):
    bands = _bands(contour)
    return (np.array([b.start for b in bands]), np.array([b.d for b in bands]), np.array([b.m for b in bands]))
