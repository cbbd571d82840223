"""Sub-pixel edge points along a side, and the fits of one edge (two passes, cached).

The image is linearised with the camera's transfer curve, smoothed (Gaussian, σ = 0.7 px) and
differentiated in the pixel domain; the directional derivative across the edge is sampled every
pixel (bicubic) along a window around a coarse line, and its peak is refined by a parabola
through the log of the three samples around it (exact for a Gaussian-blurred step).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np

from ..camera import Camera
from ..geometry import to_3d
from ..imaging.transfer import Transfer, linearize
from ._kernels import edge_peaks, median, window_grid
from .bands import Band, Line, coarse_step_mm
from .linefit import robust_line
from .params import GuidedParams

__all__ = [
    "FineImage",
    "edge_points",
    "central_differences",
    "fine_halfwidth_mm",
    "fine_two_pass",
    "fit_ahead",
    "fit_problem",
]


@dataclass(frozen=True)
class FineImage:
    """The image being measured: grey values, the camera's transfer curve, the camera, and the
    fine fits made so far (the same edge is never fitted twice).

    ``ready``: for an image still decoding (:func:`formcheck.detect.guided.detect`'s), called with
    the rows a crop needs before it is read. ``guesses``: fits made ahead of their turn
    (:func:`fit_ahead`), by the key :func:`fine_two_pass` would file them under; one is taken only
    where that call would make the same fit, so a measurement never depends on them."""

    gray: np.ndarray
    tr: Transfer
    camera: Camera
    fine_cache: dict
    ready: Callable[[int], None] | None = None
    guesses: dict = field(default_factory=dict)


def fine_halfwidth_mm(gsd: float, p: GuidedParams) -> float:
    """Half-width (mm) of the fine window around a coarse line: the parameter's, else enough to hold
    a coarse line's error of a step or two and the edge's blur."""
    return p.fine_halfwidth_mm or max(3.0, 2.5 * coarse_step_mm(gsd) + 1.0)


def edge_points(
    gray,
    tr: Transfer,
    camera,
    band: Band,
    z,
    gsd,
    coarse: Line,
    s: int,
    p: GuidedParams,
    halfwidth_mm: float | None = None,
    crops: list | None = None,
    ready: Callable[[int], None] | None = None,
):
    """Sub-pixel edge points along one side: u (mm), v (mm) and the mask of columns that have one.

    The image is smoothed (Gaussian, σ = 0.7 px) and differentiated in the pixel domain; the
    directional derivative across the edge is sampled every pixel (bicubic) along a window
    around the coarse line, and its peak is refined by a parabola through the log of the three
    samples around it (exact for a Gaussian-blurred step).
    """
    h = halfwidth_mm or fine_halfwidth_mm(gsd, p)
    du = max(3.0 * gsd, 0.5)  # a profile every third pixel: neighbours share the blur anyway
    n_u = int(np.clip((band.length - 2 * p.end_margin_mm) / du, 10, 6000))
    u = np.linspace(p.end_margin_mm, band.length - p.end_margin_mm, n_u)
    vc = coarse.v0 + (u - coarse.u_c) * coarse.slope
    step_mm = gsd  # one pixel: the log-parabola needs well-spread samples
    n_v = int(np.ceil(2 * h / step_mm)) + 1
    t = np.linspace(-h, h, n_v)
    # exact projection of the window ends at every 8th column, linear in between: over a few
    # millimetres across and ~10 mm along, the map departs from linear by far less than 1e-3 px
    knots = np.arange(0, n_u, 8)
    if knots[-1] != n_u - 1:
        knots = np.append(knots, n_u - 1)
    ends = np.concatenate([band.start + u[knots, None] * band.d + (vc[knots, None] + e) * band.m for e in (-h, h)])
    pk = camera.project(to_3d(ends, z)).reshape(2, len(knots), 2)
    cols = np.arange(n_u)
    pe = np.stack(
        [np.column_stack([np.interp(cols, knots, pk[k][:, 0]), np.interp(cols, knots, pk[k][:, 1])]) for k in (0, 1)]
    )
    w = ((t + h) / (2 * h)).astype(np.float32)
    px_x, px_y = window_grid(np.ascontiguousarray(pe[0]), np.ascontiguousarray(pe[1]), w)  # (n_u, n_v) each
    nrm = pe[1] - pe[0]
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    gx, gy, ok_px = sample_gradient(gray, tr, px_x, px_y, crops=crops, ready=ready)
    # the derivative toward the formwork (grey levels per px), its peak and the log-parabola's offset
    pk_pos, gmax, interior, _ = edge_peaks(gx, gy, nrm, np.full(n_u, float(s)))
    good_col = np.all(ok_px, axis=1)
    t_edge = t[0] + pk_pos * (t[1] - t[0])
    # contrast gate: a real step of the expected sign, not much weaker than along the rest of the side
    seen = good_col & interior
    med = median(gmax[seen]) if seen.any() else 0.0
    ok = seen & (gmax > 0) & (gmax >= 0.35 * med)
    return u, vc + t_edge, ok


def sample_gradient(
    gray, tr: Transfer, px_x, px_y, sigma_px: float = 0.7, crops: list | None = None, ready: Callable | None = None
):
    """Gradient (per pixel) of the Gaussian-smoothed image in linear light, sampled (bicubic) at
    float positions ``px_x``, ``px_y`` (any one shape S): ``(gx, gy, inside)``, float32 of shape S,
    and whether each position lies in the image. The crop is linearised with the camera's transfer
    curve first.

    ``crops``: gradient crops made so far for the same edge (its passes look at nearly the same
    pixels); one that holds the needed pixels is sampled instead of a new one. The pad covers the
    blur, the difference and the cubic's reach, so a larger crop gives the same samples up to the
    rounding of OpenCV's vector paths (1e-11 mm on a side's line). A new crop is made a few pixels
    wider and added to it. ``ready(n)``, when given, is called before a new crop's rows are read
    (:class:`FineImage`)."""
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
    hit = next((c for c in crops or () if c[0] <= x0 and c[1] <= y0 and x1 <= c[2] and y1 <= c[3]), None)
    if hit is None:
        if crops is not None:  # room for the next pass, whose window moves by a pixel or two
            x0, y0, x1, y1 = max(0, x0 - 4), max(0, y0 - 4), min(W, x1 + 4), min(H, y1 + 4)
        if ready is not None:
            ready(y1)
        crop = linearize(gray[y0:y1, x0:x1], tr)
        sm = cv2.GaussianBlur(crop, (0, 0), sigma_px)
        hit = (x0, y0, x1, y1, *central_differences(sm))
        if crops is not None:
            crops.append(hit)
    cx, cy, _, _, gx, gy = hit
    mx = (px_x - cx).astype(np.float32)
    my = (px_y - cy).astype(np.float32)
    # cubic: bilinear interpolation would put every peak on a pixel node (pixel locking)
    sx = cv2.remap(gx, mx, my, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REPLICATE)
    sy = cv2.remap(gy, mx, my, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REPLICATE)
    return sx, sy, inside


def central_differences(sm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(gx, gy)``: half the difference of each pixel's two neighbours along x and along y, float32,
    0 on the border rows and columns (what ``cv2.Sobel(sm, cv2.CV_32F, 1, 0, ksize=1, scale=0.5)``
    and its y twin give with their default border, bit for bit: the halves are exact, and OpenCV
    adds them in place of the filter engine, whose vertical pass is three times slower).
    ``sm``: float32, shape (H, W), H and W at least 3."""
    gx = np.empty_like(sm)
    gy = np.empty_like(sm)
    cv2.addWeighted(sm[:, 2:], 0.5, sm[:, :-2], -0.5, 0.0, dst=gx[:, 1:-1])
    cv2.addWeighted(sm[2:], 0.5, sm[:-2], -0.5, 0.0, dst=gy[1:-1])
    gx[:, 0] = gx[:, -1] = 0.0
    gy[0] = gy[-1] = 0.0
    return gx, gy


