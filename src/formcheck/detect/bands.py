"""Bands: a side's frame on the table, and its coarse samples in log linear light.

The guided detector looks at each side of the design through a *band*: a strip of table points
``start + u·d + v·m`` (``u`` along the side, ``v`` across it toward the formwork, mm) projected
through the camera model (lens distortion included), so that a position found in the band is
already a table coordinate. The coarse stage samples each band twice, on the plane of the top
edges (z = -T) and on the table (z = 0), in log linear light (:mod:`formcheck.detect.crosssection`
explains why).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from ..camera import Camera
from ..design import Contour, contour_sides
from ..geometry import to_3d
from ..imaging.transfer import Transfer, lut

__all__ = [
    "Band",
    "Line",
    "SideSamples",
    "contour_bands",
    "coarse_step_mm",
    "face_geometry",
    "project_along",
    "sample_side",
    "side_grid",
    "SideGrid",
]


@dataclass(frozen=True)
class Band:
    """A side's frame on the table: ``start + u·d + v·m``, ``m`` toward the formwork (mm)."""

    start: np.ndarray  # (2,)
    d: np.ndarray  # (2,) unit, along the side
    m: np.ndarray  # (2,) unit, toward the formwork
    length: float


@dataclass(frozen=True)
class Line:
    """A straight line in a band: ``v = v0 + slope·(u - u_c)`` (mm)."""

    v0: float
    slope: float
    u_c: float

    def at(self, u):
        return self.v0 + self.slope * (np.asarray(u, float) - self.u_c)

    def shifted(self, dv: float) -> Line:
        return Line(self.v0 + dv, self.slope, self.u_c)


def contour_bands(contour: Contour) -> list[Band]:
    """One band per side of the contour, ``m`` toward its formwork (outward of an outline, inward
    of an opening)."""
    c, d, n = contour_sides(contour.corners_mm)
    m = -n if contour.is_opening else n
    L = contour.side_lengths_mm
    return [Band(c[i], d[i], m[i], float(L[i])) for i in range(len(c))]


def coarse_step_mm(gsd: float) -> float:
    """Sampling step across a coarse band: about a pixel, never under 1.5 mm (the fine stage refines)."""
    return max(1.5, 0.9 * gsd)


def face_geometry(camera: Camera, band: Band, z: float) -> tuple[float | None, float | None]:
    """How the vertical inner face below a side's top edge is seen, at the side's middle.

    Returns ``(parallax_mm, width_px)``: the offset (band v, mm, negative toward the concrete)
    at which the face's foot (z = 0) appears on the plane of the top edge, and the face's apparent
    width in pixels; ``(None, None)`` when the face is hidden (the camera stands on the formwork's
    side of the face's plane).
    """
    mid = band.start + 0.5 * band.length * band.d
    C = camera.centre_table_mm
    if (C[:2] - mid) @ band.m >= 0:
        return None, None
    q = camera.project(np.array([[mid[0], mid[1], z], [mid[0], mid[1], 0.0], [*(mid + band.m), z]]))
    back = camera.pixel_to_table(q[1:2], z)[0]
    n_px = (q[2] - q[0]) / max(np.linalg.norm(q[2] - q[0]), 1e-12)
    return float((back - mid) @ band.m), float(abs((q[1] - q[0]) @ n_px))


# ------------------------------------------------------------------ sampling
@dataclass(frozen=True)
class SideSamples:
    """A side's two coarse bands in log linear light, rows v, columns u."""

    u: np.ndarray  # (Nu,)
    v: np.ndarray  # (Nv,)
    dv: float
    top: np.ndarray  # (Nv, Nu) log light on the plane z = -T
    foot: np.ndarray | None  # (Nv, Nu) log light on the table, None when the inner face is hidden
    valid: float  # fraction of the band inside the image


def _band_pixels(camera: Camera, band: Band, z: float, u, v, node_mm: float = 20.0):
    """Pixel positions of the band grid, shape (len(v), len(u)) each (:func:`project_along` across
    the side from each column's point on it)."""
    return project_along(camera, band.start + np.asarray(u)[:, None] * band.d, band.m, v, z, node_mm)