def fine_two_pass(img: FineImage, band, z, gsd, line: Line, s: int, p: GuidedParams, wide: bool = False):
    """Fine points and robust line: a first pass in a window twice as wide follows the edge where the
    coarse line's angle is a little off; the second pass measures in the normal window around the
    first pass's line. ``wide``: the fitted line may stand as far from the coarse one as the wide
    window reaches (the width pass, whose coarse outer line carries the coarse width's error), else
    only the normal window. Results are kept in ``img.fine_cache`` (the width pass and the side's
    measurement fit the same edges), and an edge already fitted whose line lies within half the
    window of this coarse line is taken as it is (:func:`_same_edge`)."""
    h, h1 = _windows(gsd, p)
    edge, key = _keys(band, z, gsd, line, s)
    hit = img.fine_cache.get(key)
    if hit is None:
        hit = _same_edge(img.fine_cache.get(edge, ()), band, line, 0.5 * h)
    if hit is None:
        hit = img.guesses.pop(key, None)  # the same fit, made ahead (fit_ahead)
        if hit is None:
            hit = _fine_fit(img, band, z, gsd, line, s, p, h, h1)
        img.fine_cache[key] = hit
        img.fine_cache.setdefault(edge, []).append(hit)
    u, v, fit = hit
    if fit is not None:
        # the fine line may follow the edge a little off the coarse one, never wander to another edge:
        # at the side's middle within the normal window (the coarse line is good to a step or two
        # there), and along the side within the wide window, which the first pass searched (the
        # coarse line's angle is good to a step over the side's length, a few millimetres at its ends)
        ui = u[fit["inliers"]]
        a, b = fit["beta"]
        um = 0.5 * (u[0] + u[-1])
        if abs(a + b * um - line.at(um)) > (h1 if wide else h) or np.any(np.abs(a + b * ui - line.at(ui)) > h1):
            fit = None
    return u, v, fit