def project_along(camera: Camera, origins, dirs, t, z: float, node_mm: float = 20.0):
    """Pixel positions of the points ``origins + t·dirs`` on the plane z: ``origins`` (n, 2) mm, ``dirs``
    (n, 2) or (2,) unit, ``t`` (k,) mm increasing; x and y of shape (k, n) each.

    Exact projections on every line at t nodes ``node_mm`` apart, linear in between: over 20 mm the
    projection (distortion included) departs from linear by far less than 0.05 px, which the coarse
    stages, sampling every 1.5 mm, cannot see.
    """
    t = np.asarray(t, float)
    n = len(origins)
    n_nodes = max(2, int(np.ceil((t[-1] - t[0]) / node_mm)) + 1)
    tn = np.linspace(t[0], t[-1], n_nodes)
    pts = (origins[None, :, :] + tn[:, None, None] * np.broadcast_to(dirs, (n, 2))[None, :, :]).reshape(-1, 2)
    px = camera.project(to_3d(pts, z)).reshape(n_nodes, n * 2)
    pos = np.interp(t, tn, np.arange(n_nodes))
    i0 = np.clip(np.floor(pos).astype(int), 0, n_nodes - 2)
    f = pos - i0
    M = np.zeros((len(t), n_nodes))
    M[np.arange(len(t)), i0] = 1 - f
    M[np.arange(len(t)), i0 + 1] += f
    out = (M @ px).reshape(len(t), n, 2)
    return out[..., 0], out[..., 1]


@lru_cache(maxsize=8)
def _log_table(transfer: Transfer, n: int) -> np.ndarray:
    """log(linear light + 0.5) of every code 0..n-1, float32."""
    return np.log(lut(transfer, n).astype(np.float64) + 0.5).astype(np.float32)


def log_light(gray: np.ndarray, transfer: Transfer, px_x, px_y):
    """log(linear light + 0.5) at float pixel positions (bilinear on the codes), NaN outside."""
    H, W = gray.shape
    s = cv2.remap(
        gray, px_x.astype(np.float32), px_y.astype(np.float32), cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
    )
    n = 65536 if gray.dtype == np.uint16 else 256
    out = _log_table(transfer, n)[s]  # the remap keeps the image's integer codes: a look-up
    inside = (px_x >= 0) & (px_x <= W - 1) & (px_y >= 0) & (px_y <= H - 1)
    out[~inside] = np.nan
    return out


@dataclass(frozen=True)
class SideGrid:
    """Where a side's coarse bands are sampled (no pixel needed): columns ``u`` (Nu,) and rows ``v``
    (Nv,) in the band's frame (mm), the step ``dv`` (mm), and the grid's pixel positions ``(x, y)``,
    each (Nv, Nu), on the top plane and on the table (None when the inner face is hidden)."""

    u: np.ndarray
    v: np.ndarray
    dv: float
    top_px: tuple
    foot_px: tuple | None

    def rows_read(self) -> int:
        """How many of the image's rows, from the top, sampling the grid reads (bilinear: the row
        below each position too, and one more for OpenCV's rounding of positions to 1/32 px)."""
        m = max(float(np.max(xy[1])) for xy in (self.top_px, self.foot_px) if xy is not None)
        return int(np.floor(m)) + 3 if np.isfinite(m) else 2**31 - 1


def side_grid(
    camera: Camera, band: Band, T: float, gsd: float, *, search_mm: float, width_max_mm: float, face_visible: bool
) -> SideGrid:
    """The grid of a side's bands, on z = -T and on the table when the inner face is in view: a
    column every 20 mm or so (20 to 64 of them), a row every coarse step across the search, the
    widest profile and the step windows' pad."""
    dv = coarse_step_mm(gsd)
    margin = min(search_mm, 0.25 * band.length)
    Nu = int(np.clip((band.length - 2 * margin) / 20.0, 20, 64))
    u = np.linspace(margin, band.length - margin, Nu)
    pad = 12.0 + 3 * dv
    v = np.arange(-search_mm - pad, search_mm + width_max_mm + pad + dv / 2, dv)
    top = _band_pixels(camera, band, -T, u, v)
    return SideGrid(u, v, dv, top, _band_pixels(camera, band, 0.0, u, v) if face_visible else None)


def sample_side(gray, transfer: Transfer, grid: SideGrid) -> SideSamples:
    """Sample a side's bands (:func:`side_grid`) in log light."""
    top = log_light(gray, transfer, *grid.top_px)
    valid = float(np.mean(np.isfinite(top)))
    foot = None if grid.foot_px is None else log_light(gray, transfer, *grid.foot_px)
    return SideSamples(grid.u, grid.v, grid.dv, top, foot, valid)