def _windows(gsd: float, p: GuidedParams) -> tuple[float, float]:
    """Half-widths (mm) of a fit's normal window and of its wide first pass."""
    h = fine_halfwidth_mm(gsd, p)
    return h, max(2 * h, 8.0)


def _keys(band: Band, z, gsd, line: Line, s: int) -> tuple:
    """The keys :func:`fine_two_pass` files a fit under: one per edge (band, plane, sign) and one per
    coarse line on it (with the ground sampling, which sets the windows)."""
    edge = (band.start.tobytes(), band.d.tobytes(), float(z), s)
    return edge, (*edge, float(gsd), round(line.v0, 9), round(line.slope, 12))


def fit_ahead(img: FineImage, band: Band, z, gsd, line: Line, s: int, p: GuidedParams) -> None:
    """Make the fit :func:`fine_two_pass` would make for this coarse line, ahead of its turn (while
    the rest of the image decodes, :func:`formcheck.detect.guided.detect`), into ``img.guesses``:
    :func:`fine_two_pass` takes it only where it would have made that very fit."""
    _, key = _keys(band, z, gsd, line, s)
    if key not in img.fine_cache and key not in img.guesses:
        img.guesses[key] = _fine_fit(img, band, z, gsd, line, s, p, *_windows(gsd, p))


def _same_edge(fitted, band: Band, line: Line, tol: float):
    """The fit, among ``fitted`` (fits of one band's edges on one plane, of one sign), whose line lies
    within ``tol`` (mm) of ``line`` all along the side, or None: that edge lies well inside the window
    a fit from ``line`` would search, and its passes would end, centred on it, on nearly the same
    points. (A stronger edge of the same sign up to ``tol`` beyond the first fit's window, which a
    fresh fit might take instead, is not looked for.)"""
    ends = np.array([0.0, band.length])
    for hit in fitted:
        fit = hit[2]
        if fit is not None and np.all(np.abs(fit["beta"][0] + fit["beta"][1] * ends - line.at(ends)) <= tol):
            return hit
    return None


def _fine_fit(img: FineImage, band, z, gsd, line: Line, s: int, p: GuidedParams, h: float, h1: float):
    """The passes of :func:`fine_two_pass`: (u, v, fit or None)."""
    gray, tr, camera, rd = img.gray, img.tr, img.camera, img.ready
    crops: list = []  # the passes share their gradient crops
    u, v, ok = edge_points(gray, tr, camera, band, z, gsd, line, s, p, crops=crops, ready=rd)
    fit = robust_line(u, v, ok, gsd)
    if fit is None or fit_problem((u, v, fit, z, gsd), p) is not None:
        # the coarse line's angle may be a little off: follow the edge in a wider window first
        u, v, ok = edge_points(gray, tr, camera, band, z, gsd, line, s, p, halfwidth_mm=h1, crops=crops, ready=rd)
        fit = robust_line(u, v, ok, gsd)
    if fit is not None and fit["n"] >= p.min_points:
        # measure again in a window centred on the fitted edge: the samples then lie symmetric about
        # the edge, and the peak interpolation's phase error (0.01-0.02 px) cancels
        a, b = fit["beta"]
        line = Line(float(a + b * line.u_c), float(b), line.u_c)
        u, v, ok = edge_points(gray, tr, camera, band, z, gsd, line, s, p, crops=crops, ready=rd)
        fit = robust_line(u, v, ok, gsd)
    return u, v, fit


def fit_problem(f, p) -> str | None:
    """Why a fitted edge cannot carry its side, or None."""
    u, v, fit, _, g = f
    frac = fit["n"] / len(u)
    if frac < p.min_fraction_seen:
        return f"only {100 * frac:.0f}% of its length seen (needs {100 * p.min_fraction_seen:.0f}%)"
    if fit["n"] < p.min_points:
        return f"too short to measure reliably: {fit['n']} edge points along it (needs {p.min_points}; one every ~3 px)"
    if fit["off_line"] is not None and abs(fit["off_line"][1]) > p.max_step_mm:
        fr, off = fit["off_line"]
        return (
            f"{100 * fr:.0f}% of its edge stands {off:+.1f} mm off the straight line through the rest (a bent, "
            "split or displaced profile?): not measured as one straight side"
        )
    if fit["rms"] > p.max_rms_px * g:
        return (
            f"edge residual {fit['rms']:.2f} mm RMS is far above the noise level (limit {p.max_rms_px * g:.2f} mm): "
            "not a clean formwork edge"
        )
    return None
